"""The point-mass truth: the controller's own model (Eq. 1), RK4 with a zero-order hold on the commands."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics import rk4_step
from ..scenario import Scenario

__all__ = ["PointMassTruth"]


class PointMassTruth:
    """True states of every vehicle (V, 4) [X, Y, V, gamma], leader first; RK4 with zero-order hold.

    Takes any command instantly: (a_T, a_N) are the vehicle's accelerations, with no envelope and no lag.
    """

    def __init__(self, initial: NDArray[np.float64], dt: float, substeps: int = 1) -> None:
        self.states = np.array(initial, dtype=np.float64)
        self.dt = dt
        self.substeps = substeps
        self.k = 0

    @classmethod
    def from_scenario(cls, sc: Scenario) -> PointMassTruth:
        init = np.stack([sc.leader.initial] + [f.initial for f in sc.followers])
        return cls(init, sc.controller.dt, sc.truth_substeps)

    @property
    def t(self) -> float:
        return self.k * self.dt

    def step(self, commands: NDArray[np.float64]) -> None:
        """Apply commands (V, 2) [a_T, a_N] for one sampling time."""
        self.states = rk4_step(self.states, np.asarray(commands, dtype=np.float64), self.dt, self.substeps)
        self.k += 1

    def poses(self) -> None:
        """None: a point mass has no attitude, altitude or body rates (``states`` is all of it)."""
        return None

    def summary(self) -> dict[str, object]:
        """What the truth has to say about the flight: nothing but its name (the point mass has no envelope)."""
        return {"model": "point_mass"}
