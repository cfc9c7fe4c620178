"""Scenes: loading, overrides and the TOML round trip."""

from __future__ import annotations

import numpy as np

import quadnav
from conftest import run_cli


def test_overrides_take_python_values_and_cli_strings_alike():
    a = quadnav.Scene.load("office", overrides={"start": [0.6, 0.5, 0.02], "planner.shortcut": False})
    b = quadnav.Scene.load("office", overrides=["start=[0.6, 0.5, 0.02]", "planner.shortcut=false"])
    assert a.start == b.start == [0.6, 0.5, 0.02]
    assert a.to_toml() == b.to_toml()


def test_to_toml_round_trips_to_the_same_flight(tmp_path, cli):
    # GIVEN a scene with overrides, written as TOML
    scene = quadnav.Scene.load("office", overrides={"control.vrf.eta0": 0.8, "planner.seed": 7})
    path = tmp_path / "office-eta.toml"
    path.write_text(scene.to_toml())
    # WHEN loaded again, from text and from the file
    again = quadnav.Scene.from_toml(scene.to_toml())
    from_file = quadnav.Scene.load(path)
    # THEN it is the same scene and flies the same flight
    assert again.seed == from_file.seed == 7
    f1 = quadnav.fly(scene, controller="vrf")
    f2 = quadnav.fly(from_file, controller="vrf")
    assert np.array_equal(f1.log["y"], f2.log["y"])
    # AND the CLI accepts the file
    run_cli(cli, "plan", str(path), "--json")


def test_scene_facts():
    s = quadnav.Scene.load("outdoor")
    assert s.name == "outdoor" and len(s.obstacles) == 15
    assert s.rates_hz == (200.0, 1000.0)
    lo, hi = s.bounds
    assert all(l < h for l, h in zip(lo, hi))
    assert set(quadnav.builtin_scenes()) == {"office", "outdoor", "moving"}
    names = quadnav.controller_names()
    assert names[:5] == ["pd", "se3", "imp", "srf", "vrf"] and "vrf+cbf" in names
    assert s.with_seed(9).seed == 9 and s.seed != 9
