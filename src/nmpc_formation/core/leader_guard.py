"""The leader's see-and-avoid (``leader.safety_filter``, docs/safety_filter.md "The leader").

The leader flies its scripted profile and nothing in the formation protects it: a follower that has failed and
flies on straight, or an intruder, can fly into it (``safety.yaml``: a failed F1 came to 4.8 m of the leader).
With the key the leader measures every other vehicle with the followers' passive sensor (its own draws,
``core.world.SensorEmulator`` with ``observers=(0,)``), tracks them with the followers' filter (``core.tracks``)
and passes its profile's command through the followers' safety filter (``core.safety_filter``: the same keys,
the same guarantee and assumptions). Whenever the filter does not act the profile's command is flown bit for bit.
The followers are the leader's teammates (``safety_teammate_accel_max_mps2``, watched by the monitor as a
follower's teammates are); intruders are bounded at ``safety_other_accel_max_mps2``.

The intent the leader announces carries what it flies now as its first entry, the profile after it (a follower
in NMPCF sees the avoidance in the intent at once, and the profile it returns to).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .follower import Measurement
from .safety_filter import SafetyStatus, safety_parts
from .scenario import Scenario
from .sensing import OwnHistory
from .solver import SolverSettings
from .tracker import PolarTracker, TrackerSettings
from .tracks import Tracks

__all__ = ["LeaderGuard"]


class LeaderGuard:
    """The leader's tracks of the others and its safety filter; ``step`` once per sampling time."""

    def __init__(self, solver: SolverSettings, tracker: TrackerSettings, others: int, teammates: int,
                 lost_timeout: float = 1.0, sensor_period: float = 0.0, latency_compensation: bool = True) -> None:
        """``others``: the vehicles the leader measures (the followers, then the intruders), the first
        ``teammates`` of them followers; ``lost_timeout``, ``sensor_period``, ``latency_compensation`` as a
        follower's (``core.follower.FollowerConfig``)."""
        self.solver = solver
        self.filter, self.bounds, self.monitor = safety_parts(solver, others, teammates)
        history = OwnHistory(solver.dt, int(math.ceil(12.0 / solver.dt)) + 2)  # the own inputs over the latest 12 s
        self.tracks = Tracks(PolarTracker(others, tracker), history, lost_timeout, sensor_period,
                             latency_compensation)
        self._flown: NDArray[np.float64] | None = np.zeros(2) if self.filter.settings.lagged else None
        """With an airframe lag: the acceleration the airframe flies [a_T, a_N] (the lag's state)."""
        self.interventions = 0
        """Steps whose profile command the filter changed."""
        self.infeasible = 0
        """Steps where no command kept the filter's barrier (its best effort was flown)."""

    @classmethod
    def from_scenario(cls, sc: Scenario) -> LeaderGuard:
        """The guard of ``sc``'s leader: its controller's safety keys and envelope, the followers' tracking filter
        (the estimator's keys; every row is flown as a follower's non-leader tracks are), the sensors' noise."""
        s, est, m = sc.controller, sc.estimator, sc.sensors
        psd = est.maneuver_jerk_psd if est.others_maneuver_jerk_psd is None else est.others_maneuver_jerk_psd
        tracker = TrackerSettings(
            dt=s.dt, sigma_range=m.range_noise, sigma_los=m.los_noise, rates_measured=m.rates == "measured",
            jerk_psd=est.jerk_psd, maneuver_jerk_psd=psd, v_min=s.v_min, rho_min=s.rho_min,
            range_noise_ref=m.range_noise_ref, range_noise_exponent=m.range_noise_exponent)
        return cls(s, tracker, len(sc.all_names) - 1, len(sc.followers),
                   sensor_period=0.0 if m.rate_hz is None else 1.0 / m.rate_hz,
                   latency_compensation=m.latency_compensation)

    @property
    def raised(self) -> int:
        """Steps at which a follower seen flying harder than the teammate bound had the others' bound."""
        return 0 if self.monitor is None else self.monitor.raised_steps

    def step(self, meas: Measurement, command: NDArray[np.float64]) -> tuple[NDArray[np.float64], SafetyStatus]:
        """The command [a_T, a_N] [m/s^2] the leader flies at ``meas.t`` instead of its profile's ``command`` (the
        same array values whenever the filter does not act), and what the filter did."""
        init, _, lost, estimate, _ = self.tracks.update(meas)
        bounds = self.bounds if self.monitor is None else self.monitor.bounds(meas.t, estimate, estimate[None],
                                                                              self.tracks.maneuvering)
        own = np.asarray(meas.own, dtype=np.float64)
        cmd, status = self.filter.filter_tracks(np.asarray(command, dtype=np.float64), own, init, self.tracks.now.p,
                                                lost, flown=self._flown, accel_max=bounds)
        self.interventions += status.active
        self.infeasible += status.infeasible
        if self._flown is not None:  # the airframe's lag flies this command over the coming step
            a_t, a_n = self.filter.settings.lag_coefficients(self.solver.dt)
            self._flown = np.array([a_t * self._flown[0] + (1.0 - a_t) * cmd[0],
                                    a_n * self._flown[1] + (1.0 - a_n) * cmd[1]])
        flown = cmd.copy() if self._flown is None else self._flown.copy()
        self.tracks.history.record(meas.t, float(own[0]), float(own[1]), flown)
        return cmd, status
