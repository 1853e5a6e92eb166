"""Follower node: one follower's onboard guidance (core FollowerController) between its sensors and its command.

It subscribes to its own sensor topics only (nav, polar), /clock and, when the radio is used, the
intents of the leader and of the other followers; it never sees the truth. Per step it publishes
cmd_accel, its own intent and a /diagnostics status (mode in use, solver effort, estimate, link).

Lockstep: step k is solved when nav and polar of step k are in, with the leader's intent of step k
and the other followers' intents of step k-1, as ``core.simulator.run_scenario`` does. An expected
intent that has not come ``intent_grace_s`` of wall time after the sensors marks that link lost;
a lost link is not waited for again (it is used again as soon as its intent of the step is there).
Sensors are checked row by row (core ``measurement_check``): an implausible row of a polar message is
refused alone, the other rows are used; a physically impossible own state or row (core ``MeasurementGate``:
against the last measurement used, the elapsed time, V_max and u_max) is refused the same way. Sensors of step k that have not come (or only with refused
rows) ``sensor_grace_s`` of wall time after the first sensor message of step k make that step a dropout: the follower flies on its prediction (no polar: every row unmeasured; no nav: its
own predicted speed and heading) and commands at once, so the simulator never waits for it.
Realtime: a step is solved as soon as its sensors are in (``trigger: arrival``; or on a wall timer at dt,
``trigger: timer``), with the latest intents no older than ``intent_timeout_s``; latency and missed
deadlines are recorded. A wall timer at dt watches for sensors that stop coming.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.errors import FormationError, MeasurementError
from ..core.follower import FollowerOutput, Intent
from ..core.measurement_check import MeasurementGate, wrap_angle
from ..core.simulator import make_followers, plausibility_limits
from ..core.step_clock import StepClock
from ..core.warmup import warm_up
from ..interfaces import topics
from . import convert, qos
from .common import ERROR, OK, WARN, LogThrottle, diagnostic, sequence_number, status, wall
from .params import read_follower
from .run import run_node

__all__ = ["FollowerNode", "SimWallMap", "FollowerStats", "ACTIVE_MODE", "main"]

EARLY_STEPS = 20
"""How far past /clock (steps) a sensor or intent is kept until /clock gets there (2 s at dt = 0.1 s)."""
EARLY_PER_STEP = 8
"""Messages kept per early step (a step brings nav, polar and one intent per sender)."""

ACTIVE_MODE = {"intent": "nmpcf", "estimate": "nmpcf-m", "zero": "nmpcf-zero"}
"""Mode in use, from where the leader's acceleration came this step."""


class SimWallMap:
    """Wall time at which the simulator published step t: the smallest (wall - t) seen on /clock."""

    def __init__(self) -> None:
        self.offset = math.inf

    def update(self, t: float, wall_now: float) -> None:
        self.offset = min(self.offset, wall_now - t)

    def wall_of(self, t: float) -> float:
        return t + self.offset


class FollowerStats:
    """Per-step bookkeeping of a follower run, and its JSON summary."""

    def __init__(self, steps: int) -> None:
        self.iterations = np.full(steps, -1, dtype=np.int64)
        self.solve_time = np.full(steps, np.nan)
        self.latency: list[float] = []
        self.missed_deadlines = 0
        self.skipped_steps = 0
        self.solver_failures = 0
        self.rejected: dict[str, int] = {}
        self.received: dict[str, int] = {}
        self.refused_rows: dict[str, int] = {}
        self.refused_nav: dict[str, int] = {}
        self.sensor_dropouts = 0
        self.switches: list[dict[str, Any]] = []

    def receive(self, kind: str) -> None:
        self.received[kind] = self.received.get(kind, 0) + 1

    def reject(self, kind: str) -> None:
        self.rejected[kind] = self.rejected.get(kind, 0) + 1

    def refuse_row(self, reason: str) -> None:
        self.refused_rows[reason] = self.refused_rows.get(reason, 0) + 1

    def refuse_nav(self, reason: str) -> None:
        self.refused_nav[reason] = self.refused_nav.get(reason, 0) + 1

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    def summary(self) -> dict[str, Any]:
        done = self.iterations >= 0
        st = self.solve_time[done] * 1e3
        lat = np.array(self.latency) * 1e3
        out: dict[str, Any] = {
            "steps_solved": int(done.sum()),
            "iterations_mean": float(self.iterations[done].mean()) if done.any() else None,
            "iterations_max": int(self.iterations[done].max()) if done.any() else None,
            "solve_time_p50_ms": float(np.percentile(st, 50)) if st.size else None,
            "solve_time_p99_ms": float(np.percentile(st, 99)) if st.size else None,
            "latency_p50_ms": float(np.percentile(lat, 50)) if lat.size else None,
            "latency_p99_ms": float(np.percentile(lat, 99)) if lat.size else None,
            "latency_max_ms": float(lat.max()) if lat.size else None,
            "missed_deadlines": self.missed_deadlines,
            "skipped_steps": self.skipped_steps,
            "solver_failures": self.solver_failures,
            "rejected_inputs": self.rejected_total,
            "rejected_by_input": dict(self.rejected),
            "received_by_input": dict(self.received),
            "refused_rows_by_reason": dict(self.refused_rows),
            "refused_nav_by_reason": dict(self.refused_nav),
            "sensor_dropout_steps": self.sensor_dropouts,
            "switches": list(self.switches),
            "iterations": self.iterations.tolist(),
            "solve_time_s": [None if math.isnan(x) else float(x) for x in self.solve_time],
        }
        return out


class FollowerNode(Node):
    def __init__(self) -> None:
        super().__init__("follower")
        p = self.p = read_follower(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.steps = sc.steps
        self.lockstep = p.timing == "lockstep"
        self.ctl = next(c for c in make_followers(sc, p.mode) if c.config.name == p.name)
        self.others = self.ctl.config.others
        self.leader = self.others[0]
        self.accel_limit = self.ctl.config.accel_limit
        self.gate = MeasurementGate(plausibility_limits(sc, p.max_speed_mps, p.max_range_m), len(self.others))
        self.nav_predicted: set[int] = set()  # steps whose own state is the prediction (a nav dropout)
        listen = p.communication and p.mode in ("nmpcf", "auto")
        self.senders: tuple[str, ...] = self.others if listen else ()
        self.link = {s: True for s in self.senders}
        self.active_mode = ""
        self.nav: dict[int, np.ndarray] = {}
        self.polar: dict[int, tuple[np.ndarray, np.ndarray, bool]] = {}  # k -> polar, valid, no row refused
        self.sensor_due: dict[int, float] = {}  # k -> wall time [s] the first sensor of step k came
        self.intents: dict[str, dict[int, Intent]] = {s: {} for s in self.senders}
        self.next_k = 0
        self.last_done = -1
        self.grace_until: float | None = None
        self.last_output: FollowerOutput | None = None
        self.last_latency = math.nan
        self.stats = FollowerStats(self.steps)
        self.wallmap = SimWallMap()
        self.reported = False
        self.last_sensor_wall = wall()

        self.clock = StepClock("/clock")
        self.clock_k = -1
        self.log_throttle = LogThrottle(5.0)
        self.early: dict[int, list[Callable[[], None]]] = {}  # step -> messages waiting for its /clock
        self.horizon = sc.controller.horizon
        sensor_qos = qos.sensor_reader(self.lockstep)  # deep: a flood from another writer must not evict
        me = p.name
        # /clock first: when it and a sensor are both waiting, the executor takes it first
        self.sub_clock = self.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.sub_nav = self.create_subscription(Odometry, topics.nav(me), self._on_nav, sensor_qos)
        self.sub_polar = self.create_subscription(JointState, topics.polar(me), self._on_polar, sensor_qos)
        # raw: intents are decoded from their CDR bytes (convert.intent_from_cdr), 25x cheaper than rclpy's
        self.sub_intents = [self.create_subscription(MultiDOFJointTrajectory, topics.intent(s),
                                                     lambda m, s=s: self._on_intent(s, m), qos.INTENT_READER,
                                                     raw=True)
                            for s in self.senders]
        self.pub_cmd = self.create_publisher(AccelStamped, topics.cmd_accel(me), qos.COMMAND)
        self.pub_intent = (self.create_publisher(MultiDOFJointTrajectory, topics.intent(me), qos.INTENT)
                           if p.communication else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        self.poll = self.create_timer(0.05, self._on_poll)
        self.watchdog = self.create_timer(self.dt, self._on_watchdog)
        warm_up()  # load the cached numba kernels now (DDS discovery goes on meanwhile), not in the first step
        self.get_logger().info(f"{me}: mode {p.mode}, {p.timing}, slot {p.slot}, "
                               f"listening to {list(self.senders) or 'no intents'}")

    # --- inputs --------------------------------------------------------------------------------------
    def _reject(self, kind: str, exc: Exception) -> None:
        self.stats.reject(kind)
        if self.log_throttle.due(kind):
            self.get_logger().warning(f"rejected {kind} ({self.stats.rejected[kind]} so far): {exc}")

    def _early(self, k: int, retry: Callable[[], None]) -> bool:
        """A message of step k that came before the /clock of step k-1 (True: kept, ``retry`` runs once /clock
        gets there). /clock and the sensors come from different writers, and the executor takes one message per
        topic in turn: a /clock queue filled by another writer used to delay the true /clock behind the sensors,
        which were refused as "more than one step past /clock" and the lockstep follower stalled for good.
        Bounded: at most EARLY_STEPS steps ahead, EARLY_PER_STEP messages per step; beyond, _check_step refuses."""
        if k <= self.clock_k + 1 or k > self.clock_k + 1 + EARLY_STEPS:
            return False
        kept = self.early.setdefault(k, [])
        if len(kept) >= EARLY_PER_STEP:
            return False
        kept.append(retry)
        return True

    def _check_step(self, k: int, what: str, sensor: bool) -> None:
        """Contextual checks: a sensor of a step already solved, anything more than one step past /clock."""
        if sensor and k <= self.last_done:
            msg = f"{what} of step {k}: step {self.last_done} is already solved (out of order or repeated)"
            raise MeasurementError(msg)
        if k > self.clock_k + 1:
            msg = f"{what} of step {k}: more than one step past /clock (step {self.clock_k})"
            raise MeasurementError(msg)

    def _on_nav(self, msg: Odometry, again: bool = False) -> None:
        if not again:  # (again: kept early, now that /clock is there)
            self.stats.receive("nav")
        try:
            k, own = convert.nav_from_msg(msg, self.p.name, self.dt)
            if self._early(k, lambda: self._on_nav(msg, again=True)):
                return
            self._check_step(k, "nav", True)
            reason = self.gate.check_nav(k * self.dt, own)
            if reason:
                self.stats.refuse_nav(reason)
                raise MeasurementError(f"nav of step {k}: {self.gate.describe_nav(k * self.dt, own, reason)}")
        except MeasurementError as exc:
            self._reject("nav", exc)
            return
        self.nav[k] = own
        self._due(k)
        self._try_step()

    def _on_polar(self, msg: JointState, again: bool = False) -> None:
        if not again:
            self.stats.receive("polar")
        try:
            k, polar = convert.polar_rows_from_msg(msg, self.p.name, self.others, self.dt)
            if self._early(k, lambda: self._on_polar(msg, again=True)):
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
        held = self.polar.get(k)
        if held is None or clean or not held[2]:  # a copy with refused rows never replaces a clean one
            self.polar[k] = (polar, check.valid, clean)
        self._due(k)
        self._try_step()

    def _on_intent(self, sender: str, data: bytes, again: bool = False) -> None:
        if not again:
            self.stats.receive(f"intent:{sender}")
        try:
            k, intent = convert.intent_from_cdr(data, sender, self.dt, self.accel_limit, self.horizon)
            if self._early(k, lambda: self._on_intent(sender, data, again=True)):
                return
            self._check_step(k, f"intent of {sender}", False)
            if intent.accel.shape[0] != self.horizon:
                err = f"intent of {sender}: {intent.accel.shape[0]} points: must be the horizon, {self.horizon}"
                raise MeasurementError(err)
        except MeasurementError as exc:
            self._reject(f"intent:{sender}", exc)
            return
        buf = self.intents[sender]
        if self.lockstep:
            buf[k] = intent
        elif not buf or k >= max(buf):
            buf.clear()
            buf[k] = intent
        self._try_step()

    def _on_clock(self, msg: Clock, info: Any) -> None:
        """A /clock step is believed by the core StepClock rule: from the writer that has been publishing it."""
        try:
            k = convert.step_of(msg.clock, self.dt, "/clock")
            self.clock.offer(k, sequence_number(info))
        except MeasurementError as exc:
            self._reject("clock", exc)
            return
        self.clock_k = k
        self.wallmap.update(k * self.dt, wall())
        for kk in sorted(kk for kk in self.early if kk <= k + 1):
            for retry in self.early.pop(kk):
                retry()

    def _due(self, k: int) -> None:
        """A sensor of step k is in (lockstep): the others of the step are due within sensor_grace_s from now.

        Not /clock: a /clock jump that another writer made look confirmed would then drop a step's sensors."""
        if self.lockstep and k >= self.next_k:
            self.sensor_due.setdefault(k, wall())

    # --- stepping ------------------------------------------------------------------------------------
    def _wanted(self, k: int) -> list[tuple[str, int]]:
        """(sender, step of its intent) this step uses: the leader's of step k, the followers' of k-1."""
        return [(s, k if s == self.leader else k - 1) for s in self.senders if (k if s == self.leader else k - 1) >= 0]

    def _try_step(self) -> None:
        if self.lockstep:
            self._try_lockstep()
        elif self.p.trigger == "arrival":
            self._try_realtime()

    def _try_lockstep(self) -> None:
        while self.next_k < self.steps:
            k = self.next_k
            if k not in self.nav or k not in self.polar or not self.polar[k][2]:
                later = [kk for kk in self.nav if kk in self.polar and kk > k]
                if later:
                    # the simulator went on without us (we were too late): catch up, never solve old steps
                    k = self.next_k = min(later)
                    self.stats.skipped_steps += 1
                    self.get_logger().warning(f"t = {k * self.dt:.1f} s: sensors of earlier steps missing; "
                                              "the simulator went on, catching up", throttle_duration_sec=5.0)
                elif not self._sensor_dropout(k):
                    return
            wanted = self._wanted(k)
            missing = [s for s, kk in wanted if self.link[s] and kk not in self.intents[s]]
            if missing:
                now = wall()
                if self.grace_until is None:
                    self.grace_until = now + self.p.intent_grace_s
                    return
                if now < self.grace_until:
                    return
            self.grace_until = None
            intents = {s: self.intents[s][kk] for s, kk in wanted if kk in self.intents[s]}
            self._step(k, intents, f"no intent within {self.p.intent_grace_s:g} s (wall) of the sensors")

    def _sensor_dropout(self, k: int) -> bool:
        """Step k's sensors are late or partly refused: once sensor_grace_s is over, fly on what is there
        and on the prediction (True); before that, or with no own state at all yet, wait (False)."""
        due = self.sensor_due.get(k)
        if due is None or wall() < due + self.p.sensor_grace_s:
            return False
        missing = []
        if k not in self.nav:
            out = self.last_output
            if out is None:
                return False  # nothing to predict our own speed and heading from: wait for the simulator
            own = out.result.own_states[min(k - self.last_done, out.result.own_states.shape[0] - 1)].copy()
            own[1] = float(wrap_angle(own[1]))
            self.nav[k] = own
            self.nav_predicted.add(k)
            missing.append("nav")
        if k not in self.polar:
            m = len(self.others)
            self.polar[k] = (np.full((m, 4), np.nan), np.zeros(m, dtype=bool), True)
            missing.append("polar")
        if missing:
            self.stats.sensor_dropouts += 1
            self.get_logger().warning(
                f"t = {k * self.dt:.1f} s: no valid {' and '.join(missing)} of step {k} within "
                f"{self.p.sensor_grace_s:g} s (wall): a dropout, flying on the prediction "
                f"({self.stats.sensor_dropouts} such steps so far)", throttle_duration_sec=5.0)
        return True

    def _try_realtime(self) -> None:
        # a polar with refused rows is not a step's sensors: another writer's garbage would take the step
        ready = [k for k in self.nav if k in self.polar and self.polar[k][2] and k > self.last_done]
        if not ready:
            return
        k = max(ready)
        if self.last_done >= 0 and k > self.last_done + 1:
            self.stats.skipped_steps += k - self.last_done - 1
            self.stats.missed_deadlines += k - self.last_done - 1
        t = k * self.dt
        intents = {}
        for s in self.senders:
            for intent in self.intents[s].values():
                if abs(t - intent.t0) <= self.p.intent_timeout_s + 1e-9:
                    intents[s] = intent
        if k < self.steps:
            self._step(k, intents, f"no intent younger than {self.p.intent_timeout_s:g} s")

    def _step(self, k: int, intents: dict[str, Intent], why_lost: str) -> None:
        t = k * self.dt
        self.last_sensor_wall = wall()
        for s, _ in self._wanted(k):
            up = s in intents
            if up != self.link[s]:
                self.link[s] = up
                msg = f"t = {t:.1f} s: link to {s} {'back' if up else 'lost'}" + ("" if up else f" ({why_lost})")
                self.get_logger().warning(msg) if not up else self.get_logger().info(msg)
                self.stats.switches.append({"t_s": t, "step": k, "link": s, "state": "up" if up else "lost"})
        own = self.nav.pop(k)
        polar, valid, _ = self.polar.pop(k)
        meas = convert.measurement_from(k, self.dt, own, polar, valid)
        self.gate.commit(t, None if k in self.nav_predicted else own, polar, valid)
        self.nav_predicted = {kk for kk in self.nav_predicted if kk > k}
        rho_d, theta_d = self.sc.mission_at(t).slots[self.p.slot]
        try:
            out = self.ctl.step(meas, rho_d, theta_d, intents)
        except (FormationError, ValueError, FloatingPointError) as exc:
            self.stats.solver_failures += 1
            self.get_logger().error(f"t = {t:.1f} s: guidance failed ({exc}); flying straight",
                                    throttle_duration_sec=5.0)
            out = None
        if out is not None:
            fail = self.p.comm_failure_at
            if self.pub_intent is not None and (fail is None or (k + 1) * self.dt < fail):
                self.pub_intent.publish(convert.intent_to_msg(self.p.name, k, self.dt, out.intent.accel))
            cmd = out.command
        else:
            cmd = np.zeros(2)
        self.pub_cmd.publish(convert.accel_to_msg(self.p.name, k, self.dt, cmd))
        if not self.lockstep and math.isfinite(self.wallmap.offset):
            self.last_latency = wall() - self.wallmap.wall_of(t)
            self.stats.latency.append(self.last_latency)
            if self.last_latency > self.p.deadline_s:
                self.stats.missed_deadlines += 1
        self.last_done = k
        self.next_k = k + 1
        for buf in (self.nav, self.polar, self.sensor_due):
            for old in [kk for kk in buf if kk <= k]:
                del buf[old]
        if self.lockstep:
            for s in self.senders:
                for old in [kk for kk in self.intents[s] if kk < k]:
                    del self.intents[s][old]
        if out is not None:
            self.last_output = out
            self.stats.iterations[k] = out.result.iterations
            self.stats.solve_time[k] = out.result.solve_time_s
            mode = ACTIVE_MODE[out.sources[0]]
            if mode != self.active_mode:
                if self.active_mode:
                    self.get_logger().warning(f"t = {t:.1f} s: mode {self.active_mode} -> {mode}")
                    self.stats.switches.append({"t_s": t, "step": k, "mode_from": self.active_mode, "mode_to": mode})
                self.active_mode = mode
        self._publish_diag(k)
        if k == self.steps - 1:
            self.write_report()

    # --- timers --------------------------------------------------------------------------------------
    def _on_poll(self) -> None:
        if self.lockstep and self.grace_until is not None and wall() >= self.grace_until:
            self._try_lockstep()
        due = self.sensor_due.get(self.next_k)
        if self.lockstep and self.grace_until is None and due is not None and wall() >= due + self.p.sensor_grace_s:
            self._try_lockstep()
        if self.last_done < 0:
            self._publish_diag(-1)

    def _on_watchdog(self) -> None:
        if not self.lockstep and self.p.trigger == "timer":
            self._try_realtime()
        if (not self.lockstep and 0 <= self.last_done < self.steps - 1
                and wall() - self.last_sensor_wall > 2 * self.dt and self.log_throttle.due("no sensors")):
                self.get_logger().warning(f"no sensors for {wall() - self.last_sensor_wall:.2f} s")

    def _ready(self) -> bool:
        subs = [self.sub_nav, self.sub_polar, self.sub_clock, *self.sub_intents]
        return all(s.get_publisher_count() > 0 for s in subs) and self.pub_cmd.get_subscription_count() > 0

    def _publish_diag(self, k: int) -> None:
        out = self.last_output
        lost = [s for s, up in self.link.items() if not up]
        vals: dict[str, Any] = {
            "ready": self._ready() if k < 0 else True, "step": k, "t_s": max(k, 0) * self.dt,
            "mode": self.p.mode, "active_mode": self.active_mode, "timing": self.p.timing,
            "link": ("lost: " + ",".join(lost)) if lost else ("up" if self.senders else "off"),
            "rejected_inputs": self.stats.rejected_total, "solver_failures": self.stats.solver_failures,
            **{f"rejected_{kind.replace(':', '_')}": n for kind, n in sorted(self.stats.rejected.items())},
            "refused_rows": sum(self.stats.refused_rows.values()),
            **{f"refused_rows_{reason}": n for reason, n in sorted(self.stats.refused_rows.items())},
            "refused_nav": sum(self.stats.refused_nav.values()),
            **{f"refused_nav_{reason}": n for reason, n in sorted(self.stats.refused_nav.items())},
            "sensor_dropout_steps": self.stats.sensor_dropouts,
        }
        if out is not None:
            vals.update({"solve_time_ms": out.result.solve_time_s * 1e3, "iterations": out.result.iterations,
                         "solver_status": out.result.status,
                         "leader_accel_source": out.sources[0],
                         "est_leader_a_T_mps2": float(out.estimate[0, 0]),
                         "est_leader_a_N_mps2": float(out.estimate[0, 1]),
                         "leader_lost": out.leader_lost})
            if out.position_sigma is not None:  # the tracking filter: uncertainty and gate refusals per vehicle
                vals["est_leader_sigma_m"] = float(out.position_sigma[0])
                vals.update(self._gate_counts())
        if not self.lockstep:
            vals.update({"latency_ms": self.last_latency * 1e3, "missed_deadlines": self.stats.missed_deadlines})
        level = OK
        if lost or self.stats.rejected_total or self.stats.sensor_dropouts:
            level = WARN
        if out is not None and out.leader_lost or self.stats.solver_failures:
            level = ERROR
        message = f"{self.active_mode or 'waiting'}" + (f", link lost ({','.join(lost)})" if lost else "")
        self.pub_diag.publish(diagnostic(k, self.dt, [status(self.get_fully_qualified_name(), self.p.name,
                                                             level, message, vals)]))

    def _gate_counts(self) -> dict[str, int]:
        """Measurements the tracking filter's chi-square gate refused, and tracks it restarted, per vehicle."""
        tr = self.ctl.tracker
        if tr is None:
            return {}
        names = self.ctl.config.others
        return {**{f"gated_{n}": int(c) for n, c in zip(names, tr.refused)},
                **{f"track_restarts_{n}": int(c) for n, c in zip(names, tr.restarts)}}

    def write_report(self) -> None:
        """Write the JSON summary: at the last step, and again at shutdown with what came after it."""
        if not self.p.report_path:
            return
        self.reported = True
        data = {"name": self.p.name, "slot": self.p.slot, "mode": self.p.mode, "timing": self.p.timing,
                "deadline_s": self.p.deadline_s, **self.stats.summary(), **self._gate_counts()}
        path = Path(self.p.report_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(data), encoding="utf-8")
        tmp.replace(path)


def main(args: list[str] | None = None) -> None:
    run_node("follower", FollowerNode, args, at_exit=FollowerNode.write_report)


if __name__ == "__main__":
    main()
