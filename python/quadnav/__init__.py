"""quadnav from Python: safe navigation of quadrotor UAVs among obstacles.

The native module runs quadnav's Rust core (RRT-Connect planning, impedance control with
virtual repulsive forces, rigid-body simulation, safety statistics); results come back as
numpy arrays and plain dicts with the names of the files the command line writes.

>>> import quadnav
>>> scene = quadnav.Scene.load("office", overrides={"control.vrf.k_r": 4.0})
>>> plan = quadnav.plan(scene, seed=3)
>>> flight = quadnav.fly(scene, controller="vrf", plan=plan)
>>> flight.summary["contacts"], float(flight.log["eta_min"].min()) > 0
(0, True)

Units are SI, the world frame is z up (see the repository's README).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

from ._quadnav import (
    CSV_COLUMNS,
    Flight,
    Plan,
    PlanError,
    QuadnavError,
    Scene,
    SceneError,
    __version__,
    builtin_scenes,
    controller_names,
    fly,
    plan,
)
from . import _quadnav

__all__ = [
    "CSV_COLUMNS",
    "Comparison",
    "Flight",
    "Plan",
    "PlanError",
    "QuadnavError",
    "Scene",
    "SceneError",
    "builtin_scenes",
    "campaign",
    "compare",
    "controller_names",
    "fly",
    "plan",
    "__version__",
]


@dataclass(frozen=True)
class Comparison:
    """Several controllers flown on one reference (what ``quadnav compare`` writes).

    Attributes:
        plan: the shared plan and timing law.
        flights: ``{controller name: Flight}`` in the order flown.
    """

    plan: Plan
    flights: Dict[str, Flight]

    @property
    def summaries(self) -> List[dict]:
        """The summary dicts in order: the objects of ``summary.json``."""
        return [f.summary for f in self.flights.values()]


def compare(
    scene: Scene,
    controllers: Optional[Sequence[str]] = None,
    seed: Optional[int] = None,
    plan: Optional[Plan] = None,
) -> Comparison:
    """Plans ``scene`` once (or takes ``plan``) and flies each controller on that reference.

    Args:
        scene: the scene.
        controllers: controller names (``"pd"``, ``"se3"``, ``"imp"``, ``"srf"``, ``"vrf"``);
            the scene's ``controllers`` when ``None``.
        seed: the planner seed (the command line's ``--seed``); the scene's when ``None``.
        plan: a plan of this scene to fly instead of planning again.

    The flights run in parallel Rust threads with the GIL released. Raises ``ValueError`` for
    an unknown controller and ``quadnav.PlanError`` when planning fails.
    """
    names = None if controllers is None else [str(c) for c in controllers]
    p, flights = _quadnav.compare_flights(scene, names, seed, plan)
    return Comparison(plan=p, flights={f.controller: f for f in flights})


def campaign(*args, **kwargs):
    """Runs a campaign of flights over scenes and seeds (needs quadnav's campaign module)."""
    raise NotImplementedError(
        "campaigns need quadnav's `campaign` module, which this build does not have"
    )
