"""A listening rclpy node for tests: /clock progress and every node's /diagnostics values per step."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from nmpc_formation.core.scenario import Scenario
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import qos
from nmpc_formation.ros.ready_beacon import ReadyBeacon
from nmpc_formation.ros.simulator_node import observed_names

__all__ = ["Observer", "run_watch", "beacon_of"]


def run_watch(sc: Scenario) -> tuple[str, ...]:
    """The status names of a run in the root namespace: what an ``Observer`` hears before it says ready."""
    return observed_names(tuple(f.name for f in sc.followers))


def beacon_of(node: Node, sc: Scenario, clock_sub: Any) -> ReadyBeacon:
    """A ``ReadyBeacon`` for a test process that keys on the run's steps (a forger, a rogue: "once /clock announced
    step 50"): it hears the run's nodes on a /diagnostics reader of its own and needs ``clock_sub`` matched. Call its
    ``tick()`` while waiting; a lockstep run that it must see from the start waits for its node's name."""
    beacon = ReadyBeacon(node, run_watch(sc), lambda: clock_sub.get_publisher_count() > 0)

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            beacon.heard(st.name)

    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diag, qos.DIAGNOSTICS)
    return beacon


class Observer:
    """Owns an rclpy context; records the newest /clock step and {status name: {step: values}}."""

    def __init__(self, dt: float, name: str = "fault_observer", watch: tuple[str, ...] = ()) -> None:
        """``watch``: the nodes to hear from before saying ready (``ros.ready_beacon``): a run that must be seen
        from step 0 waits for ``self.name``."""
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.dt = dt
        self.clock_k = -1
        self.diag: dict[str, dict[int, dict[str, str]]] = {}
        self.levels: dict[str, dict[int, int]] = {}
        clock = self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.DIAGNOSTICS)
        self.beacon = ReadyBeacon(self.node, watch, lambda: clock.get_publisher_count() > 0)
        self.name = self.beacon.name

    def _on_clock(self, msg: Clock) -> None:
        ns = int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
        self.clock_k = max(self.clock_k, int(round(ns * 1e-9 / self.dt)))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            self.beacon.heard(st.name)
            vals = {kv.key: kv.value for kv in st.values}
            try:
                k = int(vals.get("step", "-1"))
            except ValueError:
                k = -1
            self.diag.setdefault(st.name, {})[k] = vals
            self.levels.setdefault(st.name, {})[k] = int.from_bytes(st.level, "little") if isinstance(
                st.level, bytes) else int(st.level)

    def spin(self, seconds: float = 0.05) -> None:
        self.executor.spin_once(timeout_sec=seconds)
        if self.clock_k < 0:
            self.beacon.tick()

    def spin_until(self, cond: Callable[[], bool], timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                msg = f"timed out after {timeout} s waiting for {what}"
                raise TimeoutError(msg)
            self.spin(0.05)

    def values(self, status_name: str) -> dict[int, dict[str, Any]]:
        return self.diag.get(status_name, {})

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
