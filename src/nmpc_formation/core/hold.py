"""What a vehicle flies when its commands stop: its last command for a hold limit, then straight flight."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["CommandHold", "FRESH", "HELD", "STRAIGHT"]

FRESH, HELD, STRAIGHT = 0, 1, 2
"""Source of an applied command (the simulator's ``command_source``)."""


class CommandHold:
    """The last fresh command of one vehicle, held for ``hold_s`` of simulated time after the step it was
    applied at, then a_T = a_N = 0. The step counts, never the command's own stamp: a command stamped far
    ahead (a follower misled by a forged /clock) was held until that stamp, 31.7 s instead of 0.5 s."""

    def __init__(self, dt: float, hold_s: float) -> None:
        if not dt > 0 or not hold_s >= 0:
            msg = f"command hold: dt = {dt!r} s must be > 0 and hold_s = {hold_s!r} s >= 0"
            raise ValueError(msg)
        self.dt = dt
        self.hold_s = hold_s
        self.applied_k: int | None = None
        """Step at which the last fresh command was applied (None: none yet)."""
        self.command = np.zeros(2)

    def fresh(self, k: int, command: NDArray[np.float64]) -> tuple[NDArray[np.float64], int]:
        """A fresh command is applied at step k: (command, FRESH)."""
        self.applied_k = k
        self.command = np.asarray(command, dtype=np.float64)
        return self.command, FRESH

    def without(self, k: int) -> tuple[NDArray[np.float64], int]:
        """No fresh command at step k: (last command, HELD) within the hold limit, else (zero, STRAIGHT)."""
        if self.applied_k is not None and 0 <= (k - self.applied_k) * self.dt <= self.hold_s + 1e-9:
            return self.command, HELD
        return np.zeros(2), STRAIGHT
