"""The office scene of the thesis (§6.2.1) from Python: se3 and vrf on one reference, η_min.

Run from anywhere after `pip install ./python` (matplotlib optional):

    python python/examples/office_eta_min.py            # prints the summary, writes a PNG
    python python/examples/office_eta_min.py --no-plot  # prints only

se3 has no repulsive force: it grazes the door frames the reference wraps around (η_min ≤ 0,
contacts); vrf's velocity-scaled repulsive force (eqs. 5.6–5.7) keeps the body clear.
"""

from __future__ import annotations

import argparse

import numpy as np

import quadnav


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1, help="planner seed (default 1)")
    ap.add_argument("--out", default="office_eta_min.png", help="figure file (PNG or SVG)")
    ap.add_argument("--no-plot", action="store_true", help="do not draw the figure")
    args = ap.parse_args()

    scene = quadnav.Scene.load("office")
    comparison = quadnav.compare(scene, controllers=["se3", "vrf"], seed=args.seed)
    plan = comparison.plan
    print(f"office, seed {plan.seed}: path {plan.length:.2f} m in {plan.duration:g} s, "
          f"D_s {plan.d_s:.3f} m")
    for name, flight in comparison.flights.items():
        s = flight.summary
        eta = flight.log["eta_min"]
        print(f"  {name}: {s['outcome']:<24} contacts {s['contacts']}  "
              f"min η_min {eta.min():+.3f} m  rms error {s['rms_tracking_error_m']:.3f} m")

    if args.no_plot:
        return
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: pip install matplotlib to draw the figure")
        return
    fig, ax = plt.subplots(figsize=(8, 3.5))
    colours = {"se3": "tab:orange", "vrf": "tab:blue"}
    for name, flight in comparison.flights.items():
        t, eta = flight.log["t"], flight.log["eta_min"]
        ax.plot(t, eta, label=name, color=colours.get(name))
        touching = np.flatnonzero((eta[1:] <= 0) & (eta[:-1] > 0)) + 1
        ax.plot(t[touching], eta[touching], "o", color="red", ms=5)
    ax.axhline(0.0, color="black", lw=0.8, ls="--")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("η_min (m)")
    ax.set_title("office: distance from the body to the nearest obstacle")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure: {args.out}")


if __name__ == "__main__":
    main()
