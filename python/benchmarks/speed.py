"""Speed of quadnav from Python: Gymnasium env steps per second and flights per second.

    python python/benchmarks/speed.py [--steps 200000]

Measures, on one core (one Python thread):
- env steps/s of `quadnav.gym.QuadnavEnv` on the office scene at the default 200 Hz control
  (5 RK4 physics substeps per step), with precomputed random actions and with zero actions;
- flights/s of `quadnav.fly` (office, vrf, 17 s each, full log returned as numpy arrays)
  and of `quadnav.compare` over five controllers (parallel Rust threads).
Seeded; prints figures only (no assertion: speed is not a test).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import quadnav
from quadnav.gym import QuadnavEnv


def env_steps_per_s(actions: np.ndarray, terminate_on_contact: bool) -> float:
    env = QuadnavEnv("office", terminate_on_contact=terminate_on_contact)
    env.reset(seed=0)
    step = env.step
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--flights", type=int, default=50)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    random = rng.uniform(-1, 1, (args.steps, 3)).astype(np.float32)
    zero = np.zeros((args.steps, 3), np.float32)
    zero[:, 2] = 0.2  # climb and hover-ish: long episodes without contact
    print(f"env, random actions: {env_steps_per_s(random, True):,.0f} steps/s")
    print(f"env, steady actions: {env_steps_per_s(zero, False):,.0f} steps/s")

    scene = quadnav.Scene.load("office")
    plan = quadnav.plan(scene)
    quadnav.fly(scene, controller="vrf", plan=plan)
    t0 = time.perf_counter()
    for _ in range(args.flights):
        quadnav.fly(scene, controller="vrf", plan=plan)
    dt = time.perf_counter() - t0
    print(f"fly (office vrf, 17 s, log as numpy): {args.flights / dt:,.1f} flights/s "
          f"({dt / args.flights * 1e3:.1f} ms each)")
    n = max(1, args.flights // 5)
    t0 = time.perf_counter()
    for _ in range(n):
        quadnav.compare(scene, controllers=["pd", "se3", "imp", "srf", "vrf"], plan=plan)
    dt = time.perf_counter() - t0
    print(f"compare (5 controllers, threads): {5 * n / dt:,.1f} flights/s")


if __name__ == "__main__":
    main()
