"""The leader node's own sensors (``leader.safety_filter``): its nav and polar topics, read and screened as a follower
node reads its own, and each step's measurement for the core ``LeaderGuard`` once they are in.

The sensor emulator publishes them after the followers' (core ``world.leader_sensors``: the leader's own draws). A
malformed message, one of a step already flown or too far ahead, and an implausible nav or polar row are refused,
counted (``Refusals``) and logged as they come (one line per input at most every 5 s), never used. In lockstep a
step waits for its nav and, when the schedule delivers one, its polar (core ``step_inputs.SensorInbox``) at most
``sensor_grace_s`` of wall time after the first came; then it flies on what is there (a missing nav: the last one
dead-reckoned with the last command; counted as a dropout).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..core.errors import MeasurementError
from ..core.follower import Measurement
from ..core.measurement_check import MeasurementGate
from ..core.scenario import Scenario
from ..core.sensing import SensorSchedule
from ..core.simulator import plausibility_limits
from ..core.step_inputs import EARLY_STEPS, SensorInbox
from ..interfaces import topics
from . import convert, qos
from .common import Refusals

__all__ = ["LeaderSensing"]


class LeaderSensing:
    """The leader's nav and polar subscriptions; ``measurement(k)`` when step k may fly."""

    def __init__(self, node: Node, sc: Scenario, lockstep: bool, grace_s: float, refusals: Refusals,
                 on_input: Callable[[], None], warn: Callable[[str, str], None] = lambda key, line: None) -> None:
        self.dt = sc.controller.dt
        self.name = sc.leader.name
        self.others = tuple(n for n in sc.all_names if n != self.name)
        self.schedule = SensorSchedule(sc.sensors, self.dt)
        sch = self.schedule
        self.inbox = SensorInbox(len(self.others), grace_s,
                                 None if sch.ideal else lambda k: sch.delivered(k) is not None)
        self.gate = MeasurementGate(plausibility_limits(sc), len(self.others))
        self.refusals = refusals
        self.warn = warn
        """warn(key, line): a refusal's log line (the node throttles it per key), as a follower logs its own."""
        self.on_input = on_input
        self.lockstep = lockstep
        self.clock_k = -1
        self.done_k = -1
        self.dropouts = 0
        """Steps flown without their nav or polar (the grace was over)."""
        self._last: tuple[int, NDArray[np.float64], NDArray[np.float64]] | None = None  # step, own, command flown
        self.polar_cdr = convert.PolarCdr(list(self.others))
        rel = topics.relative
        reader = qos.sensor_reader(lockstep)
        self.sub_nav = node.create_subscription(Odometry, rel(topics.nav(self.name)), self._on_nav, reader, raw=True)
        self.sub_polar = node.create_subscription(JointState, rel(topics.polar(self.name)), self._on_polar, reader,
                                                  raw=True)

    def at_clock(self, k: int) -> None:
        """/clock is at step ``k``: only step k can fly now (the node flies the /clock step), so the sensors of
        older steps are forgotten (the inbox stays within the steps still to come, whatever the writers send)."""
        self.clock_k = k
        self.inbox.forget_through(k - 1)

    def _check_step(self, k: int, what: str) -> None:
        if k <= self.done_k:
            raise MeasurementError(f"{what} of step {k}: step {self.done_k} is already flown (out of order or "
                                   "repeated)")
        if k > self.clock_k + 1 + EARLY_STEPS:
            raise MeasurementError(f"{what} of step {k}: more than {EARLY_STEPS + 1} steps past /clock "
                                   f"(step {self.clock_k})")

    def _refuse(self, kind: str, exc: MeasurementError, reason: str | None = None) -> None:
        n = self.refusals.count(f"{kind}:{self.name}", reason or str(getattr(exc, "reason", "malformed")))
        self.warn(kind, f"rejected {kind} ({n} refusals so far): {exc}")

    def _on_nav(self, data: bytes) -> None:
        try:
            k, own = convert.nav_from_msg(convert.odometry_view(data, f"nav of {self.name}"), self.name, self.dt)
            self._check_step(k, "nav")
            reason = self.gate.check_nav(k * self.dt, own)
            if reason:
                raise MeasurementError(f"nav of step {k}: {self.gate.describe_nav(k * self.dt, own, reason)}")
        except MeasurementError as exc:
            self._refuse("nav", exc)
            return
        self.inbox.offer_nav(k, own)
        if self.lockstep:
            self.inbox.mark_due(k, time.monotonic())
        self.on_input()

    def _on_polar(self, data: bytes) -> None:
        try:
            k, polar = convert.polar_of(self.polar_cdr, data, self.name, list(self.others), self.dt)
            captured, k = k, k + self.schedule.delay  # stamped with its capture step: the step it is delivered at
            self._check_step(k, "polar")
        except MeasurementError as exc:
            self._refuse("polar", exc)
            return
        check = self.gate.check_rows(k * self.dt, polar)
        if check.refused:  # the message counts once; its refused rows are not used, the others are
            j = check.refused[0]
            what = self.gate.describe(polar, j, check.reasons[j], self.others[j])
            self._refuse("polar", MeasurementError(f"polar of step {k}: {what}; {len(check.refused)} of "
                                                   f"{len(self.others)} rows refused, the others used"),
                         "implausible rows")
        polar[~check.valid] = np.nan
        self.inbox.offer_polar(k, polar, check.valid, not check.refused)
        self.inbox.stamps[k] = captured
        if self.lockstep:
            self.inbox.mark_due(k, time.monotonic())
        self.on_input()

    def _predicted_own(self, k: int) -> NDArray[np.float64] | None:
        """The own state (V, gamma) of step k dead-reckoned from the last nav with the command flown since."""
        if self._last is None:
            return None
        k0, own, u = self._last
        span = (k - k0) * self.dt
        v = max(float(own[0]) + float(u[0]) * span, 1.0)
        gamma = float(own[1]) + float(u[1]) / max(float(own[0]), 1.0) * span
        return np.array([v, math.atan2(math.sin(gamma), math.cos(gamma))])

    def measurement(self, k: int) -> Measurement | None:
        """Step ``k``'s measurement once its sensors are in (in lockstep also once its grace is over: what is there);
        None: wait (realtime: a step whose sensors are not all in is not flown, as a follower's; the simulator holds
        the leader's last command)."""
        if not self.inbox.complete(k):
            if not self.lockstep:
                return None
            missing = self.inbox.dropout(k, time.monotonic(), self._predicted_own)
            if missing is None:
                return None
            if missing:
                self.dropouts += 1
        stamp = self.inbox.stamps.get(k)
        own, polar, valid, predicted = self.inbox.take(k)
        meas = convert.measurement_from(k, self.dt, own, polar, valid)
        if not self.schedule.ideal:  # a late polar: its capture time; none this step: not fresh (core.sensing)
            meas = dataclasses.replace(meas, polar_t=None if stamp is None else stamp * self.dt,
                                       fresh=stamp is not None)
        self.gate.commit(k * self.dt, None if predicted else own, polar, valid)
        return meas

    def flown(self, k: int, meas: Measurement, command: NDArray[np.float64]) -> None:
        """Step ``k`` flew ``command`` from ``meas``: its sensors and every older one are forgotten."""
        self.done_k = k
        if math.isfinite(float(meas.own[0])):
            self._last = (k, np.array(meas.own, dtype=np.float64), np.array(command, dtype=np.float64))
        self.inbox.forget_through(k)

    def ready(self) -> bool:
        return self.sub_nav.get_publisher_count() > 0 and self.sub_polar.get_publisher_count() > 0
