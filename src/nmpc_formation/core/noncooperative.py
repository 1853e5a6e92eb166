"""The vehicles that do not cooperate, one rule for in-process and across processes (issue 27): intruders fly their
acceleration profiles, a follower past its ``fails_at_s`` flies on straight. ``run_scenario`` and the simulator node
both call ``uncommanded``; the follower node and ``run_scenario`` ask ``has_failed`` whether to solve at all."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .scenario import Scenario

__all__ = ["FAILED_COMMAND", "has_failed", "uncommanded"]

FAILED_COMMAND = (0.0, 0.0)
"""[a_T, a_N] [m/s^2] a failed follower flies from its ``fails_at_s`` on: speed and heading held, straight on."""


def has_failed(fails_at: float | None, t: float) -> bool:
    """Whether a follower with ``fails_at`` [s] (None: never) has failed at simulated time ``t`` [s] (from then on
    it flies ``FAILED_COMMAND``, solves nothing and sends no intent)."""
    return fails_at is not None and t >= fails_at - 1e-9


def uncommanded(sc: Scenario, t: float, cmd: NDArray[np.float64]) -> tuple[int, ...]:
    """Write into ``cmd`` (V, 2) (rows as ``sc.all_names``: leader, followers, intruders) the commands at ``t`` [s]
    of the vehicles no node commands: each intruder its profile's, each failed follower ``FAILED_COMMAND``.
    Returns the rows of the failed followers (their own commands, if any arrive, are not flown)."""
    nf = len(sc.followers)
    for j, x in enumerate(sc.intruders, start=nf + 1):
        cmd[j] = x.profile.at(t)
    failed = tuple(i for i, f in enumerate(sc.followers, start=1) if has_failed(f.fails_at, t))
    for i in failed:
        cmd[i] = FAILED_COMMAND
    return failed
