"""Speed of quadnav from Python: Gymnasium env steps per second and flights per second.

    python python/benchmarks/speed.py [--steps 200000]

Measures, in one Python thread, per CPU second of that thread (`time.process_time`, what one
core gives) and per wall-clock second:
- env steps of `quadnav.gym.QuadnavEnv` on the office scene at the default 200 Hz control
  (5 RK4 physics substeps per step), with precomputed random actions, with a steady action,
  and with the safety filter;
- flights of `quadnav.fly` (office, vrf, 17 s each, full log returned as numpy arrays), of
  `quadnav.compare` over five controllers (parallel Rust threads) and of a small campaign.
Seeded; prints figures only (no assertion: speed is not a test).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import quadnav
from quadnav.gym import QuadnavEnv


def env_steps_per_s(actions: np.ndarray, terminate_on_contact: bool, safety_filter=False):
    """(steps per CPU second of this thread, steps per wall-clock second)."""
    env = QuadnavEnv(
        "office", terminate_on_contact=terminate_on_contact, safety_filter=safety_filter
    )
    env.reset(seed=0)
    step = env.step
    c0, t0 = time.process_time(), time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            env.reset()
    n = len(actions)
    return n / (time.process_time() - c0), n / (time.perf_counter() - t0)


def show(label: str, rates) -> None:
    cpu, wall = rates
    print(f"{label}: {cpu:,.0f} steps per CPU s ({wall:,.0f} per wall-clock s)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--flights", type=int, default=50)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    random = rng.uniform(-1, 1, (args.steps, 3)).astype(np.float32)
    steady = np.zeros((args.steps, 3), np.float32)
    steady[:, 2] = 0.2  # a steady climb: long episodes without contact
    show("env, random actions (resets included)", env_steps_per_s(random, True))
    show("env, steady actions", env_steps_per_s(steady, False))
    show("env, steady actions, safety_filter=True", env_steps_per_s(steady, False, True))

    scene = quadnav.Scene.load("office")
    plan = quadnav.plan(scene)
    quadnav.fly(scene, controller="vrf", plan=plan)
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(args.flights):
        quadnav.fly(scene, controller="vrf", plan=plan)
    cpu, dt = time.process_time() - c0, time.perf_counter() - t0
    print(f"fly (office vrf, 17 s, log as numpy): {args.flights / cpu:,.1f} flights per CPU s "
          f"({args.flights / dt:,.1f} per wall-clock s)")
    n = max(1, args.flights // 5)
    t0 = time.perf_counter()
    for _ in range(n):
        quadnav.compare(scene, controllers=["pd", "se3", "imp", "srf", "vrf"], plan=plan)
    dt = time.perf_counter() - t0
    print(f"compare (5 controllers, threads): {5 * n / dt:,.1f} flights per wall-clock s")
    c = quadnav.campaign("mixed", count=20, controllers=["se3", "vrf"], seed=1)
    print(f"campaign (20 mixed scenes x se3, vrf, {c.jobs} jobs): {c.flights_per_s:,.1f} "
          "flights per wall-clock s")


if __name__ == "__main__":
    main()
