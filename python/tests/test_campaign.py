"""Scene families and campaigns from Python are the command line's."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import quadnav
from conftest import run_cli


def test_generate_is_the_cli_generated_scene(cli, tmp_path):
    # GIVEN the CLI's generated forest with a parameter
    path = tmp_path / "forest.toml"
    run_cli(cli, "generate", "forest", "--seed", "5", "--set", "forest.density=0.25",
            "--out", str(path))
    # WHEN Python generates the same
    scene = quadnav.Scene.generate("forest", 5, density=0.25)
    from_file = quadnav.Scene.load(path)
    # THEN it is the same scene: same obstacles, same flight
    assert scene.obstacles == from_file.obstacles and scene.seed == from_file.seed
    a = quadnav.fly(scene, controller="vrf")
    b = quadnav.fly(from_file, controller="vrf")
    assert np.array_equal(a.log["x"].view(np.uint64), b.log["x"].view(np.uint64))
    # AND generation is a pure function of (family, parameters, seed)
    assert quadnav.Scene.generate("forest", 5, density=0.25).to_toml() == scene.to_toml()
    assert quadnav.Scene.generate("forest", 6, density=0.25).to_toml() != scene.to_toml()


def test_generate_errors_name_the_parameter():
    with pytest.raises(ValueError, match="allowed: forest, corridor"):
        quadnav.Scene.generate("jungle", 1)
    with pytest.raises(ValueError, match=r"forest\.density"):
        quadnav.Scene.generate("forest", 1, density=99.0)
    assert "forest" in quadnav.family_names() and "mixed" in quadnav.family_names()


def test_campaign_table_is_the_cli_flights_csv(cli, tmp_path):
    # GIVEN a small campaign run by the CLI
    args = ["--family", "windows", "--count", "3", "--controllers", "se3,vrf", "--seed", "7",
            "--sweep", "control.vrf.k_r=4,8"]
    run_cli(cli, "campaign", *args, "--out", str(tmp_path / "cli"), "--no-report", "-q")
    # WHEN Python runs the same campaign (in a temporary folder)
    c = quadnav.campaign("windows", count=3, controllers=["se3", "vrf"], seed=7,
                         sweep={"control.vrf.k_r": [4, 8]})
    # THEN campaign.json is the CLI's
    import json
    assert c.summary == json.loads((tmp_path / "cli" / "campaign.json").read_text())
    # AND every table column has the CSV's values
    with open(tmp_path / "cli" / "flights.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(c.table) == quadnav.CAMPAIGN_COLUMNS == list(rows[0])
    assert len(c) == len(rows) == 3 * 2 * 2
    for name, col in c.table.items():
        for value, text in zip(col.tolist(), (r[name] for r in rows)):
            if isinstance(value, bool):
                assert value == (text == "true"), name
            elif isinstance(value, float):
                assert (math.isnan(value) and text == "") or value == float(text), name
            else:
                assert str(value) == text, name
    assert c.table["contacts"].dtype == np.int64
    assert c.table["min_eta_min_m"].dtype == np.float64
    assert c.table["reached_goal"].dtype == np.bool_
    assert c.dir is None and c.flights == 12 and c.flights_per_s > 0


def test_campaign_with_an_out_folder_keeps_its_files(tmp_path):
    c = quadnav.campaign("forest", count=2, controllers=["vrf"], seed=3,
                         set={"forest.density": 0.15, "control.vrf.k_r": 5}, out=tmp_path / "c",
                         jobs=1)
    assert (tmp_path / "c" / "flights.csv").is_file() and c.dir == str(tmp_path / "c")
    assert c.summary["definition"]["overrides"] == ["control.vrf.k_r=5"]
    assert len(c) == 2


def test_campaign_errors_carry_the_cli_message():
    with pytest.raises(ValueError, match="--count"):
        quadnav.campaign("forest")
    with pytest.raises(ValueError, match="unknown controller `lqr`"):
        quadnav.campaign("forest", count=1, controllers=["lqr"])


def test_to_pandas_when_pandas_is_installed():
    pd = pytest.importorskip("pandas")
    c = quadnav.campaign("forest", count=1, controllers=["se3", "vrf"], seed=1)
    df = c.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == quadnav.CAMPAIGN_COLUMNS
    assert len(df) == 2
