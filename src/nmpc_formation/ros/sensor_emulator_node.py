"""Sensor emulator node: from the truth of every vehicle at step k, each follower's nav and polar sensors.

Calls core ``SensorEmulator.measure_each`` once per step, steps in order, so the random numbers are
drawn exactly as in-process; a follower's sensors are written as soon as it is measured, in the order of
``publish_order`` (the launcher's: each process's first follower first, then each one's second, ...). The nav
message carries the follower's speed and the very quaternion of its truth message (heading); in the scenario's
``wind`` its velocity over the steady air mass instead, speed and the quaternion of its direction (core
``world.own_states`` and ``nav_orientation``: the floats run_scenario's followers get); the polar message the
ranges and LOS angles of every other vehicle.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..core.dynamics import warm_up_geometry
from ..core.errors import MeasurementError
from ..core.step_clock import StepClock
from ..core.world import SensorEmulator, leader_sensors, nav_orientation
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
from .node_log import NodeLog
from .params import read_sensor_emulator
from .polled_reader import PolledNode, PolledReader, bell_counts
from .run import run_node, spin_by_parameter

__all__ = ["SensorEmulatorNode", "main", "MAX_BUFFERED_STEPS"]

MAX_BUFFERED_STEPS = 20
"""Incomplete steps kept while waiting for the truth of every vehicle (lockstep needs 2, realtime a few)."""


class SensorEmulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("sensor_emulator")
        self.log = NodeLog(self)  # (ros.node_log: rclpy's logger costs 1-2 ms a line)
        p = self.p = read_sensor_emulator(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.names = sc.all_names  # every vehicle it measures: the team, then any intruders (range and LOS only)
        self.followers = tuple(f.name for f in sc.followers)
        self.six_dof = sc.truth.model != "point_mass"  # the truth's ground track in its twist (codec.truth_from_msg)
        # the order its sensors go out in (ros.follower_group: each group's first member first, launch.commands)
        self.order = [self.followers.index(f) for f in p.publish_order or self.followers]
        self.lockstep = p.timing == "lockstep"
        # as in-process: only followers measure; late and rate-limited polar by the scenario's sensors (core.sensing)
        # ... in wind each follower's own state is its velocity over the steady air mass (core.world.own_states)
        self.emulator = SensorEmulator(sc.sensors, p.seed, len(self.followers), self.dt, sc.wind)
        # leader.safety_filter: the leader measures too, with draws of its own (core.world.leader_sensors)
        self.leader = sc.leader.name
        self.eyes = leader_sensors(sc, p.seed) if sc.leader_safety_filter else None
        observers = (*self.followers, *((self.leader,) if self.eyes is not None else ()))
        warm_up_geometry()  # the compiled geometry loaded now, not in the first step
        self.buffer: dict[int, dict[str, tuple[np.ndarray, tuple[float, float, float, float]]]] = {}
        self.next_k = 0
        self.measured = 0
        self.delivered = 0  # polar messages sent
        self.skipped = 0
        self.refusals = Refusals()
        self.received = 0  # truth messages delivered to the callbacks, forged or not: = refused + believed
        self.believed = 0  # truth messages the StepClocks believed (late ones, of a step measured, included)
        self.log_throttle = LogThrottle(5.0)
        sensor_qos = qos.sensor(self.lockstep)
        rel = topics.relative  # the team's topics, relative to the node's namespace (root by default)
        self.pub_nav = {f: self.create_publisher(Odometry, rel(topics.nav(f)), sensor_qos) for f in observers}
        self.pub_polar = {f: self.create_publisher(JointState, rel(topics.polar(f)), sensor_qos) for f in observers}
        # raw CDR with each observer's names cached (interfaces.polar_cdr): rclpy built 2M names a message
        self.polar_cdr = {f: convert.PolarCdr([n for n in self.names if n != f]) for f in observers}
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        self.clocks = {n: StepClock(f"truth of {n}") for n in self.names}
        self.polled: PolledNode | None = None
        self.readers: dict[str, PolledReader] = {}
        if p.executor == "events":  # truth read by hand with its MessageInfo; raw subscriptions ring the bell
            self.polled = PolledNode(self, "sensor_emulator_truth")
            self.readers = {n: self.polled.reader(Odometry, rel(topics.truth(n)), qos.STATE_READER, raw=True)
                            for n in self.names}
            self.subs = [self.create_subscription(Odometry, rel(topics.truth(n)), lambda _m, n=n: self._on_bell(n),
                                                  qos.STATE_READER, raw=True) for n in self.names]
        else:
            self.subs = [self.create_subscription(Odometry, rel(topics.truth(n)),
                                                  lambda m, i, n=n: self._on_truth(n, m, i), qos.STATE_READER, raw=True)
                         for n in self.names]
        self.timer = self.create_timer(0.1, lambda: while_up(self, self._publish_diag))

    def _ready(self) -> bool:
        return (all(s.get_publisher_count() > 0 for s in self.subs)
                and all(p.get_subscription_count() > 0 for p in (*self.pub_nav.values(), *self.pub_polar.values())))

    def _on_bell(self, vehicle: str) -> None:
        """EventsExecutor: a truth message of ``vehicle`` came: take it from its polled reader (and, should the
        reader not have it yet, whatever the others hold), in the order received."""
        self.readers[vehicle].ring()
        got = self._take(vehicle)
        if not got:
            for n in self.names:
                self._take(n)

    def _take(self, vehicle: str) -> int:
        msgs = self.readers[vehicle].take()
        for data, info in msgs:
            self._on_truth(vehicle, data, info)
        return len(msgs)

    def destroy_node(self) -> None:
        if self.polled is not None:
            self.polled.destroy()
        super().destroy_node()

    def _on_truth(self, vehicle: str, data: bytes, info: Any) -> None:
        """Truth of a step the core StepClock of that vehicle's topic believes (from the simulator's writer); raw
        CDR, 4x cheaper than rclpy's Odometry (interfaces.step_cdr)."""
        self.received += 1
        try:
            msg = convert.odometry_view(data, f"truth of {vehicle}")
            k, state = convert.truth_from_msg(msg, vehicle, self.dt, self.six_dof)
            offer_step(self.clocks[vehicle], k, sequence_number(info))
        except MeasurementError as exc:
            n = self.refusals.count(f"truth:{vehicle}", exc.reason if isinstance(exc, StepRefused) else "malformed")
            if self.log_throttle.due("truth"):
                self.log.warning(f"rejected ({n} so far): {exc}")
            return
        self.believed += 1
        if k < self.next_k:
            return
        self.buffer.setdefault(k, {})[vehicle] = (state, convert.track_orientation(msg, self.six_dof))
        while len(self.buffer) > MAX_BUFFERED_STEPS:  # bounded whatever the stamps: the oldest step goes
            del self.buffer[min(self.buffer)]
        complete = [kk for kk, got in self.buffer.items() if len(got) == len(self.names)]
        if not complete:
            return
        if self.lockstep:
            if self.next_k in complete:
                self._measure(self.next_k)
            elif min(complete) > self.next_k:  # a truth of next_k was lost: catch up, never stall the run
                kk = min(complete)
                self.skipped += kk - self.next_k
                self.log.warning(f"t = {kk * self.dt:.1f} s: truth of steps {self.next_k}..{kk - 1} "
                                 f"incomplete; measuring step {kk}", throttle_duration_sec=5.0)
                self._measure(kk)
        else:  # realtime: the newest complete step; older incomplete ones are dropped
            kk = max(complete)
            self.skipped += kk - self.next_k
            self._measure(kk)

    def _measure(self, k: int) -> None:
        got = self.buffer.pop(k)
        for old in [kk for kk in self.buffer if kk < k]:
            del self.buffer[old]
        states = np.stack([got[n][0] for n in self.names])
        navs: set[int] = set()
        for i, meas in self.emulator.measure_each(k * self.dt, states, self.order):  # each out as it is measured
            f = self.followers[i]
            self._send(k, f, states[i + 1], got[f][1], meas, i not in navs)
            navs.add(i)  # (one nav a step; a late polar may come with it, or more than one after a skip)
        if self.eyes is not None:  # the leader's own sensor, after the followers' (its draws are its own)
            for n, (_, meas) in enumerate(self.eyes.measure_each(k * self.dt, states)):
                self._send(k, self.leader, states[0], got[self.leader][1], meas, n == 0)
        self.measured += 1
        self.next_k = k + 1

    def _send(self, k: int, f: str, state: np.ndarray, track: tuple[float, float, float, float], meas: Any,
              nav: bool) -> None:
        """Vehicle ``f``'s sensors of step ``k``: its nav (when ``nav``: once a step) and, if fresh, its polar
        stamped with its capture step (header.stamp = capture time)."""
        if nav:
            heading = nav_orientation(track, state, self.sc.wind)  # in wind: over the air mass
            self.pub_nav[f].publish(convert.nav_cdr(f, k, self.dt, float(meas.own[0]), heading))
        if meas.fresh:
            j = k if meas.polar_t is None else int(round(meas.polar_t / self.dt))
            self.pub_polar[f].publish(self.polar_cdr[f].encode(j, self.dt, meas.polar))
            self.delivered += 1

    def _publish_diag(self) -> None:
        for n in self.readers:  # (a truth whose bell rang before its reader had it)
            self._take(n)
        vals = {"ready": self._ready(), "step": self.next_k - 1, "measured_steps": self.measured,
                "polar_delivered": self.delivered,
                "polar_in_flight": sum(map(len, self.emulator.pending)) + (
                    0 if self.eyes is None else sum(map(len, self.eyes.pending))),
                "skipped_steps": self.skipped, "rejected_inputs": self.refusals.total,
                "received_truth": self.received, "believed_truth": self.believed, "buffered_steps": len(self.buffer),
                "seed": self.p.seed, **self.refusals.diagnostic_values()}
        level = OK if not (self.refusals.total or self.skipped) else WARN
        self.pub_diag.publish(diagnostic(self.next_k - 1, self.dt, [status(
            self.get_fully_qualified_name(), "sensor_emulator", level, "measuring", vals)]))

    def write_report(self) -> None:
        """The final counts (``report_path``, JSON): what the launcher's report lists as refused by the emulator."""
        if self.p.report_path:
            write_json(self.p.report_path, {"node": "sensor_emulator", "step": self.next_k - 1,
                                            "measured_steps": self.measured, "skipped_steps": self.skipped,
                                            "received_truth": self.received, "believed_truth": self.believed,
                                            "rejected_inputs": self.refusals.total,
                                            "refused_by_input": self.refusals.as_dict(),
                                            **bell_counts(list(self.readers.values()))})


def main(args: list[str] | None = None) -> None:
    run_node("sensor_emulator", SensorEmulatorNode, args, spin=spin_by_parameter,
             at_exit=SensorEmulatorNode.write_report)


if __name__ == "__main__":
    main()
