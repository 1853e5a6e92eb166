"""What the simulator asks of a truth model: the team's states and one step under the commands."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Truth"]


class Truth(Protocol):
    """The true motion of every vehicle, leader first, advanced one sampling time per ``step``.

    ``states`` (V, 4) [X (m), Y (m), V (m/s), gamma (rad)] in the scenario's inertial frame (X east, Y north,
    gamma counter-clockwise from X): what the sensors measure and the followers take as their own state.
    A 6-DOF model reports its ground track there: horizontal position, ground speed, track angle.
    """

    states: NDArray[np.float64]
    """(V, 4) [X, Y, V, gamma] after the last step."""
    k: int
    """Steps taken."""

    @property
    def t(self) -> float:
        """Time of ``states`` [s]: k times the sampling time."""
        ...

    def step(self, commands: NDArray[np.float64]) -> None:
        """Fly commands (V, 2) [a_T, a_N] [m/s^2] (tangential, normal; a_N > 0 turns counter-clockwise) for one
        sampling time, held constant over it."""
        ...

    def summary(self) -> dict[str, object]:
        """What the flight asked of the vehicles, JSON-ready ({"model": ...} and what the model can tell)."""
        ...
