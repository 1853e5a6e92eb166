"""Follower node: one follower's onboard guidance (core FollowerController) between its sensors and its command.

It subscribes to its own sensor topics only (nav, polar), /clock and, when the radio is used, the
intents of the leader and of the other followers; it never sees the truth. Per step it publishes
cmd_accel, its own intent and a /diagnostics status (mode in use, solver effort, estimate, link).

Which inputs make step k is the core's rule (``core.step_inputs``, as ``core.simulator.run_scenario``
flies it in-process): lockstep, nav and polar of step k with the leader's intent of k and the other
followers' of k-1; an intent missing ``intent_grace_s`` (wall) marks its link lost, sensors missing
``sensor_grace_s`` make the step a dropout flown on the prediction. Sensors are checked row by row
(core ``measurement_check``, ``MeasurementGate``): an implausible or physically impossible row or own
state is refused alone, the rest is used. Realtime: a step is solved as soon as its sensors are in
(``trigger: arrival``; or on a wall timer at dt, ``trigger: timer``), with the latest intents no older
than ``intent_timeout_s``; steps skipped are counted. Latency and missed deadlines are the simulator's
(core ``step_latency``: truth to command on its clock), not measured here.

The slots it flies at step k are core ``slot_changes.SlotSchedule``'s: the scenario's mission in force, or a later
slot request the leader relayed (topics.slots, read only when it listens to the leader's intent).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.errors import FormationError, MeasurementError
from ..core.follower import FollowerOutput, Intent
from ..core.measurement_check import MeasurementGate, wrap_angle
from ..core.noncooperative import has_failed
from ..core.radio import IntentReceiver
from ..core.sensing import SensorSchedule
from ..core.simulator import make_followers, plausibility_limits
from ..core.slot_changes import PATIENCE_STEPS
from ..core.step_clock import StepClock
from ..core.step_inputs import EarlyMessages, IntentInbox, SensorInbox, listens
from ..core.warmup import warm_up
from ..core.world import seen_at_start
from ..interfaces import topics
from . import convert, qos
from .clock_share import ClockShare
from .common import LogThrottle, StatusRate, sequence_number, wall, while_up, write_json
from .follower_diag import follower_report, follower_status
from .follower_intents import IntentSubscriptions
from .follower_slots import SlotRequests
from .follower_stats import FollowerStats
from .intent_hub import Decoded, IntentCheck, IntentHub
from .node_log import NodeLog
from .params import read_follower
from .run import run_node, spin_by_parameter
from .slack import Slack

__all__ = ["FollowerNode", "ACTIVE_MODE", "main"]

ACTIVE_MODE = {"intent": "nmpcf", "estimate": "nmpcf-m", "zero": "nmpcf-zero"}
"""Mode in use, from where the leader's acceleration came this step."""


class FollowerNode(Node):
    def __init__(self, namespace: str | None = None, overrides: dict[str, Any] | None = None,
                 hub: IntentHub | None = None, clock_share: ClockShare | None = None,
                 slack: Slack | None = None) -> None:
        """``namespace``, ``overrides`` (parameters over the process's -p and params file), ``hub``, ``clock_share``
        (the intent and /clock readers it shares) and ``slack`` (its work that can wait for the others, realtime): for a
        process that flies several followers (``ros.follower_group``); by default the process's own ``__ns`` and
        parameters, readers of its own and no slack."""
        super().__init__("follower", namespace=namespace,
                         parameter_overrides=[Parameter(k, value=v) for k, v in (overrides or {}).items()])
        self.log = NodeLog(self)  # (rclpy's logger reads its caller's source: 1-2 ms a line, in the step)
        p = self.p = read_follower(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.steps = sc.steps
        self.lockstep = p.timing == "lockstep"
        self.ctl = next(c for c in make_followers(sc, p.mode) if c.config.name == p.name)
        self.others = self.ctl.config.others
        self.leader = self.others[0]
        self.accel_limit = self.ctl.config.accel_limit
        self.fails_at = next((f.fails_at for f in sc.followers if f.name == p.name), None)  # followers.<F>.fails_at_s
        self.gate = MeasurementGate(plausibility_limits(sc, p.max_speed_mps, p.max_range_m), len(self.others))
        # the team's radio: an intruder sends nothing (core.noncooperative), so none is listened to or waited for
        self.senders: tuple[str, ...] = (tuple(n for n in self.others if n in sc.names)
                                         if listens(p.communication, p.mode) else ())
        # first the vehicles it sees at the start (the leader always); core listening says which after each step
        seen = seen_at_start(sc)[p.name]
        first = tuple(s for s in self.senders if s == self.leader or s in seen)
        # the scenario's radio (communication.latency_s, loss_probability, burst), drawn here, at the receiver, with the
        # scenario's seed: per link, and a lost intent is known lost (not waited for), as in-process (core.radio)
        # (realtime: the same channel judges every intent that came over DDS once its latency is over, on sim time)
        self.radio = (IntentReceiver(sc.radio, sc.seed, p.name, self.leader, self.dt)
                      if self.senders and not sc.radio.ideal else None)
        lockstep_radio = self.radio if self.lockstep else None
        self.inbox = IntentInbox(first, self.leader, self.lockstep, p.intent_grace_s, p.intent_timeout_s,
                                 arriving=None if lockstep_radio is None else lockstep_radio.expected,
                                 keep=0 if lockstep_radio is None else lockstep_radio.delay,
                                 buffered=self.radio is not None)
        self.leader_intent_ages: list[float] = []
        """Age [s] of the leader's intent each step flew with (its time - the intent's stamp), with a radio model."""
        self.active_mode = ""
        # late, rate-limited polar (sensors.latency_s, rate_hz: core.sensing): a polar stamped with its capture step j
        # is step j + delay's; a step whose schedule has none is made from its nav alone, as in-process
        self.schedule = SensorSchedule(sc.sensors, self.dt)
        self.sensors = SensorInbox(len(self.others), p.sensor_grace_s,
                                   None if self.schedule.ideal else lambda k: self.schedule.delivered(k) is not None)
        self.next_k = 0
        self.last_done = -1
        self.last_output: FollowerOutput | None = None
        self.stats = FollowerStats(self.steps)
        self.last_sensor_wall = wall()

        self.clock = StepClock("/clock")
        self.clock_k = -1
        self.log_throttle = LogThrottle(5.0)
        self.status_rate = StatusRate(round(p.diagnostics_period_s / self.dt), self.steps - 1)
        self.early = EarlyMessages()  # messages of a step ahead of /clock, until /clock gets there
        self.horizon = sc.controller.horizon
        sensor_qos = qos.sensor_reader(self.lockstep)  # deep: a flood from another writer must not evict
        # own topics relative to /<team>/<name>; the others' and /clock are the team's (topics.follower_identity)
        own = {s: topics.own_topic(self.get_namespace(), p.name, s)
               for s in (topics.NAV, topics.POLAR, topics.CMD_ACCEL, topics.INTENT, topics.PLAN)}
        clock_topic = topics.in_team(p.team, topics.CLOCK)
        self.clock_share: ClockShare | None = None
        if p.executor == "events":  # /clock read by hand, with MessageInfo, behind a doorbell: the process's share
            self.clock_share = clock_share if clock_share is not None else ClockShare()
            self.sub_clock = self.clock_share.join(self, clock_topic, self._on_clock)
        else:  # /clock first: when it and a sensor are both waiting, the executor takes it first
            self.sub_clock = self.create_subscription(Clock, clock_topic, self._on_clock, qos.CLOCK_READER, raw=True)
        self.sub_nav = self.create_subscription(Odometry, own[topics.NAV], self._on_nav, sensor_qos, raw=True)
        self.polar_cdr = convert.PolarCdr(self.others)  # raw: the emulator's layout read as views, others in full
        self.sub_polar = self.create_subscription(JointState, own[topics.POLAR], self._on_polar, sensor_qos, raw=True)
        self.hub = hub if hub is not None else IntentHub()
        self.intents = IntentSubscriptions(self, p.team, self._on_intent, first, self.hub,
                                           IntentCheck(self.dt, self.accel_limit, self.horizon))
        # realtime in a group: its intent out and the intents in wait until the group has answered (ros.slack)
        self.slack = slack if not self.lockstep else None
        if self.slack is not None:
            self.slack.join(self, lambda: self.last_done < min(self.clock_k, self.steps - 1))
            self.hub.defer_to(self.slack.defer)
        self.pub_cmd = self.create_publisher(AccelStamped, own[topics.CMD_ACCEL], qos.COMMAND)
        self.pub_intent = (self.create_publisher(MultiDOFJointTrajectory, own[topics.INTENT], qos.INTENT)
                           if p.communication else None)
        self.pub_plan = (self.create_publisher(MultiDOFJointTrajectory, own[topics.PLAN], qos.INTENT)
                         if p.publish_plan else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        # the scenario's missions and the relayed slot requests, flown once the leader's status announced them
        self.slots = SlotRequests(sc, self.leader, topics.in_team(p.team, "/leader"))
        self.sub_slots = (self.create_subscription(JointState, topics.in_team(p.team, topics.slots(self.leader)),
                                                   self._on_slots, qos.SLOTS, raw=True) if self.senders else None)
        self.sub_leader_status = (self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_status,
                                                           qos.DIAGNOSTICS, raw=True) if self.senders else None)
        # lockstep: the grace waits (20 Hz); realtime: only the readiness status before the first step
        self.poll = self.create_timer(0.05 if self.lockstep else 0.25, self._on_poll)
        # a step on a wall timer (trigger: timer) at dt; else only the 'no sensors' warning
        self.watchdog = self.create_timer(self.dt if p.trigger == "timer" and not self.lockstep else 1.0,
                                          self._on_watchdog)
        warm_up()  # load the cached numba kernels now (DDS discovery goes on meanwhile), not in the first step
        self.log.info(f"{p.name}: mode {p.mode}, {p.timing}, slot {p.slot}, "
                      f"listening to {list(self.inbox.senders) or 'no intents'}")
        if self.radio is not None and not self.lockstep:
            self.log.info(f"radio: latency {sc.radio.latency_s:g} s ({self.radio.delay} steps) and losses on top of "
                          f"DDS, on simulated time; intents older than {sc.radio.intent_max_age_s:g} s not used")

    # --- inputs --------------------------------------------------------------------------------------
    def _listen(self, k: int, lost: tuple[str, ...]) -> None:
        """After step k: listen to the followers seen again, no longer to the ones lost (``IntentSubscriptions``)."""
        added, dropped = self.intents.listen(self.inbox, self.senders, self.leader, lost)
        if added or dropped:
            self.stats.listening_changes += 1
            if self.log_throttle.due(f"listen +{added} -{dropped}"):  # at the edge of sight: one line in 5 s
                self.log.info(f"t = {k * self.dt:.1f} s: listening to {list(self.inbox.senders)}"
                              f"{' (+' + ','.join(added) + ')' if added else ''}"
                              f"{' (-' + ','.join(dropped) + ': out of sight)' if dropped else ''}")

    def _reject(self, kind: str, exc: Exception) -> None:
        self.stats.reject(kind)
        if self.log_throttle.due(kind):
            self.log.warning(f"rejected {kind} ({self.stats.rejected[kind]} so far): {exc}")

    def _early(self, k: int, retry: Callable[[], None]) -> bool:
        """A message of step k ahead of /clock, kept until /clock gets there (core ``EarlyMessages``): True."""
        return self.early.keep(k, self.clock_k, retry)

    def _check_step(self, k: int, what: str, sensor: bool) -> None:
        """Contextual checks: a sensor of a step already solved, anything more than one step past /clock."""
        if sensor and k <= self.last_done:
            msg = f"{what} of step {k}: step {self.last_done} is already solved (out of order or repeated)"
            raise MeasurementError(msg)
        if k > self.clock_k + 1:
            msg = f"{what} of step {k}: more than one step past /clock (step {self.clock_k})"
            raise MeasurementError(msg)

    def _on_nav(self, data: bytes, again: bool = False) -> None:
        if not again:  # (again: kept early, now that /clock is there)
            self._drain_clock()
            self.stats.receive("nav")
        try:  # raw: 4x cheaper than rclpy's Odometry (interfaces.step_cdr)
            k, own = convert.nav_from_msg(convert.odometry_view(data, f"nav of {self.p.name}"), self.p.name, self.dt)
            if self._early(k, lambda: self._on_nav(data, again=True)):
                return
            self._check_step(k, "nav", True)
            reason = self.gate.check_nav(k * self.dt, own)
            if reason:
                self.stats.refuse_nav(reason)
                raise MeasurementError(f"nav of step {k}: {self.gate.describe_nav(k * self.dt, own, reason)}")
        except MeasurementError as exc:
            self._reject("nav", exc)
            return
        self.sensors.offer_nav(k, own)
        self._due(k)
        self._try_step()

    def _on_polar(self, data: bytes, again: bool = False) -> None:
        if not again:
            self._drain_clock()
            self.stats.receive("polar")
        try:
            k, polar = convert.polar_of(self.polar_cdr, data, self.p.name, self.others, self.dt)
            captured, k = k, k + self.schedule.delay  # stamped with its capture step: the step it is delivered at
            if self._early(k, lambda: self._on_polar(data, again=True)):
                return
            self._check_step(k, "polar", True)
        except MeasurementError as exc:
            self._reject("polar", exc)
            return
        check = self.gate.check_rows(k * self.dt, polar)
        clean = not check.refused
        if not clean:  # the message counts once as a rejected input; each refused row by its reason
            for j in check.refused:
                self.stats.refuse_row(check.reasons[j])
            j = check.refused[0]
            what = self.gate.describe(polar, j, check.reasons[j], self.others[j])
            self._reject("polar", MeasurementError(
                f"polar of step {k}: {what}; {len(check.refused)} of {len(self.others)} rows refused, the others used"))
        polar[~check.valid] = np.nan
        self.sensors.offer_polar(k, polar, check.valid, clean)
        self.sensors.stamps[k] = captured
        self._due(k)
        self._try_step()

    def _on_intent(self, sender: str, decoded: Decoded, again: bool = False) -> None:
        """An intent from the process's ``IntentHub``: decoded and checked there (once for every follower of the
        process), the checks of this step here."""
        if not again:
            self._drain_clock()
            self.stats.receive(f"intent:{sender}")
        if sender not in self.intents.subs:  # kept early, and out of sight since: no longer wanted
            return
        try:
            if isinstance(decoded, MeasurementError):
                raise decoded
            k, intent = decoded
            if self._early(k, lambda: self._on_intent(sender, decoded, again=True)):
                return
            self._check_step(k, f"intent of {sender}", False)
        except MeasurementError as exc:
            self._reject(f"intent:{sender}", exc)
            return
        self.inbox.offer(sender, k, intent)
        if self.lockstep:  # (realtime: a step is its sensors' arrival or the timer; an intent waits in the inbox)
            self._try_step()

    def _on_slots(self, data: bytes) -> None:
        """A slot request the leader relayed (its size checked before it is decoded), kept by its effective step once
        the leader's status announced it; one that comes after that step was solved (late: the leader relays two steps
        ahead; never seen in the lockstep measurements of docs/ros.md) is flown from the next step. The report keeps
        the last MAX_KEPT of them."""
        self.stats.receive("slots")
        try:
            k, use = self.slots.offer(data, self.last_done)
        except FormationError as exc:
            self._reject("slots", exc)
            return
        if use is None:
            self._drop_unannounced()  # (pushed out by this one)
            if self.log_throttle.due("slots unannounced"):
                self.log.info(f"slot request of step {k} (t = {k * self.dt:.1f} s) in: not flown until the leader's "
                              "status announces it")
            return
        self._log_slots(k, use)

    def _drop_unannounced(self) -> None:
        """Refuse the relays the leader never announced (a rogue's): PATIENCE_STEPS past their step, or pushed out."""
        for _ in range(self.slots.expire(self.last_done)):
            self._reject("slots_not_announced", MeasurementError(
                f"slot request not announced by the leader within {PATIENCE_STEPS} steps: not flown"))

    def _on_status(self, data: bytes) -> None:
        """/diagnostics: the leader's status announces the relays it made (the others' statuses are skipped)."""
        for k, use in self.slots.on_status(data, self.last_done):
            self._log_slots(k, use)

    def _log_slots(self, k: int, use: int) -> None:
        log = self.log.info if use == k else self.log.warning
        log(f"slot request of step {k} (t = {k * self.dt:.1f} s) flown, {k - self.last_done} steps ahead of the last "
            f"solved step" + ("" if use == k else f": late, flown from step {use}") +
            f" ({self.slots.accepted} so far)", throttle_duration_sec=1.0)

    def _drain_clock(self) -> None:
        """EventsExecutor: take the /clock messages that arrived (before any input that depends on them), for every
        follower of the process (``ClockShare``)."""
        if self.clock_share is not None:
            self.clock_share.drain()

    def destroy_node(self) -> None:
        if self.clock_share is not None:
            self.clock_share.leave(self._on_clock)
        if self.slack is not None:  # what still waits: its last intents, not sent on a closing participant
            self.slack.drop()
        super().destroy_node()

    def _on_clock(self, data: bytes, info: Any) -> None:
        """A /clock step is believed by the core StepClock rule: from the writer that has been publishing it. Raw CDR
        read by the project's codec: a malformed one is refused and counted (rmw used to drop it uncounted, with a
        multi-line rcutils error on stderr for each)."""
        try:
            k = convert.step_of(convert.clock_view(data, "/clock").clock, self.dt, "/clock")
            self.clock.offer(k, sequence_number(info))
        except MeasurementError as exc:
            self._reject("clock", exc)
            return
        self.clock_k = k
        for retry in self.early.release(k):
            retry()

    def _due(self, k: int) -> None:
        """A sensor of step k is in (lockstep): the others of the step are due within sensor_grace_s from now.

        Not /clock: a /clock jump that another writer made look confirmed would then drop a step's sensors."""
        if self.lockstep and k >= self.next_k:
            self.sensors.mark_due(k, wall())

    # --- stepping ------------------------------------------------------------------------------------
    def _try_step(self) -> None:
        if self.lockstep:
            self._try_lockstep()
        elif self.p.trigger == "arrival":
            self._try_realtime()

    def _try_lockstep(self) -> None:
        while self.next_k < self.steps:
            k = self.next_k
            if not self.sensors.complete(k):
                later = self.sensors.first_after(k)
                if later is not None:
                    # the simulator went on without us (we were too late): catch up, never solve old steps
                    k = self.next_k = later
                    self.stats.skipped_steps += 1
                    self.log.warning(f"t = {k * self.dt:.1f} s: sensors of earlier steps missing; "
                                     "the simulator went on, catching up", throttle_duration_sec=5.0)
                elif not self._sensor_dropout(k):
                    return
            intents = self.inbox.lockstep_intents(k, wall())
            if intents is None:
                return  # an intent it expects is missing: wait for it, at most intent_grace_s
            self._step(k, intents, f"no intent within {self.p.intent_grace_s:g} s (wall) of the sensors")

    def _sensor_dropout(self, k: int) -> bool:
        """Step k's sensors are late or partly refused: once sensor_grace_s is over, fly on what is there
        and on the prediction (True); before that, or with no own state at all yet, wait (False)."""
        missing = self.sensors.dropout(k, wall(), self._predicted_own)
        if missing is None:
            return False
        if missing:
            self.stats.sensor_dropouts += 1
            self.log.warning(
                f"t = {k * self.dt:.1f} s: no valid {' and '.join(missing)} of step {k} within "
                f"{self.p.sensor_grace_s:g} s (wall): a dropout, flying on the prediction "
                f"({self.stats.sensor_dropouts} such steps so far)", throttle_duration_sec=5.0)
        return True

    def _predicted_own(self, k: int) -> np.ndarray | None:
        """The own state (V, gamma) the last solve predicted for step k (None: no solve yet)."""
        out = self.last_output
        if out is None:
            return None  # nothing to predict our own speed and heading from: wait for the simulator
        own = out.result.own_states[min(k - self.last_done, out.result.own_states.shape[0] - 1)].copy()
        own[1] = float(wrap_angle(own[1]))
        return own

    def _try_realtime(self) -> None:
        # a polar with refused rows is not a step's sensors: another writer's garbage would take the step
        newest = self.sensors.newest_complete_after(self.last_done)
        if newest is None:
            return
        k = newest
        if self.last_done >= 0 and k > self.last_done + 1:
            self.stats.skipped_steps += k - self.last_done - 1
        self.hub.deliver_arrived()  # the intents that came before this step, still raw (ros.slack)
        intents = self.inbox.realtime_intents(k * self.dt)
        if k < self.steps:
            self._step(k, intents, f"no intent younger than {self.p.intent_timeout_s:g} s")

    def _step(self, k: int, intents: dict[str, Intent], why_lost: str) -> None:
        t = k * self.dt
        self.last_sensor_wall = wall()
        for s, up in self.inbox.update_links(k, intents):
            msg = f"t = {t:.1f} s: link to {s} {'back' if up else 'lost'}" + ("" if up else f" ({why_lost})")
            self.log.warning(msg) if not up else self.log.info(msg)
            self.stats.switches.append({"t_s": t, "step": k, "link": s, "state": "up" if up else "lost"})
        stamp = self.sensors.stamps.get(k)  # (before take: a polar of the step, or None)
        own, polar, valid, predicted = self.sensors.take(k)
        meas = convert.measurement_from(k, self.dt, own, polar, valid)
        if not self.schedule.ideal:  # a late polar: its capture time; none this step: not fresh (core.sensing)
            meas = dataclasses.replace(meas, polar_t=None if stamp is None else stamp * self.dt,
                                       fresh=stamp is not None)
        self.gate.commit(t, None if predicted else own, polar, valid)
        rho_d, theta_d = self.slots.schedule.slot(k, self.p.slot)  # the mission in force or a later relayed request
        if self.radio is not None:  # the newest intent each link let through, if young enough (core.radio)
            if self.p.comm_failure_at is not None and t >= self.p.comm_failure_at:
                self.radio.clear()
            intents = (self.radio.deliver(k, t, self.inbox.senders, intents) if self.lockstep
                       else self.radio.deliver_buffered(k, t, self.inbox.senders, self.inbox.buffers))
            if self.leader in intents:
                self.leader_intent_ages.append(t - intents[self.leader].t0)
        try:  # a failed follower (core noncooperative rule) solves and sends nothing: command 0, as in-process
            out = None if has_failed(self.fails_at, t) else self.ctl.step(meas, rho_d, theta_d, intents)
        except (FormationError, ValueError, FloatingPointError) as exc:
            self.stats.solver_failures += 1
            self.log.error(f"t = {t:.1f} s: guidance failed ({exc}); flying straight",
                           throttle_duration_sec=5.0)
            out = None
        fail = self.p.comm_failure_at  # the radio's intent until it fails; the local plan (--viz) always
        pubs = [] if out is None else [pub for pub, on in ((self.pub_intent, fail is None or (k + 1) * self.dt < fail),
                                                           (self.pub_plan, True)) if pub is not None and on]
        accel = None if out is None or not pubs else out.intent.accel
        cmd = convert.accel_cdr(self.p.name, k, self.dt, np.zeros(2) if out is None else out.command)
        if self.slack is None:  # alone (never busy) or lockstep: intent, then command, as it always flew
            if accel is not None:
                self._publish_intent(pubs, k, accel)
            self.pub_cmd.publish(cmd)
        else:  # in a group: the command first, the intent for step k + 1 once the group has answered (ros.slack)
            self.pub_cmd.publish(cmd)
            if accel is not None:
                held = accel.copy()
                self.slack.defer(lambda: self._publish_intent(pubs, k, held))
        self.last_done = k
        self.next_k = k + 1
        self._drop_unannounced()
        self.sensors.forget_through(k)
        if self.lockstep:
            self.inbox.forget_before(k)
        if out is not None:
            self.last_output = out
            self.stats.record_safety(out.safety)
            if self.senders:
                self._listen(k, out.lost)
            self.stats.iterations[k] = out.result.iterations
            self.stats.solve_time[k] = out.result.solve_time_s
            mode = ACTIVE_MODE[out.sources[0]]
            if mode != self.active_mode:
                if self.active_mode:
                    self.log.warning(f"t = {t:.1f} s: mode {self.active_mode} -> {mode}")
                    self.stats.switches.append({"t_s": t, "step": k, "mode_from": self.active_mode, "mode_to": mode})
                self.active_mode = mode
        self._publish_diag(k)
        if k == self.steps - 1:
            self.write_report()
        self.hub.flush()  # intents kept for a sender it began to listen to (IntentHub), now that the step is done
        if self.slack is not None:
            self.slack.run()

    def _publish_intent(self, pubs: list[Any], k: int, accel: np.ndarray) -> None:
        """Its intent of step k (accelerations over the horizon, (N, 2) [m/s^2]) on ``pubs``."""
        plan = convert.intent_cdr(self.p.name, k, self.dt, accel)
        for pub in pubs:
            pub.publish(plan)

    # --- timers --------------------------------------------------------------------------------------
    def _on_poll(self) -> None:
        while_up(self, self._poll)

    def _poll(self) -> None:
        self._drain_clock()
        if self.lockstep and self.inbox.grace_over(wall()):
            self._try_lockstep()
        if self.lockstep and self.inbox.grace_until is None and self.sensors.grace_over(self.next_k, wall()):
            self._try_lockstep()
        if self.last_done < 0:
            self._publish_diag(-1)

    def _on_watchdog(self) -> None:
        while_up(self, self._watchdog)

    def _watchdog(self) -> None:
        if not self.lockstep and self.p.trigger == "timer":
            self._try_realtime()
        if (not self.lockstep and 0 <= self.last_done < self.steps - 1
                and wall() - self.last_sensor_wall > 2 * self.dt and self.log_throttle.due("no sensors")):
                self.log.warning(f"no sensors for {wall() - self.last_sensor_wall:.2f} s")

    def ready(self) -> bool:
        """Every input has a writer and the command a reader (the status before the first step says so)."""
        subs = [self.sub_nav, self.sub_polar, self.sub_clock, *self.intents.subs.values()]
        return all(s.get_publisher_count() > 0 for s in subs) and self.pub_cmd.get_subscription_count() > 0

    def _publish_diag(self, k: int) -> None:
        msg = follower_status(self, k)
        if msg is not None:
            self.pub_diag.publish(msg)

    def write_report(self) -> None:
        """Write the JSON summary: at the last step, and again at shutdown with what came after it."""
        if self.slack is not None and self.context.ok():  # intents still raw counted in (not after Ctrl-C's shutdown)
            self.hub.deliver_arrived()
        if self.p.report_path:
            write_json(self.p.report_path, follower_report(self))


def main(args: list[str] | None = None) -> None:
    run_node("follower", FollowerNode, args, spin=spin_by_parameter, at_exit=FollowerNode.write_report)


if __name__ == "__main__":
    main()
