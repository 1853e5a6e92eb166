"""Compile (and cache on disk) every numba kernel by solving one small problem: ``python -m ...warmup``."""

from __future__ import annotations

import numpy as np

from .dynamics import warm_up_geometry
from .follower import FollowerConfig, FollowerController, Measurement
from .solver import NmpcSolver, Problem, SolverSettings


def warm_up() -> None:
    """Solve one tiny NMPCF instance with each method, and run the tracking filter with and without
    measured rates and the safety filter, which compiles and caches every numba kernel (a node then starts
    without compiling)."""
    warm_up_geometry()
    for method in ("lbfgs", "bb", "gradient"):
        solver = NmpcSolver(SolverSettings(horizon=5, method=method, max_iter=3))
        others = np.array([[200.0, 0.5, -1.0, 0.01, 30.0, 0.0], [150.0, 1.0, 0.0, 0.0, 30.0, 0.0]])
        solver.solve(Problem(own=np.array([30.0, 0.0]), others=others, accel=np.zeros((5, 2, 2)),
                             rho_d=70.0, theta_d=0.5))
    polar = np.array([[200.0, 0.5, -1.0, 0.01], [150.0, 1.0, 0.0, 0.0]])
    for rates in ("measured", "estimated"):
        ctl = FollowerController(FollowerConfig("F1", ("leader", "F2"), rates=rates,
                                                solver=SolverSettings(horizon=5, max_iter=3, safety_filter=True)))
        for k in range(2):
            ctl.step(Measurement(0.1 * k, np.array([30.0, 0.0]), polar, np.ones(2, dtype=bool)), 70.0, 0.5)


if __name__ == "__main__":
    warm_up()
