"""The launcher's own small rclpy node (``run_formation``): progress from /clock, readiness, mode switches and
refusal counters from /diagnostics."""

from __future__ import annotations

import time
from typing import Any

from ..core.errors import MeasurementError
from ..core.scenario import MAX_DURATION_S
from ..core.step_clock import StepClock

__all__ = ["Monitor", "BEACON_NAME", "float_text", "proc_name", "team_status"]

BEACON_NAME = "run_formation"
"""The monitor's node name: <team>/run_formation is in the simulator's wait set (``ros.ready_beacon``)."""


class Monitor:
    """A small rclpy node of the launcher: progress from /clock, readiness and switches from /diagnostics."""

    def __init__(self, dt: float, team: str = "", watch: tuple[str, ...] = ()) -> None:
        """``team``: the run's namespace ('' = root): its /clock, and only its nodes' statuses (another team may
        fly in the same domain; /diagnostics is shared). ``watch``: the status names it must hear before it says
        it is ready (``ros.ready_beacon``; the simulator waits for it before step 0, see ``BEACON_NAME``)."""
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock

        from ..interfaces import topics
        from ..ros import convert, qos
        from ..ros.common import is_ready_status, sequence_number
        from ..ros.ready_beacon import ReadyBeacon

        self._rclpy = rclpy
        self._convert, self._seq = convert, sequence_number
        self._is_ready = is_ready_status
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)  # our handler stops the run
        self.team = team.rstrip("/")
        self.node = rclpy.create_node(BEACON_NAME, namespace=self.team or None)
        self.clock = StepClock(topics.in_team(self.team, topics.CLOCK))
        self.dt = dt
        self.t = -1.0
        self.ready: dict[str, float] = {}
        self.modes: dict[str, str] = {}
        self.events: list[str] = []
        self.refusals: dict[str, dict[str, str]] = {}
        """Per node status name, its latest refusal counters (keys rejected_* / refused_*) other than 0."""
        clock = self.node.create_subscription(Clock, topics.in_team(self.team, topics.CLOCK), self._on_clock,
                                              qos.CLOCK)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.DIAGNOSTICS)
        self.beacon = ReadyBeacon(self.node, watch, lambda: clock.get_publisher_count() > 0)

    def _on_clock(self, msg: Any, info: Any) -> None:
        """Progress and --kill times from the /clock steps the core StepClock believes, as every node does
        (a forged stamp printed "t = 149.9 s / 40 s" and would have fired a kill early)."""
        try:
            k = self._convert.step_of(msg.clock, self.dt, "/clock")
            self.clock.offer(k, self._seq(info))
        except MeasurementError:
            return
        self.t = k * self.dt

    def _on_diag(self, msg: Any) -> None:
        for st in msg.status:
            if not team_status(st.name, self.team) or st.name == self.beacon.name:
                continue
            self.beacon.heard(st.name)
            if st.name not in self.ready and self._is_ready(st):
                self.ready[st.name] = time.monotonic()
            vals = {kv.key: kv.value for kv in st.values}
            counts = {k: v for k, v in vals.items() if k.startswith(("rejected", "refused")) and v not in ("0", "")}
            if counts:
                self.refusals[st.name] = counts
            mode = vals.get("active_mode")
            if mode:
                prev = self.modes.get(st.name)
                if prev is not None and prev != mode:
                    self.events.append(f"t = {float_text(vals.get('t_s', ''))} s: {st.name} {prev} -> {mode}"
                                       f" (link {vals.get('link', '?')})")
                self.modes[st.name] = mode

    def spin(self, timeout: float) -> None:
        """Handle what arrived, waiting at most ``timeout`` s; until step 0, say whether every node was heard."""
        self._rclpy.spin_once(self.node, timeout_sec=timeout)
        if self.t < 0:
            self.beacon.tick()

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.try_shutdown()


def team_status(name: str, team: str) -> bool:
    """Whether diagnostic status ``name`` is of a node of the team in namespace ``team`` ('' = root):
    <team>/<node> or <team>/<F>/follower, not a node of another team (another namespace) in the same domain."""
    t = team.rstrip("/")
    if not name.startswith(t + "/"):
        return False
    parts = name[len(t) + 1:].split("/")
    return len(parts) == 1 or (len(parts) == 2 and parts[1] == "follower")


def float_text(text: str) -> str:
    """A /diagnostics value shown as a time with one decimal; '?' when it is not a number (anyone can publish
    on /diagnostics: a forged status must not end the launcher with a ValueError)."""
    try:
        t = float(text)
    except ValueError:
        return "?"
    return f"{t:.1f}" if 0.0 <= t <= MAX_DURATION_S else "?"


def proc_name(diag_name: str, team: str = "") -> str:
    """Launcher name of the process behind a node's diagnostic status name (of namespace ``team``)."""
    t = team.rstrip("/")
    parts = (diag_name[len(t):] if t and diag_name.startswith(t + "/") else diag_name).strip("/").split("/")
    if len(parts) == 2 and parts[1] == "follower":
        return f"follower {parts[0]}"
    return parts[0]
