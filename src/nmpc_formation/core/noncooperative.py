"""The vehicles that do not cooperate, one rule for in-process and across processes (issue 27): intruders fly their
acceleration profiles (or, with ``pursuit``, steer at the nearest follower or the leader), a follower past its
``fails_at_s`` flies on straight. ``run_scenario`` and the simulator node both call ``uncommanded``; the follower
node and ``run_scenario`` ask ``has_failed`` whether to solve at all."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .scenario import Pursuit, Scenario

__all__ = ["FAILED_COMMAND", "has_failed", "uncommanded", "pursuit_command"]

FAILED_COMMAND = (0.0, 0.0)
"""[a_T, a_N] [m/s^2] a failed follower flies from its ``fails_at_s`` on: speed and heading held, straight on."""


def has_failed(fails_at: float | None, t: float) -> bool:
    """Whether a follower with ``fails_at`` [s] (None: never) has failed at simulated time ``t`` [s] (from then on
    it flies ``FAILED_COMMAND``, solves nothing and sends no intent)."""
    return fails_at is not None and t >= fails_at - 1e-9


def pursuit_command(own: NDArray[np.float64], targets: NDArray[np.float64], law: Pursuit) -> tuple[float, float]:
    """[a_T, a_N] [m/s^2] of a pursuer with true state ``own`` [X, Y, V, gamma] at the nearest of ``targets``
    (N, 4) (rows not finite are skipped; none: straight on): proportional navigation, a_N = N x closing speed x LOS
    rate (closing speed at least 1 m/s, so that it turns at a target it does not close on), abs(a_N) <= ``accel``,
    a_T = 0. It knows the truth: the worst an intruder within that bound can do, a pursuer with no lag."""
    best, best_d2 = None, math.inf
    for row in targets:
        if np.all(np.isfinite(row)):
            d2 = float((row[0] - own[0]) ** 2 + (row[1] - own[1]) ** 2)
            if d2 < best_d2:
                best, best_d2 = row, d2
    if best is None or not np.all(np.isfinite(own)):
        return 0.0, 0.0
    dx, dy = float(best[0] - own[0]), float(best[1] - own[1])
    rho2 = max(dx * dx + dy * dy, 1e-6)
    dvx = float(best[2] * math.cos(best[3]) - own[2] * math.cos(own[3]))
    dvy = float(best[2] * math.sin(best[3]) - own[2] * math.sin(own[3]))
    closing = -(dx * dvx + dy * dvy) / math.sqrt(rho2)
    a_n = law.gain * max(closing, 1.0) * (dx * dvy - dy * dvx) / rho2
    return 0.0, float(min(max(a_n, -law.accel), law.accel))


def _target_rows(target: str, nf: int) -> slice:
    """The rows of the states (leader, ``nf`` followers, intruders) a pursuer's ``target`` chooses among."""
    return {"followers": slice(1, nf + 1), "leader": slice(0, 1), "everyone": slice(0, nf + 1)}[target]


def uncommanded(sc: Scenario, t: float, cmd: NDArray[np.float64],
                states: NDArray[np.float64] | None = None) -> tuple[int, ...]:
    """Write into ``cmd`` (V, 2) (rows as ``sc.all_names``: leader, followers, intruders) the commands at ``t`` [s]
    of the vehicles no node commands: each intruder its profile's (or its pursuit's at its target, of the true
    ``states`` (V, 4) at ``t``: needed then), each failed follower ``FAILED_COMMAND``. Returns the rows of the failed
    followers (their own commands, if any arrive, are not flown)."""
    nf = len(sc.followers)
    for j, x in enumerate(sc.intruders, start=nf + 1):
        if x.pursuit is None:
            cmd[j] = x.profile.at(t)
        elif states is None:
            msg = f"intruder {x.name} pursues: its command needs the true states at t = {t:g} s"
            raise ValueError(msg)
        else:
            cmd[j] = pursuit_command(states[j], states[_target_rows(x.pursuit.target, nf)], x.pursuit)
    failed = tuple(i for i, f in enumerate(sc.followers, start=1) if has_failed(f.fails_at, t))
    for i in failed:
        cmd[i] = FAILED_COMMAND
    return failed
