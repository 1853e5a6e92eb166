"""The safety filter's tighter bound on teammates, watched (issue 27, docs/safety_filter.md).

``controller.safety_teammate_accel_max_mps2`` lets the filter assume that the leader and the other followers fly
at most that acceleration after the commanded step. That is a measured tendency (teammates fly p99.9 9.4 m/s^2 in
the perturbed-start flights), not a law: a teammate's own NMPC may fly up to u_max = 2 g, and does in a slot change
or a head-on swap. So the bound is held only while nothing says otherwise. Each step, a teammate whose estimated
acceleration, or any acceleration of its row over the filter's window (the intent flown for it, or its fading
estimate), is above the bound - or not finite - gets the others' bound (2 g) back, for the backup horizon T_b from
the last step that said so. The filter then keeps the guarantee it gives every vehicle (``SafetySettings``), once
the monitor has seen the manoeuvre; what a teammate flies harder before it is seen is the bound's residual risk,
counted here as steps raised (see the docs for what it costs and how often it fires).

Without a radio the estimate sees a hard manoeuvre late, or not at all (the acceleration must first be estimated
above the bound). The tracker's IMM says sooner that a vehicle manoeuvres: with ``maneuver_probability``
(``controller.safety_teammate_maneuver_probability``) a teammate whose manoeuvring model has more than that
probability is raised too.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["TeammateMonitor"]


class TeammateMonitor:
    """The filter's bound on each of a follower's others, step by step.

    ``static``: (M,) the bounds without the monitor [m/s^2] (``SafetyFilter.teammate_bounds``: teammates' rows at
    ``teammate``, intruders' at ``other``); ``hold``: how long a raised teammate keeps ``other`` [s] (T_b);
    ``window``: the rows of the acceleration over the horizon that the filter's disc covers (the commanded step and
    T_b, in steps)."""

    def __init__(self, static: NDArray[np.float64], teammate: float, other: float, hold: float, window: int,
                 maneuver_probability: float | None = None) -> None:
        self.static = static
        self.maneuver_probability = maneuver_probability
        """Raise a teammate whose IMM manoeuvring probability is above this (None: the estimate and intent only)."""
        self.teammate = teammate
        self.other = other
        self.hold = hold
        self.window = max(int(window), 1)
        self._team = static < other  # (M,) the rows the tighter bound applies to
        self._until = np.full(static.shape[0], -math.inf)  # time [s] until which each row is raised
        self.raised_steps = 0
        """Steps at which at least one teammate had the others' bound because it was seen flying harder."""

    def bounds(self, t: float, estimate: NDArray[np.float64], accel: NDArray[np.float64],
               maneuvering: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """(M,) the bounds for the step at time ``t`` [s], given the (M, 2) estimated [a_T, a_N] of each other, the
        (N, M, 2) accelerations the NMPC predicted them with [m/s^2] and, with ``maneuver_probability``, each track's
        (M,) IMM probability of its manoeuvring model; ``static`` itself when none is raised."""
        w = min(self.window, accel.shape[0])
        seen = np.hypot(estimate[:, 0], estimate[:, 1])
        planned = np.hypot(accel[:w, :, 0], accel[:w, :, 1]).max(axis=0)  # (w >= 1: a horizon has a step)
        quiet = (seen <= self.teammate) & (planned <= self.teammate)
        if self.maneuver_probability is not None and maneuvering is not None:
            quiet &= maneuvering <= self.maneuver_probability  # (not finite: not quiet either)
        harder = self._team & ~quiet  # (not finite: harder)
        if harder.any():
            self._until[harder] = t + self.hold
        raised = self._team & (self._until >= t)
        if not raised.any():
            return self.static
        self.raised_steps += 1
        out = self.static.copy()
        out[raised] = self.other
        return out
