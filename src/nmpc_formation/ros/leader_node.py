"""Leader node: flies the scenario's acceleration profile (core LeaderGuidance) and announces its intent.

On /clock of a new step k it publishes its intent of step k, then its command of step k, in lockstep
and in realtime alike: the simulator's /clock sets the pace (dt / ``realtime_factor`` of wall time in
realtime), so the leader never misses a step (a wall timer at dt flew only 201 of 400 steps at factor 2).
The intent is off with ``intent_enabled: false`` (--no-intent), from ``comm_failure_at_s`` on (scripted
radio failure) and whenever the std_srvs/SetBool service topics.LEADER_INTENT_SWITCH says so.

A ground station's slot request (topics.FORMATION_SLOTS) is validated against the scenario and relayed to the
followers on topics.slots(leader) with its effective step, while the intent is on the air (core ``slot_changes``);
a bad one is refused, counted and logged (at most one line per 5 s), and the leader flies on. Its size is checked
before it is decoded, and changes come at most one per ``slot_min_interval_s`` (core ``ChangeRate``). Its status
announces its last relays (``slot_relays_announced``: step and digest), which the followers wait for.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.errors import FormationError, MeasurementError
from ..core.follower import Measurement
from ..core.leader_guard import LeaderGuard
from ..core.slot_changes import (
    ANNOUNCED,
    MAX_KEPT,
    ChangeRate,
    announcement,
    check_size,
    effective_step,
    relay_digest,
    validate_slots,
)
from ..core.step_clock import StepClock
from ..core.warmup import warm_up
from ..core.world import LeaderGuidance
from ..interfaces import topics
from . import convert, qos
from .common import (
    OK,
    WARN,
    LogThrottle,
    Refusals,
    StepRefused,
    diagnostic,
    offer_step,
    sequence_number,
    status,
    while_up,
    write_json,
)
from .leader_sensing import LeaderSensing
from .node_log import NodeLog
from .params import read_leader
from .run import run_node

__all__ = ["LeaderNode", "main"]


class LeaderNode(Node):
    def __init__(self) -> None:
        super().__init__("leader")
        self.log = NodeLog(self)  # (ros.node_log: rclpy's logger costs 1-2 ms a line)
        p = self.p = read_leader(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.vehicle = sc.leader.name
        self.guidance = LeaderGuidance(sc.leader_profile, self.dt, sc.controller.horizon)
        self.enabled = p.intent_enabled
        self.clock = StepClock("/clock")
        self.clock_k = -1
        self.done_k = -1
        self.refusals = Refusals()
        self.log_throttle = LogThrottle(5.0)
        self.intents_sent = 0
        self.intent_state: bool | None = None  # last state logged: True on air, False off
        rel = topics.relative  # the team's topics, relative to the node's namespace (root by default)
        self.pub_cmd = self.create_publisher(AccelStamped, rel(topics.cmd_accel(self.vehicle)), qos.COMMAND)
        self.pub_intent = self.create_publisher(MultiDOFJointTrajectory, rel(topics.intent(self.vehicle)), qos.INTENT)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        # raw, read by the project's codec: a malformed /clock is refused and counted here, not dropped by rmw
        self.sub_clock = self.create_subscription(Clock, rel(topics.CLOCK), self._on_clock, qos.CLOCK_READER, raw=True)
        self.srv = self.create_service(SetBool, rel(topics.LEADER_INTENT_SWITCH), self._on_switch)
        self.diag_timer = self.create_timer(0.1, lambda: while_up(self, self._publish_diag))
        self.slot_relays: list[dict[str, Any]] = []  # the last MAX_KEPT relays: effective step, time, slots
        self.slots_relayed = 0  # every relay
        self.slots_not_relayed = 0  # valid requests that came while no intent was on the air
        self.slot_rate = ChangeRate(self.dt, p.slot_min_interval_s)
        self.announced: list[tuple[int, str]] = []  # (step, digest) of its last relays, in its status
        self.pub_slots = self.create_publisher(JointState, rel(topics.slots(self.vehicle)), qos.SLOTS)
        self.sub_slots = self.create_subscription(JointState, rel(topics.FORMATION_SLOTS), self._on_slots, qos.SLOTS,
                                                  raw=True)  # (raw: its size is checked before it is decoded)
        # leader.safety_filter: it sees (its own nav and polar, ros.leader_sensing) and avoids (core.leader_guard)
        self.guard = LeaderGuard.from_scenario(sc) if sc.leader_safety_filter else None
        self.sensing = None if self.guard is None else LeaderSensing(
            self, sc, p.timing == "lockstep", p.sensor_grace_s, self.refusals, self._advance, self._warn)
        self.guard_failures = 0  # steps whose filter raised: flown on the profile, counted
        self.guard_timer = None if self.sensing is None else self.create_timer(0.05, self._advance)
        if self.guard is not None:
            warm_up()  # the tracker's and the filter's cached kernels loaded now, not in the first step

    def _ready(self) -> bool:
        return (self.sub_clock.get_publisher_count() > 0 and self.pub_cmd.get_subscription_count() > 0
                and (self.sensing is None or self.sensing.ready()))

    def _on_switch(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        self.enabled = bool(req.data)
        resp.success = True
        resp.message = f"intent {'on' if self.enabled else 'off'}"
        self.log.info(f"t = {max(self.clock_k, 0) * self.dt:.1f} s: {resp.message} (service)")
        return resp

    def _warn(self, key: str, line: str) -> None:
        """A refusal's log line, at most one per input and 5 s (LogThrottle)."""
        if self.log_throttle.due(key):
            self.log.warning(line)

    def _on_clock(self, data: bytes, info: Any) -> None:
        """Fly each /clock step the core StepClock believes (from the writer that has been publishing /clock)."""
        try:
            k = convert.step_of(convert.clock_view(data, "/clock").clock, self.dt, "/clock")
            offer_step(self.clock, k, sequence_number(info))
        except MeasurementError as exc:
            n = self.refusals.count("clock", exc.reason if isinstance(exc, StepRefused) else "malformed")
            if self.log_throttle.due("clock"):
                self.log.warning(f"rejected ({n} so far): {exc}")
            return
        self.clock_k = k
        if self.sensing is not None:
            self.sensing.at_clock(k)
            self._advance()
        elif k > self.done_k:
            self._fly(k)

    def _advance(self) -> None:
        """leader.safety_filter: fly the /clock step once its sensors are in (or their grace is over)."""
        assert self.sensing is not None
        k = self.clock_k
        if k <= self.done_k or k >= self.sc.steps:
            return
        meas = self.sensing.measurement(k)
        if meas is not None:
            self._fly(k, meas)

    def _on_slots(self, data: bytes) -> None:
        """A ground station's slot request: refused when too large (before decoding), invalid or too soon after the
        last change; else relayed from step max(requested, flown + 2) (core ``slot_changes.relay_step``) if the intent
        is on the air at that step, announced in the status first."""
        try:
            check_size(self.sc, len(data))
            t_ns, names, rho, theta = convert.slots_from_msg(convert.slots_from_cdr(data, self.vehicle), self.vehicle)
            slots = validate_slots(self.sc, names, rho, theta)
            e = effective_step(self.sc, t_ns * 1e-9, self.done_k)
            self.slot_rate.check(e)
        except FormationError as exc:
            n = self.refusals.count("slots", getattr(exc, "reason", "malformed"))
            if self.log_throttle.due("slots"):
                self.log.warning(f"slot request refused ({n} refusals so far), flying on: {exc}")
            return
        fail = self.p.comm_failure_at
        if not (self.enabled and (fail is None or e * self.dt < fail)):
            self.slots_not_relayed += 1
            if self.log_throttle.due("slots not relayed"):
                self.log.info(f"slot request for t = {e * self.dt:.1f} s not relayed: no intent on the air "
                              f"({self.slots_not_relayed} so far)")
            return
        self.slot_rate.accept(e)
        self.announced = [*self.announced, (e, relay_digest(e, slots))][-ANNOUNCED:]
        self._publish_diag()  # the announcement first: a follower flies the relay once it has both
        self.pub_slots.publish(convert.slots_to_msg(self.vehicle, e * convert.dt_ns(self.dt), slots))
        self.slots_relayed += 1
        self.slot_relays = [*self.slot_relays[-(MAX_KEPT - 1):], {
            "step": e, "t_s": e * self.dt, "received_after_step": self.done_k,
            "slots": {f: list(v) for f, v in slots.items()}}]
        self.log.info(f"slot request relayed: from t = {e * self.dt:.1f} s (step {e}; {self.slots_relayed} so far)",
                      throttle_duration_sec=1.0)

    def _intent_on(self, k: int) -> bool:
        fail = self.p.comm_failure_at
        on = self.enabled and (fail is None or k * self.dt < fail)
        if on != self.intent_state:
            why = "" if self.intent_state is None else (
                " (scripted radio failure)" if self.enabled else " (switched off)")
            self.log.info(f"t = {k * self.dt:.1f} s: intent {'on' if on else 'off'}{why}")
            self.intent_state = on
        return on

    def _fly(self, k: int, meas: Measurement | None = None) -> None:
        if k >= self.sc.steps:
            return
        t = k * self.dt
        cmd = self.guidance.command(t)
        if self.guard is not None and self.sensing is not None and meas is not None:
            try:  # the profile through the filter (core.leader_guard), as run_scenario flies it
                cmd, _ = self.guard.step(meas, cmd)
            except (FormationError, ValueError, FloatingPointError) as exc:
                self.guard_failures += 1
                self.log.error(f"t = {t:.1f} s: see-and-avoid failed ({exc}); flying the profile",
                               throttle_duration_sec=5.0)
            self.sensing.flown(k, meas, cmd)
        if self._intent_on(k):
            intent = self.guidance.intent(t) if self.guard is None else self.guidance.intent(t, cmd)
            self.pub_intent.publish(convert.intent_cdr(self.vehicle, k, self.dt, intent.accel))
            self.intents_sent += 1
        self.pub_cmd.publish(convert.accel_cdr(self.vehicle, k, self.dt, cmd))
        self.done_k = k

    def _publish_diag(self) -> None:
        vals = {"ready": self._ready(), "step": self.done_k, "intent_enabled": self.enabled,
                "intent_on_air": bool(self.intent_state), "intents_sent": self.intents_sent,
                "slot_requests_relayed": self.slots_relayed, "slot_requests_not_relayed": self.slots_not_relayed,
                **({"slot_relays_announced": announcement(self.announced)} if self.announced else {}),
                "rejected_inputs": self.refusals.total, **self.refusals.diagnostic_values(), **self._guard_counts()}
        self.pub_diag.publish(diagnostic(self.done_k, self.dt, [status(
            self.get_fully_qualified_name(), self.vehicle, OK if self.intent_state else WARN,
            "intent on air" if self.intent_state else "no intent", vals)]))

    def _guard_counts(self) -> dict[str, Any]:
        """leader.safety_filter: its filter's counts and its sensors' dropouts (nothing without the key)."""
        if self.guard is None or self.sensing is None:
            return {}
        return {"safety_interventions": self.guard.interventions, "safety_infeasible": self.guard.infeasible,
                "safety_raised": self.guard.raised, "sensor_dropouts": self.sensing.dropouts,
                "guard_failures": self.guard_failures}

    def write_report(self) -> None:
        """The final counts (``report_path``, JSON): what the launcher's report lists as refused by the leader."""
        if self.p.report_path:
            write_json(self.p.report_path, {"node": "leader", "step": self.done_k, "intents_sent": self.intents_sent,
                                            "rejected_inputs": self.refusals.total,
                                            "refused_by_input": self.refusals.as_dict(),
                                            "slot_relays": self.slot_relays,
                                            "slot_requests_relayed": self.slots_relayed,
                                            "slot_requests_not_relayed": self.slots_not_relayed,
                                            **self._guard_counts()})


def main(args: list[str] | None = None) -> None:
    run_node("leader", LeaderNode, args, at_exit=LeaderNode.write_report)


if __name__ == "__main__":
    main()
