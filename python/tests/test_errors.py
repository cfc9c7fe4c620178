"""Bad input raises a Python exception with the command line's message, naming the field."""

from __future__ import annotations

import pytest

import quadnav
from conftest import run_cli


def cli_error(cli, *args) -> str:
    """The message the CLI prints for an error (exit status 2), without `error: `."""
    r = run_cli(cli, *args, check=False)
    assert r.returncode == 2, r.stderr
    return r.stderr.strip().removeprefix("error: ")


@pytest.mark.parametrize(
    "key, value, toml",
    [
        ("control.vrf.k_r", "abc", '"abc"'),
        ("control.impedance.virtual_mass", 0.3, "0.3"),
        ("planner.margin", -1.0, "-1.0"),
        ("control.vrf.bogus", 1, "1"),
    ],
)
def test_scene_errors_name_the_field_with_the_cli_message(cli, key, value, toml):
    # GIVEN an override the scene rejects
    # WHEN loaded from Python
    with pytest.raises(quadnav.SceneError) as e:
        quadnav.Scene.load("office", overrides={key: value})
    # THEN the exception names the field, and says what the CLI says
    assert key in str(e.value)
    assert "office" in e.value.file or key in e.value.file
    assert e.value.field.startswith(key.rsplit(".", 1)[0])
    assert str(e.value) == cli_error(cli, "plan", "office", "--set", f"{key}={toml}")


def test_a_bad_scene_file_is_named(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text(quadnav.Scene.load("office").to_toml().replace("duration = 12", "duration = -3"))
    with pytest.raises(quadnav.SceneError) as e:
        quadnav.Scene.load(bad)
    assert str(bad) in str(e.value) and e.value.field == "duration"
    assert str(e.value) == cli_error(cli, "plan", str(bad))


def test_an_unknown_scene_lists_the_built_ins(cli):
    with pytest.raises(quadnav.SceneError, match="office, outdoor, moving") as e:
        quadnav.Scene.load("no-such-scene")
    assert str(e.value) == cli_error(cli, "plan", "no-such-scene")
    assert e.value.field is None


def test_an_unknown_controller_lists_the_allowed_ones():
    with pytest.raises(ValueError, match=r"unknown controller `lqr` \(allowed: pd, se3, imp, srf, vrf"):
        quadnav.fly(quadnav.Scene.load("office"), controller="lqr")
    with pytest.raises(ValueError, match="lqr"):
        quadnav.compare(quadnav.Scene.load("office"), controllers=["vrf", "lqr"])


def test_planning_failure_raises_plan_error_with_the_cli_message(cli, tmp_path):
    # GIVEN a planner allowed a single iteration in a cluttered office
    scene = quadnav.Scene.load("office", overrides={"planner.max_iterations": 1})
    # THEN planning fails with the CLI's message
    with pytest.raises(quadnav.PlanError) as e:
        quadnav.plan(scene)
    assert "planning failed" in str(e.value)
    msg = cli_error(cli, "run", "office", "--controller", "vrf", "--set",
                    "planner.max_iterations=1", "--out", str(tmp_path), "-q", "--no-report")
    assert str(e.value) == msg
    assert issubclass(quadnav.PlanError, quadnav.QuadnavError)


def test_overrides_must_be_scene_values():
    with pytest.raises(ValueError, match="control.vrf.k_r"):
        quadnav.Scene.load("office", overrides={"control.vrf.k_r": object()})
    with pytest.raises(ValueError, match="not one string"):
        quadnav.Scene.load("office", overrides="planner.seed=3")
