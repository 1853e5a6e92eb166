"""What the simulator asks of a truth model: the team's states and one step under the commands."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Truth", "POSE_COLUMNS"]

POSE_COLUMNS = ("z_m", "roll_rad", "pitch_rad", "yaw_rad", "p_radps", "q_radps", "r_radps",
                "v_east_mps", "v_north_mps", "v_up_mps")
"""The columns of ``Truth.poses()`` (V, 10), in the world frame of REP 103 (x east, y north, z up) and the body
frame x forward, y left, z up: altitude above the ground [m]; attitude as roll, pitch, yaw [rad] (Z-Y-X, yaw
counter-clockwise from east: the heading, where the nose points; pitch > 0 nose down, roll > 0 right wing down);
body angular rates about x, y, z [rad/s]; the velocity over the ground, east, north, up [m/s]."""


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

    def poses(self) -> NDArray[np.float64] | None:
        """(V, 10) the 6-DOF state after the last step (``POSE_COLUMNS``), or None: a model without attitude (the
        point mass), whose ``states`` are all it has."""
        ...

    def own(self) -> NDArray[np.float64] | None:
        """(V, 2) [V, gamma] each vehicle's velocity over the steady air mass as the model has it, or None: its
        ground track ``states[:, 2:4]`` (still air). What a follower measures is computed by the sensor emulator
        from the ground track it sees and the steady wind (core ``world.own_states``, in-process and across processes
        alike), equal to this to rounding (test/unit/test_wind_own.py; docs/wind.md)."""
        ...

    def summary(self) -> dict[str, object]:
        """What the flight asked of the vehicles, JSON-ready ({"model": ...} and what the model can tell)."""
        ...
