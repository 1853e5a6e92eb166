"""A vehicle's tracks of the others from its own passive measurements, as its guidance is given them each step.

The tracking filter (``core.tracker``) is kept at its newest measurement's capture time; a late measurement is
predicted to with the own inputs flown since (``core.sensing.OwnHistory``), and what the caller gets is a copy
predicted on to the step's time. A follower's NMPC and safety filter (``core.follower``) and the leader's
see-and-avoid (``core.leader_guard``) use the same tracks, one rule.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .sensing import OwnHistory
from .tracker import PolarTracker

if TYPE_CHECKING:
    from .follower import Measurement

__all__ = ["FAR_AWAY", "Tracks"]

FAR_AWAY = np.array([1.0e6, 0.0, 0.0, 0.0, 30.0, 0.0])
"""Prediction row of a vehicle that is not seen: far outside every collision radius, not moving."""


class Tracks:
    """The others' tracks of one vehicle; call ``update`` once per step with its measurement of that step.

    ``history``: the own inputs flown (recorded by the caller after each step, as it flew them); ``lost_timeout``
    [s]: a vehicle with no measurement arriving for max(lost_timeout, 3 ``sensor_period``) is dropped;
    ``latency_compensation``: a late measurement updates the filter at its capture time (False: as if taken now).
    """

    def __init__(self, tracker: PolarTracker, history: OwnHistory, lost_timeout: float, sensor_period: float,
                 latency_compensation: bool) -> None:
        self.tracker = tracker
        self.history = history
        self.lost_timeout = lost_timeout
        self.sensor_period = sensor_period
        self.latency_compensation = latency_compensation
        self.now = tracker
        """The tracker as the caller saw it this step (a copy predicted on to the step's time, when late)."""
        self.t: float | None = None
        """The capture time [s] the tracker is at (None: no measurement yet)."""
        self.stale = 0
        """Measurements whose stamp was not newer than the filter's newest: refused (never reordered)."""
        self.last_seen = np.full(tracker.x.shape[0], -math.inf)
        """(M,) time [s] a measurement of each vehicle last arrived."""

    @property
    def maneuvering(self) -> NDArray[np.float64] | None:
        """(M,) each track's IMM probability of its manoeuvring model this step (None: a single filter per track)."""
        return self.now.mu[:, -1] if self.now.models == 2 else None

    def update(self, meas: Measurement) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_],
                                                NDArray[np.float64], NDArray[np.float64]]:
        """(M, 6) initial states [rho, lambda, rho_dot, lambda_dot, V_m, gamma_m], (M,) rows measured (and not
        gated), (M,) vehicles lost, (M, 2) estimated [a_T, a_N] [m/s^2], (M,) position sigma [m] at ``meas.t``."""
        tr = self.tracker
        polar = np.array(meas.polar, dtype=np.float64)
        valid = np.array(meas.valid, dtype=bool) & np.all(np.isfinite(polar[:, :tr.dim_z]), axis=1)
        # the tracker stays at its newest measurement's capture time; a late one is predicted to with the own inputs
        # flown since (core.sensing.OwnHistory), and what the caller gets is a copy predicted on to now
        t_c = meas.t if meas.polar_t is None or not self.latency_compensation else float(meas.polar_t)
        used = np.zeros(valid.shape[0], dtype=bool)
        fresh = meas.fresh
        if fresh and self.t is not None and not t_c > self.t + 1e-9:
            self.stale += 1  # older than (or as old as) the filter's newest: refused, counted
            fresh = False
        if fresh:
            if self.t is not None:
                self.history.advance(tr, self.t, t_c)
            used = tr.update(polar, valid)
            self.t = t_c
            self.last_seen[used] = meas.t  # (when it arrived: the lost timeout does not shrink with the latency)
        lost = meas.t - self.last_seen > max(self.lost_timeout, 3.0 * self.sensor_period) + 1e-9
        if lost.any():
            tr.drop(lost)
        now = tr
        if self.t is not None and self.t < meas.t - 1e-9:  # not measured now: the copy predicted on
            now = tr.copy()
            self.history.advance(now, self.t, meas.t)
        own_v, own_g = float(meas.own[0]), float(meas.own[1])
        init, accel, sigma = now.snapshot(own_v, own_g, FAR_AWAY)
        if not (np.isfinite(sigma).all() and np.isfinite(init).all()):  # the tracker's own checks make this rare
            # a broken track gives the solver no NaN margin or state: it is not tracked, as an unmeasured vehicle
            broken = ~(np.isfinite(sigma) & np.isfinite(init).all(axis=1))
            tr.discard(broken)
            if now is not tr:
                now.discard(broken)
            init, accel, sigma = now.snapshot(own_v, own_g, FAR_AWAY)
        self.now = now
        return init, used, ~now.active, accel, sigma
