"""Leader node: flies the scenario's acceleration profile (core LeaderGuidance) and announces its intent.

On /clock of a new step k it publishes its intent of step k, then its command of step k, in lockstep
and in realtime alike: the simulator's /clock sets the pace (dt / ``realtime_factor`` of wall time in
realtime), so the leader never misses a step (a wall timer at dt flew only 201 of 400 steps at factor 2).
The intent is off with ``intent_enabled: false`` (--no-intent), from ``comm_failure_at_s`` on (scripted
radio failure) and whenever the std_srvs/SetBool service topics.LEADER_INTENT_SWITCH says so.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.errors import MeasurementError
from ..core.step_clock import StepClock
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
    write_json,
)
from .params import read_leader
from .run import run_node

__all__ = ["LeaderNode", "main"]


class LeaderNode(Node):
    def __init__(self) -> None:
        super().__init__("leader")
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
        self.sub_clock = self.create_subscription(Clock, rel(topics.CLOCK), self._on_clock, qos.CLOCK)
        self.srv = self.create_service(SetBool, rel(topics.LEADER_INTENT_SWITCH), self._on_switch)
        self.diag_timer = self.create_timer(0.1, self._publish_diag)

    def _ready(self) -> bool:
        return self.sub_clock.get_publisher_count() > 0 and self.pub_cmd.get_subscription_count() > 0

    def _on_switch(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        self.enabled = bool(req.data)
        resp.success = True
        resp.message = f"intent {'on' if self.enabled else 'off'}"
        self.get_logger().info(f"t = {max(self.clock_k, 0) * self.dt:.1f} s: {resp.message} (service)")
        return resp

    def _on_clock(self, msg: Clock, info: Any) -> None:
        """Fly each /clock step the core StepClock believes (from the writer that has been publishing /clock)."""
        try:
            k = convert.step_of(msg.clock, self.dt, "/clock")
            offer_step(self.clock, k, sequence_number(info))
        except MeasurementError as exc:
            n = self.refusals.count("clock", exc.reason if isinstance(exc, StepRefused) else "malformed")
            if self.log_throttle.due("clock"):
                self.get_logger().warning(f"rejected ({n} so far): {exc}")
            return
        self.clock_k = k
        if k > self.done_k:
            self._fly(k)

    def _intent_on(self, k: int) -> bool:
        fail = self.p.comm_failure_at
        on = self.enabled and (fail is None or k * self.dt < fail)
        if on != self.intent_state:
            why = "" if self.intent_state is None else (
                " (scripted radio failure)" if self.enabled else " (switched off)")
            self.get_logger().info(f"t = {k * self.dt:.1f} s: intent {'on' if on else 'off'}{why}")
            self.intent_state = on
        return on

    def _fly(self, k: int) -> None:
        if k >= self.sc.steps:
            return
        t = k * self.dt
        if self._intent_on(k):
            self.pub_intent.publish(convert.intent_cdr(self.vehicle, k, self.dt, self.guidance.intent(t).accel))
            self.intents_sent += 1
        self.pub_cmd.publish(convert.accel_cdr(self.vehicle, k, self.dt, self.guidance.command(t)))
        self.done_k = k

    def _publish_diag(self) -> None:
        vals = {"ready": self._ready(), "step": self.done_k, "intent_enabled": self.enabled,
                "intent_on_air": bool(self.intent_state), "intents_sent": self.intents_sent,
                "rejected_inputs": self.refusals.total, **self.refusals.diagnostic_values()}
        self.pub_diag.publish(diagnostic(self.done_k, self.dt, [status(
            self.get_fully_qualified_name(), self.vehicle, OK if self.intent_state else WARN,
            "intent on air" if self.intent_state else "no intent", vals)]))

    def write_report(self) -> None:
        """The final counts (``report_path``, JSON): what the launcher's report lists as refused by the leader."""
        if self.p.report_path:
            write_json(self.p.report_path, {"node": "leader", "step": self.done_k, "intents_sent": self.intents_sent,
                                            "rejected_inputs": self.refusals.total,
                                            "refused_by_input": self.refusals.as_dict()})


def main(args: list[str] | None = None) -> None:
    run_node("leader", LeaderNode, args, at_exit=LeaderNode.write_report)


if __name__ == "__main__":
    main()
