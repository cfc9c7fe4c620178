"""A flight from Python is the flight of the command line, bit for bit."""

from __future__ import annotations

import csv
import json
import threading

import numpy as np
import pytest

import quadnav
from conftest import run_cli


def read_csv(path):
    """Columns of a quadnav CSV as float64 arrays (Python's float() parses Rust's
    shortest round-trip output exactly)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = np.array([[float(x) for x in r] for r in body], dtype=np.float64)
    return header, {name: cols[:, i] for i, name in enumerate(header)}


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def test_python_flight_equals_the_cli_csv_to_the_last_bit(cli, tmp_path):
    # GIVEN the office scene with an override and a planner seed, flown by the CLI
    run_cli(
        cli, "compare", "office", "--controllers", "se3,vrf,vrf+cbf", "--seed", "2",
        "--set", "control.vrf.k_r=4", "--out", str(tmp_path), "--no-report", "--quiet",
    )
    # WHEN the same scene is flown from Python
    scene = quadnav.Scene.load("office", overrides={"control.vrf.k_r": 4})
    plan = quadnav.plan(scene, seed=2)
    out = tmp_path / "office"
    summaries = json.loads((out / "summary.json").read_text())
    for i, ctrl in enumerate(["se3", "vrf", "vrf+cbf"]):
        flight = quadnav.fly(scene, controller=ctrl, plan=plan)
        header, cols = read_csv(out / f"{ctrl}.csv")
        # THEN every column has the CSV's name and the CSV's values, bit for bit
        assert header == list(quadnav.CSV_COLUMNS)
        assert list(flight.log) == header
        for name in header:
            assert same_bits(flight.log[name], cols[name]), name
        # AND the summary is summary.json's object
        assert flight.summary == summaries[i]
    # AND the plan is plan.json's path
    plan_file = json.loads((out / "plan.json").read_text())
    assert same_bits(plan.path, np.array(plan_file["path"], dtype=np.float64))
    assert plan.length == plan_file["length_m"] and plan.seed == plan_file["seed"] == 2
    assert plan.d_s == plan_file["d_s_m"]
    assert plan.safety_conditions == plan_file["safety_conditions"]


def test_fly_without_a_plan_plans_with_the_seed_like_the_cli(cli, tmp_path):
    # GIVEN the CLI's `run` on moving (a crossing obstacle anchored to the reference)
    run_cli(cli, "run", "moving", "--controller", "vrf", "--seed", "4",
            "--out", str(tmp_path), "--no-report", "-q")
    _, cols = read_csv(tmp_path / "moving" / "vrf.csv")
    # WHEN Python flies it, planning on its own
    flight = quadnav.fly(quadnav.Scene.load("moving"), controller="vrf", seed=4)
    # THEN it is the same flight
    for name in quadnav.CSV_COLUMNS:
        assert same_bits(flight.log[name], cols[name]), name


def test_log_arrays_are_float64_columns_of_one_row_per_control_step():
    # GIVEN the office flight (t_d 12 s + settle 5 s at 200 Hz)
    scene = quadnav.Scene.load("office")
    flight = quadnav.fly(scene, controller="vrf")
    n = round(scene.flight_time * scene.rates_hz[0]) + 1
    # THEN each column is a 1-D, contiguous, writable float64 array of n entries
    assert len(flight) == n
    for name, col in flight.log.items():
        assert isinstance(col, np.ndarray), name
        assert col.dtype == np.float64 and col.shape == (n,), name
        assert col.flags.c_contiguous and col.flags.writeable, name
    # AND time advances by the control period
    assert np.allclose(np.diff(flight.log["t"]), 1.0 / scene.rates_hz[0])
    # AND the summary has summary.json's keys
    assert flight.summary["scene"] == "office" and flight.summary["controller"] == "vrf"
    assert flight.summary["physics_steps"] == (n - 1) * 5


def test_compare_flies_every_controller_on_one_reference():
    # GIVEN the office scene and the thesis's set
    scene = quadnav.Scene.load("office")
    # WHEN compared
    c = quadnav.compare(scene, controllers=["se3", "srf", "vrf"], seed=1)
    # THEN the flights share the reference, and the thesis's outcome holds:
    # se3 touches obstacles, srf and vrf keep clear
    assert list(c.flights) == ["se3", "srf", "vrf"]
    ref = c.flights["se3"].log["ref_x"]
    for f in c.flights.values():
        assert same_bits(f.log["ref_x"], ref)
    assert c.flights["se3"].summary["contacts"] > 0
    assert c.flights["srf"].summary["contacts"] == 0
    assert c.flights["vrf"].summary["contacts"] == 0
    assert [s["controller"] for s in c.summaries] == ["se3", "srf", "vrf"]
    # AND a flight alone is the same as within the comparison
    alone = quadnav.fly(scene, controller="vrf", plan=c.plan)
    assert same_bits(alone.log["x"], c.flights["vrf"].log["x"])


def test_flights_from_many_threads_are_deterministic():
    # GIVEN one plan, WHEN four Python threads fly it at once (the GIL is released)
    scene = quadnav.Scene.load("office")
    plan = quadnav.plan(scene)
    results = [None] * 4

    def work(i):
        results[i] = quadnav.fly(scene, controller="vrf", plan=plan).log["x"]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # THEN every thread got the same flight
    for r in results[1:]:
        assert same_bits(r, results[0])


def test_plan_goes_from_start_to_goal_with_its_length():
    scene = quadnav.Scene.load("outdoor")
    plan = quadnav.plan(scene, seed=5)
    p = plan.path
    assert p.dtype == np.float64 and p.ndim == 2 and p.shape[1] == 3
    assert same_bits(p[0], np.array(scene.start)) and same_bits(p[-1], np.array(scene.goal))
    assert plan.length == pytest.approx(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    assert plan.speed == pytest.approx(plan.length / plan.duration)
    # the timing law: constant speed along the path, start at t = 0, goal at t_d
    pos, vel = plan.sample([0.0, plan.duration / 2, plan.duration])
    assert np.allclose(pos[0], scene.start) and np.allclose(pos[2], scene.goal)
    assert np.linalg.norm(vel[1]) == pytest.approx(plan.speed)


def test_a_plan_flies_a_scene_with_other_gains_on_the_same_reference():
    # GIVEN a plan, and the same scene with a stronger repulsion
    scene = quadnav.Scene.load("office")
    plan = quadnav.plan(scene, seed=3)
    strong = scene.with_overrides({"control.vrf.k_r": 12.0})
    # WHEN both fly vrf on that plan
    weak_f = quadnav.fly(scene, controller="vrf", plan=plan)
    strong_f = quadnav.fly(strong, controller="vrf", plan=plan)
    # THEN the reference is the same and the stronger field keeps farther away
    assert same_bits(weak_f.log["ref_y"], strong_f.log["ref_y"])
    assert strong_f.summary["min_eta_min_m"] > weak_f.summary["min_eta_min_m"]
    # AND a plan of another scene is refused
    with pytest.raises(ValueError, match="plan this scene"):
        quadnav.fly(quadnav.Scene.load("moving"), plan=plan)
