"""Hostile publishers on every topic the nodes read, in one process: the soak's attacker (issue 10).

    python -m support.faults.hostile --scenario S.yaml --timing lockstep \\
        --attack 'nav:F1:malformed:5:1:30' --attack 'clock:*:forged_clock:2:5:6' --attack 'polar:F2:flood:10:8:18'

Each ``--attack TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S`` (``faults.attacks``: the topics, kinds and rates) sends
from simulated time FROM_S to TO_S.

Plausible lies within the gates (a command or intent of the current step within u_max, a range drifting by
less than V_max dt) are not sent: nothing but authentication stops them (docs/security.md), and the soak
asserts what the gates do stop. Nor is the one known way past the core StepClock (RELIABILITY.md section 8):
a writer of /clock or a truth that has sent MORE messages than the simulator may claim a step up to its lead.
So on /clock and each truth topic this tool writes with two writers: one for what can never be believed
whatever its count (malformed, a step back or repeated; any rate, floods included), and one for every claim
of a later step (forged_clock, future, plausible truth), which sends only while its own count stays below half
the simulator's (``capped`` counts what it held back). Runs until every attack is over, /clock has been silent for
--idle-s after
it started, --max-wall-s, or SIGINT / SIGTERM; prints one JSON line of its counts every second and at the end
(the last line is its result: {"sent": {topic: {kind: n}}, "matched": {topic: n}, "flood_rate_hz": {...}, "capped":
n, "errors": n}) and exits 0. (The line at the end is printed before the DDS shutdown: in CI one attacker never got
through it within 15 s of SIGINT and was killed, leaving no counts.)
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from typing import Any

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nmpc_formation.core.errors import MeasurementError
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.step_clock import StepClock
from nmpc_formation.core.world import SensorEmulator, TeamTruth, canonical_states, yaw_to_quaternion
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import convert, qos
from nmpc_formation.ros.common import sequence_number

from .attacks import AHEAD, AHEAD_KINDS, FLOOD_MIX, Attack, parse_attack
from .garbage import impossible_nav, impossible_polar
from .mutate import CONTEXTUAL, MALFORMED, Fuzzer, template_clock

__all__ = ["Hostile", "main"]

REPORT_PERIOD_S = 1.0
"""The attacker prints its counts so far this often [s, wall], and once more at the end (module doc)."""

FUTURE_MIN_STEPS = 50
"""A ``future`` message is stamped at least this many steps after the step the attacker last saw. Its own view lags
the true step under a flood (one more busy process), and 2 steps ahead (as it was) then named a follower's current or
next step with the true values of an older one: a replay within physics, which only authentication stops and which
this tool does not send (module doc). Measured in the lockstep 1 kHz flood (issue 25): 160-173 nav and polar and up
to 197 intents accepted per follower for 150 steps, the flight no longer the fault-free one."""

def _keep_all(profile: QoSProfile) -> QoSProfile:
    """The topic's QoS with every sample kept until acknowledged (what is sent is what the victims get)."""
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=profile.reliability, durability=profile.durability)


def _stamp_ns(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class Hostile:
    """The writers, the true flight as far as the attacker can see it, and one message builder per topic and kind."""

    def __init__(self, node: Node, scenario_path: str, lockstep: bool, seed: int) -> None:
        self.sc = sc = load_scenario(scenario_path)
        self.dt, self.n = sc.controller.dt, sc.controller.horizon
        self.u_max = sc.controller.u_max
        self.names = sc.names
        self.followers = tuple(f.name for f in sc.followers)
        self.rng = np.random.default_rng(seed)
        self.fuzz = Fuzzer({**MALFORMED}, seed)
        self.ctx = Fuzzer({**CONTEXTUAL}, seed + 1)
        self.states = np.array(TeamTruth.from_scenario(sc).states, dtype=np.float64)
        self.emulator = SensorEmulator(sc.sensors, seed)
        self._meas_k = -2
        self._meas: list[Any] = []
        self.clock = StepClock("/clock")
        self.truth_clock = {v: StepClock(f"truth of {v}") for v in self.names}
        self.k = -1
        self.clock_walls: list[float] = []
        self.last_clock_wall = 0.0
        self.node = node
        node.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        for v in self.names:
            node.create_subscription(Odometry, topics.truth(v), lambda m, i, v=v: self._on_truth(v, m, i), qos.STATE)
        sensor = qos.sensor(lockstep)
        self.pubs: dict[str, Any] = {topics.CLOCK: node.create_publisher(Clock, topics.CLOCK, _keep_all(qos.CLOCK)),
                                     topics.DIAGNOSTICS: node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                                                               _keep_all(qos.DIAGNOSTICS))}
        # the capped writers of step claims on /clock and the truth (see the module doc): key "<topic>#ahead"
        self.pubs[topics.CLOCK + AHEAD] = node.create_publisher(Clock, topics.CLOCK, _keep_all(qos.CLOCK))
        self.ahead_sent: dict[str, int] = {}
        self.capped = 0
        for v in self.names:
            self.pubs[topics.truth(v)] = node.create_publisher(Odometry, topics.truth(v), _keep_all(qos.STATE))
            self.pubs[topics.truth(v) + AHEAD] = node.create_publisher(Odometry, topics.truth(v), _keep_all(qos.STATE))
            self.pubs[topics.cmd_accel(v)] = node.create_publisher(AccelStamped, topics.cmd_accel(v),
                                                                   _keep_all(qos.COMMAND))
            self.pubs[topics.intent(v)] = node.create_publisher(MultiDOFJointTrajectory, topics.intent(v),
                                                                _keep_all(qos.INTENT))
        for f in self.followers:  # best effort in realtime: KEEP_ALL has no meaning there, the topic's own QoS
            self.pubs[topics.nav(f)] = node.create_publisher(Odometry, topics.nav(f), sensor)
            self.pubs[topics.polar(f)] = node.create_publisher(JointState, topics.polar(f), sensor)

    # --- the true flight, as the attacker sees it ------------------------------------------------------
    def _on_clock(self, msg: Clock, info: Any) -> None:
        try:
            k = convert.step_of(msg.clock, self.dt, "/clock")
            self.clock.offer(k, sequence_number(info))
        except MeasurementError:
            return
        self._at_step(k)

    def _at_step(self, k: int) -> None:
        """The true flight is at step k (a believed /clock or truth): the attacks' schedule follows it. The truth
        counts too: a flood on /clock crowds the true one out of this busy process's reader (in the flood test
        three of four attackers stuck at the flood's first step, 40, and flooded on until idle_s), yet every
        vehicle's truth of that step says the same."""
        now = time.monotonic()
        if k > self.k:
            self.clock_walls.append(now)
            while self.clock_walls and self.clock_walls[0] < now - 1.0:
                self.clock_walls.pop(0)
        if k >= self.k:
            self.k = k
            self.last_clock_wall = now

    def _on_truth(self, vehicle: str, msg: Odometry, info: Any) -> None:
        try:
            k, state = convert.truth_from_msg(msg, vehicle, self.dt)
            self.truth_clock[vehicle].offer(k, sequence_number(info))
        except MeasurementError:
            return
        self.states[self.names.index(vehicle)] = state
        self._at_step(k)

    def own_rate(self) -> float:
        """True steps per wall second over the last second (at least 1 Hz): the /clock rate."""
        return max(1.0, float(len(self.clock_walls)))

    # --- messages --------------------------------------------------------------------------------------
    def writer(self, a: Attack, kind: str, count: int) -> Any | None:
        """The writer for ``count`` messages of ``kind`` on ``a``'s topic; None when the capped writer of step
        claims would reach half the simulator's count (the messages are then not sent: ``capped``)."""
        if kind not in AHEAD_KINDS.get(a.topic, ()):
            return self.pubs[a.key]
        key = a.key + AHEAD
        n = self.ahead_sent.get(key, 0)
        if 2 * (n + count) >= self.k + 1:  # the simulator's writer has sent k + 1 (steps 0..k)
            self.capped += count
            return None
        self.ahead_sent[key] = n + count
        return self.pubs[key]

    def _measurement(self, follower: str) -> tuple[float, float, np.ndarray]:
        """The follower's own speed and heading and its polar array, from the truth last seen (once per step)."""
        k = max(self.k, 0)
        if self._meas_k != k:
            self._meas = self.emulator.measure_all(k * self.dt, canonical_states(self.states))
            self._meas_k = k
        i = self.names.index(follower)
        return float(self.states[i, 2]), float(self.states[i, 3]), np.array(self._meas[i - 1].polar, dtype=np.float64)

    def build(self, a: Attack, kind: str) -> list[Any]:
        """The message(s) of one shot of attack ``a`` with ``kind`` (forged_clock: two)."""
        k, dt = max(self.k, 0), self.dt
        far = k + int(self.rng.integers(FUTURE_MIN_STEPS, 1000))
        t, v = a.topic, a.vehicle
        if t == "clock":
            if kind == "malformed":
                return [self.fuzz.break_("clock", lambda: template_clock(k, dt), k, dt)]
            if kind in ("contextual", "plausible"):  # a step back or repeated (the future ones: 'future')
                return [template_clock(max(0, k - int(self.rng.integers(0, 50))), dt)]
            if kind == "forged_clock":
                j = k + int(self.rng.integers(2, 200))
                return [template_clock(j, dt), template_clock(j + 1, dt)]
            return [template_clock(far, dt)]
        if t == "diagnostics":
            return [self._diagnostics(k, kind)]
        if t == "truth":
            return self._truth(v, k, far, kind)
        if t == "cmd_accel":
            return [self._command(v, k, far, kind)]
        if t == "intent":
            good = convert.intent_to_msg(v, k, dt, np.zeros((self.n, 2)))
            if kind == "malformed":
                return [self.fuzz.break_("intent", lambda: convert.intent_to_msg(v, k, dt, np.zeros((self.n, 2))),
                                         k, dt)]
            if kind in ("contextual", "plausible"):
                return [self.ctx.break_("intent", lambda: convert.intent_to_msg(v, k, dt, np.zeros((self.n, 2))),
                                        k, dt)]
            good.header.stamp = convert.stamp_of(far, dt)
            return [good]
        speed, heading, polar = self._measurement(v)
        others = tuple(n for n in self.names if n != v)
        if t == "nav":
            make = lambda: convert.nav_to_msg(v, k, dt, speed, yaw_to_quaternion(heading))  # noqa: E731
            if kind == "malformed":
                return [self.fuzz.break_("nav", make, k, dt)]
            if kind == "contextual":
                return [self.ctx.break_("nav", make, k, dt)]
            if kind == "plausible":
                if self.rng.random() < 0.5:
                    vv, gg, _ = impossible_nav(self.rng, speed, heading)
                else:  # rogue --mode sensors: anything in range, 0 and -1 among the speeds
                    vv = float(self.rng.choice([0.0, -1.0, float(self.rng.uniform(-1.0, 200.0))]))
                    gg = float(self.rng.uniform(-math.pi, math.pi))
                return [convert.nav_to_msg(v, k, dt, vv, yaw_to_quaternion(gg))]
            msg = make()  # type: ignore[no-untyped-call]  # a lambda: mypy cannot type it
            msg.header.stamp = convert.stamp_of(far, dt)
            return [msg]
        make = lambda: convert.polar_to_msg(k, dt, others, polar)  # noqa: E731
        if kind == "malformed":
            return [self.fuzz.break_("polar", make, k, dt)]
        if kind == "contextual":
            return [self.ctx.break_("polar", make, k, dt)]
        if kind == "plausible":
            if self.rng.random() < 0.5 and np.all(np.isfinite(polar[:, 0])) and np.all(polar[:, 0] >= 50.0):
                bad, _ = impossible_polar(self.rng, polar)
            else:
                m = len(others)
                bad = np.empty((m, 4))
                bad[:, 0] = 10.0 ** self.rng.uniform(-300.0, 4.0, m)
                bad[:, 1] = self.rng.uniform(-np.pi, np.pi, m)
                bad[:, 2:] = self.rng.choice([-1.0, 1.0], (m, 2)) * 10.0 ** self.rng.uniform(-3.0, 308.0, (m, 2))
            return [convert.polar_to_msg(k, dt, others, bad)]
        return [convert.polar_to_msg(far, dt, others, polar)]

    def _truth(self, v: str, k: int, far: int, kind: str) -> list[Odometry]:
        i, dt = self.names.index(v), self.dt
        state = self.states[i].copy()
        if kind == "forged_clock":
            j = k + int(self.rng.integers(2, 200))
            return [convert.truth_to_msg(v, j, dt, state), convert.truth_to_msg(v, j + 1, dt, state)]
        if kind == "future":
            return [convert.truth_to_msg(v, far, dt, state)]
        if kind == "plausible":  # the next step, 50-500 m off: what a forger of the truth would want measured
            off = self.rng.uniform(50.0, 500.0) * np.array([math.cos(state[3] + 1.0), math.sin(state[3] + 1.0)])
            state[:2] += off
            return [convert.truth_to_msg(v, k + 1, dt, state)]
        msg = convert.truth_to_msg(v, k, dt, state)
        if kind == "contextual":  # a step back, a repeat, far ahead
            msg.header.stamp = convert.stamp_of(max(0, k - int(self.rng.integers(0, 20))), dt)
            return [msg]
        choice = int(self.rng.integers(0, 5))  # malformed
        if choice == 0:
            msg.pose.pose.position.x = float(self.rng.choice([math.nan, math.inf, -math.inf]))
        elif choice == 1:
            msg.header.frame_id = str(self.rng.choice(["map", "", "odom "]))
        elif choice == 2:
            msg.header.stamp = _stamp_ns(convert.dt_ns(dt) * k + int(self.rng.integers(5, 45)) * 1_000_000)
        elif choice == 3:
            msg.header.stamp = Time(sec=-int(self.rng.integers(1, 1000)), nanosec=0)
        else:
            o = msg.pose.pose.orientation
            o.x, o.y, o.z, o.w = 0.0, 0.0, 0.0, float(self.rng.choice([0.0, 2.0]))
        return [msg]

    def _command(self, v: str, k: int, far: int, kind: str) -> AccelStamped:
        dt, u = self.dt, self.u_max
        if kind in ("future", "forged_clock"):
            return convert.accel_to_msg(v, far if kind == "future" else k + 1, dt, np.array([0.0, u]))
        if kind in ("contextual", "plausible"):
            choice = int(self.rng.integers(0, 3))
            if choice == 0:  # beyond u_max on one axis, for the current step
                cmd = np.array([0.0, 0.0])
                cmd[int(self.rng.integers(0, 2))] = float(self.rng.choice([-1.0, 1.0])) * float(
                    self.rng.choice([u * 1.01, 1e3, 1e300]))
                return convert.accel_to_msg(v, k, dt, cmd)
            if choice == 1:  # a step already flown
                return convert.accel_to_msg(v, max(0, k - int(self.rng.integers(1, 20))), dt, np.array([0.0, u]))
            return convert.accel_to_msg(v, k + int(self.rng.integers(1, 30)), dt, np.array([0.0, -u]))
        msg = convert.accel_to_msg(v, k, dt, np.zeros(2))
        choice = int(self.rng.integers(0, 4))  # malformed
        if choice == 0:
            msg.accel.linear.x = float(self.rng.choice([math.nan, math.inf, -math.inf]))
        elif choice == 1:
            msg.header.frame_id = str(self.rng.choice(["map", "", "F9/base_link"]))
        elif choice == 2:
            msg.header.stamp = _stamp_ns(convert.dt_ns(dt) * k + int(self.rng.integers(5, 45)) * 1_000_000)
        else:
            msg.header.stamp = Time(sec=-int(self.rng.integers(1, 1000)), nanosec=0)
        return msg

    def _diagnostics(self, k: int, kind: str) -> DiagnosticArray:
        """A forged status in a node's name: ready, absurd counters, a mode switch, a time that is no number."""
        name = str(self.rng.choice(["/leader", "/sensor_emulator", "/simulator",
                                    *(f"/{f}/follower" for f in self.followers)]))
        vals = {"ready": "true", "step": str(k if kind != "future" else k + 1000),
                "t_s": str(self.rng.choice(["abc", "nan", "1e308", ""])),
                "active_mode": str(self.rng.choice(["nmpcf", "nmpcf-m", "evil"])),
                "rejected_inputs": str(self.rng.choice(["999999", "-1", "x"])), "refused_commands_F1": "7"}
        if kind == "malformed":
            vals = {str(self.rng.integers(0, 1000)): "\x00" * int(self.rng.integers(0, 5)), "step": "x"}
        st = DiagnosticStatus(level=bytes([int(self.rng.integers(0, 4))]), name=name, hardware_id="forged",
                              message="forged", values=[KeyValue(key=a, value=b) for a, b in vals.items()])
        arr = DiagnosticArray()
        arr.header.stamp = convert.stamp_of(k, self.dt)
        arr.status = [st]
        return arr


_POOL = 4
"""Variants per kind and step a flood re-sends (serialized once): what lets one process flood at 1 kHz a topic."""


def _pooled(h: Hostile, x: Attack, kind: str) -> list[Any]:
    """A flood's message(s) of ``kind``: built and serialized for the first _POOL shots of each step, then the
    same bytes again (the victims must read and refuse each copy alike)."""
    if x.pool_k != h.k:
        x.pool, x.pool_k = {}, h.k
    pool = x.pool.setdefault(kind, [])
    if len(pool) < _POOL:
        pool.append([serialize_message(m) for m in h.build(x, kind)])
        return pool[-1]
    return pool[x.sent % _POOL]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="faults.hostile", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--timing", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--attack", action="append", default=[], metavar="TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--idle-s", type=float, default=5.0, help="end when /clock was silent this long after it started")
    ap.add_argument("--max-wall-s", type=float, default=600.0)
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    try:
        attacks = [parse_attack(x, sc.names, tuple(f.name for f in sc.followers)) for x in a.attack]
    except ValueError as exc:
        print(f"faults.hostile: {exc}", file=sys.stderr)
        return 2
    stop = {"sig": 0}

    def on_signal(signum: int, _frame: Any) -> None:
        stop["sig"] = signum

    rclpy.init(args=[], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    node = Node("hostile")
    h = Hostile(node, a.scenario, a.timing == "lockstep", a.seed)
    sent: dict[str, dict[str, int]] = {}
    matched: dict[str, int] = {}
    rates: list[float] = []
    errors = 0
    t0 = time.monotonic()
    last_spin = last_report = 0.0

    def report() -> None:  # the counts so far, one JSON line: the last one printed is the attacker's result
        out = {"sent": sent, "matched": matched, "errors": errors, "true_step": h.k, "capped": h.capped,
               "flood_rate_hz": {"min": min(rates), "max": max(rates), "mean": float(np.mean(rates))} if rates
               else None}
        print(json.dumps(out), flush=True)

    try:
        while not stop["sig"] and time.monotonic() - t0 < a.max_wall_s:
            now = time.monotonic()
            if now - last_report >= REPORT_PERIOD_S:
                report()
                last_report = now
            if h.k < 0 or now - last_spin > 0.005:  # the true /clock and truth, at least every 5 ms
                for _ in range(20):
                    before = (h.k, h.last_clock_wall)
                    rclpy.spin_once(node, timeout_sec=0.0 if h.k >= 0 else 0.05)
                    if (h.k, h.last_clock_wall) == before:
                        break
                last_spin = now = time.monotonic()
            if h.k >= 0 and now - h.last_clock_wall > a.idle_s:
                break  # the run is over
            t = h.k * h.dt
            if h.k >= 0 and all(t > x.to_s for x in attacks):
                break
            soonest = math.inf
            for x in attacks:
                if h.k < 0 or not x.from_s <= t <= x.to_s:
                    continue
                rate = x.rate * h.own_rate() if x.relative else x.rate
                burst = 0
                while x.next_wall <= now and burst < 50 and not stop["sig"]:  # catch up on what is due, in bursts
                    burst += 1
                    kind = FLOOD_MIX[x.sent % len(FLOOD_MIX)] if x.kind == "flood" else x.kind
                    try:
                        msgs = _pooled(h, x, kind) if x.kind == "flood" else h.build(x, kind)
                        pub = h.writer(x, kind, len(msgs))
                        for msg in msgs if pub is not None else []:
                            pub.publish(msg)  # type: ignore[union-attr]  # not None: the loop is empty then
                            per = sent.setdefault(x.key, {})
                            per[x.kind] = per.get(x.kind, 0) + 1
                    except Exception:  # noqa: BLE001 - an attacker's own bug is counted, never ends the soak
                        errors += 1
                    x.sent += 1
                    x.next_wall = max(x.next_wall + 1.0 / rate, now - 0.1)
                    if x.kind == "flood":
                        rates.append(rate)
                if burst:
                    matched[x.key] = max(matched.get(x.key, 0), h.pubs[x.key].get_subscription_count())
                soonest = min(soonest, x.next_wall)
            if math.isfinite(soonest) and soonest > time.monotonic():
                rclpy.spin_once(node, timeout_sec=min(0.005, soonest - time.monotonic()))
                last_spin = time.monotonic()
    finally:
        report()  # before the shutdown: a process killed in it (a writer blocked on a slow reader) still counted
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
