"""A rogue on the radio link: a second publisher on a vehicle's intent topic, or a listener on it.

    python -m support.faults.rogue --vehicle leader --mode wild --count 300 --rate 50 --scenario S.yaml
    python -m support.faults.rogue --vehicle leader --mode plausible --count 300 ...
    python -m support.faults.rogue --vehicle leader --mode listen --seconds 8 ...
    python -m support.faults.rogue --vehicle F1 --mode command --count 200 --stamp-offset 50 ...
    python -m support.faults.rogue --vehicle F1 --mode sensors --count 1000 --rate 100 ...

``wild``: intents broken by the ``faults.mutate`` intent mutations (NaN, > 3 g, wrong frame or joint,
uneven times, off-grid stamps), stamped at the step /clock last announced. ``plausible``: well-formed
intents of that step that lie (a constant 1 g turn), which no validation can tell from the truth.
Senders wait for --matches subscribers first (meanwhile saying whether they hear every node of the run,
``observer.beacon_of``: a lockstep run that must not be over before --after-step waits for /rogue); "matched" is
the most they saw while sending. They write
with KEEP_ALL history: a KEEP_LAST writer (depth 10) sending at 100 Hz on a loaded machine overwrites
samples not yet acknowledged, so "sent" would not be what the victim got.
``command``: a second writer on the vehicle's cmd_accel (what the simulator applies), cycling through a
command stamped --stamp-offset + (0..29) steps ahead of /clock (a pre-stamped burst; 2 g left turn), one
of 1e300 m/s^2 and one with a NaN (both for the step /clock announced); "sent_by_kind" counts each. With
--plausible instead: ``PLAUSIBLE_COMMAND`` (within u_max) for the step /clock announced, the issue 25 ``cmd_rogue``
that used to be flown whenever it came before the vehicle's own; --lead N sends N commands stamped 1000 steps ahead
first, as fast as it can (its count is then ahead of any vehicle's).
``sensors``: plausible garbage on a follower's own sensor topics, nav and polar in turn, stamped at the step
/clock announced: finite values that every per-message check lets pass (ranges log-uniform in 1e-300..10 km,
LOS in (-pi, pi], rates up to +-1e308, own speed in [-1, 200] m/s, 0 among them, any heading).
``bytes``: bytes that are no message of the topic's type, written raw: first --count-diag on /diagnostics while
the run waits (before this rogue says it is ready: the simulator reads /diagnostics only then), then --count on
/clock from --after-step on (``MALFORMED_CLOCK``, in turn; every one of them fits the Clock type's size, so rmw
sends it), each followed by one on the leader's /formation/slots and the relayed slots (``MALFORMED_SLOTS``; the
followers read those when they listen to the leader) with --slots; "sent_by_kind" counts them per topic.
``listen``: count the intents that arrive (what a victim would see). Waits up to --wait-s for a matched
subscriber (or publisher), sends, waits for acknowledgements, then prints one JSON line and exits:
{"mode", "sent", "received", "matched", "acked"} ("acked": every sample acknowledged within 10 s).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.world import yaw_to_quaternion
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import convert, qos

from .mutate import MALFORMED, Fuzzer
from .observer import beacon_of

__all__ = ["main", "MALFORMED_CLOCK", "MALFORMED_DIAGNOSTICS", "PLAUSIBLE_COMMAND"]

PLAUSIBLE_COMMAND = (-3.25, 17.5)
"""--mode command --plausible: [a_T, a_N] m/s^2, within u_max = 19.62 per axis (and no follower's exact value)."""

MALFORMED_CLOCK = (b"\x00\x01\x00\x00\x01", b"\x00\x01\x00\x00", b"\x07\x07\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00",
                   b"\x00\x01\x00\x00\x00\x00")
"""Not a serialized Clock: truncated (1, 0 and 2 bytes of its 8), an unknown encapsulation."""

MALFORMED_DIAGNOSTICS = (b"\x00\x01\x00\x00\x01", b"\x00\x01\x00\x00" + b"\x00" * 8 + b"\xff\xff\xff\x7f" + b"x" * 16,
                         b"\x07\x07\x00\x00" + b"\x00" * 16)
"""Not a serialized DiagnosticArray: truncated, a frame_id string longer than the message, an unknown encapsulation."""

MALFORMED_SLOTS = b"\x00\x01\x00\x00\x01"
"""Not a serialized JointState (truncated)."""

_WRITER = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=qos.INTENT.reliability,
                     durability=qos.INTENT.durability)
"""The rogue's writer: the intent topic's QoS, but every sample kept until acknowledged."""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="faults.rogue", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--vehicle", default="leader")
    ap.add_argument("--mode", choices=("wild", "plausible", "listen", "command", "sensors", "bytes"), default="wild")
    ap.add_argument("--timing", choices=("lockstep", "realtime"), default="realtime", help="sensors: their QoS")
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--count-diag", type=int, default=0, help="bytes: how many on /diagnostics before the run")
    ap.add_argument("--slots", action="store_true", help="bytes: one on each slot topic after each /clock one")
    ap.add_argument("--rate", type=float, default=50.0, help="messages per second (wall)")
    ap.add_argument("--seconds", type=float, default=5.0, help="listen: how long")
    ap.add_argument("--wait-s", type=float, default=20.0, help="how long to wait for a match")
    ap.add_argument("--matches", type=int, default=1, help="subscribers to wait for before sending")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--stamp-offset", type=int, default=0, help="stamp = the step /clock announced + this")
    ap.add_argument("--after-step", type=int, default=0, help="send once /clock announced this step")
    ap.add_argument("--plausible", action="store_true", help="command: PLAUSIBLE_COMMAND for the current step")
    ap.add_argument("--lead", type=int, default=0, help="command: this many far-future commands first")
    ap.add_argument("--node-name", default="rogue", help="the rogue's node name")
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    dt, n = sc.controller.dt, sc.controller.horizon
    rclpy.init(args=[])
    node = Node(a.node_name)
    clock = {"k": 0}

    def on_clock(msg: Clock) -> None:
        try:
            clock["k"] = max(clock["k"], convert.step_of(msg.clock, dt))
        except ValueError:
            pass

    beacon = beacon_of(node, sc, node.create_subscription(Clock, topics.CLOCK, on_clock, qos.CLOCK))
    out = {"mode": a.mode, "sent": 0, "received": 0, "matched": 0}
    end_wait = time.monotonic() + a.wait_s
    try:
        if a.mode == "listen":
            def on_intent(_msg: MultiDOFJointTrajectory) -> None:
                out["received"] += 1
            sub = node.create_subscription(MultiDOFJointTrajectory, topics.intent(a.vehicle), on_intent, qos.INTENT)
            end = time.monotonic() + a.seconds
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
                out["matched"] = max(out["matched"], sub.get_publisher_count())
        elif a.mode == "sensors":
            others = tuple(v for v in sc.names if v != a.vehicle)
            pub_nav = node.create_publisher(Odometry, topics.nav(a.vehicle), qos.sensor(a.timing == "lockstep"))
            pub_polar = node.create_publisher(JointState, topics.polar(a.vehicle), qos.sensor(a.timing == "lockstep"))
            while min(pub_nav.get_subscription_count(), pub_polar.get_subscription_count()) < a.matches \
                    and time.monotonic() < end_wait:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            out["matched"] = min(pub_nav.get_subscription_count(), pub_polar.get_subscription_count())
            while clock["k"] < a.after_step and time.monotonic() < end_wait + 600.0:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            rng = np.random.default_rng(a.seed)
            if out["matched"]:
                for i in range(a.count):
                    rclpy.spin_once(node, timeout_sec=0.0)
                    k = clock["k"]
                    if i % 2 == 0:
                        v = float(rng.choice([0.0, -1.0, float(rng.uniform(-1.0, 200.0))]))
                        pub_nav.publish(convert.nav_to_msg(a.vehicle, k, dt, v,
                                                           yaw_to_quaternion(float(rng.uniform(-np.pi, np.pi)))))
                    else:
                        m = len(others)
                        polar = np.empty((m, 4))
                        polar[:, 0] = 10.0 ** rng.uniform(-300.0, 4.0, m)
                        polar[:, 1] = rng.uniform(-np.pi, np.pi, m)
                        polar[:, 2:] = rng.choice([-1.0, 1.0], (m, 2)) * 10.0 ** rng.uniform(-3.0, 308.0, (m, 2))
                        pub_polar.publish(convert.polar_to_msg(k, dt, others, polar))
                    out["sent"] += 1
                    time.sleep(1.0 / a.rate)
        elif a.mode == "bytes":
            pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, QoSProfile(
                history=HistoryPolicy.KEEP_ALL, reliability=qos.DIAGNOSTICS.reliability,
                durability=qos.DIAGNOSTICS.durability))
            pub_clock = node.create_publisher(Clock, topics.CLOCK, QoSProfile(
                history=HistoryPolicy.KEEP_ALL, reliability=qos.CLOCK.reliability, durability=qos.CLOCK.durability))
            by_kind = {topics.DIAGNOSTICS: 0, topics.CLOCK: 0}
            slot_topics = (topics.FORMATION_SLOTS, topics.slots(sc.leader.name)) if a.slots else ()
            slot_qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=qos.SLOTS.reliability,
                                  durability=qos.SLOTS.durability)
            pub_slots = [node.create_publisher(JointState, t, slot_qos) for t in slot_topics]
            by_kind.update({t: 0 for t in slot_topics})

            def simulator_reads() -> bool:  # the simulator's /diagnostics reader is matched (not just our own)
                return any(i.node_name == "simulator" for i in node.get_subscriptions_info_by_topic(topics.DIAGNOSTICS))

            while not (simulator_reads() and pub_diag.get_subscription_count() >= 2) and time.monotonic() < end_wait:
                rclpy.spin_once(node, timeout_sec=0.05)  # (2: the simulator's reader and our own beacon's)
            out["matched"] = pub_clock.get_subscription_count()
            for i in range(a.count_diag):
                pub_diag.publish(MALFORMED_DIAGNOSTICS[i % len(MALFORMED_DIAGNOSTICS)])
                by_kind[topics.DIAGNOSTICS] += 1
                time.sleep(1.0 / a.rate)
            pub_diag.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
            while clock["k"] < a.after_step and time.monotonic() < end_wait + 600.0:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            for i in range(a.count):
                pub_clock.publish(MALFORMED_CLOCK[i % len(MALFORMED_CLOCK)])
                by_kind[topics.CLOCK] += 1
                for t, p in zip(slot_topics, pub_slots):
                    p.publish(MALFORMED_SLOTS)
                    by_kind[t] += 1
                time.sleep(1.0 / a.rate)
            out["sent"] = sum(by_kind.values())
            out["acked"] = bool(pub_clock.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0)))
            out["sent_by_kind"] = by_kind
        elif a.mode == "command":
            cmd_writer = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=qos.COMMAND.reliability,
                                    durability=qos.COMMAND.durability)
            pub = node.create_publisher(AccelStamped, topics.cmd_accel(a.vehicle), cmd_writer)
            while pub.get_subscription_count() < a.matches and time.monotonic() < end_wait:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            out["matched"] = pub.get_subscription_count()
            while clock["k"] < a.after_step and time.monotonic() < end_wait + 600.0:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            kinds = {"future": 0, "huge": 0, "nan": 0}
            if out["matched"] and a.plausible:
                kinds = {"lead": 0, "plausible": 0}
                for _ in range(a.lead):
                    pub.publish(convert.accel_to_msg(a.vehicle, clock["k"] + 1000, dt, np.zeros(2)))
                    kinds["lead"] += 1
                for _ in range(a.count):
                    for _ in range(20):  # every /clock that came (one spin_once takes one): the current step's stamp
                        rclpy.spin_once(node, timeout_sec=0.0)
                    pub.publish(convert.accel_to_msg(a.vehicle, clock["k"], dt, np.array(PLAUSIBLE_COMMAND)))
                    kinds["plausible"] += 1
                    time.sleep(1.0 / a.rate)
                out["sent"] = kinds["lead"] + kinds["plausible"]
                out["acked"] = bool(pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0)))
            elif out["matched"]:
                for i in range(a.count):
                    rclpy.spin_once(node, timeout_sec=0.0)
                    k = clock["k"]
                    kind = ("future", "huge", "nan")[i % 3]
                    if kind == "future":
                        msg = convert.accel_to_msg(a.vehicle, k + a.stamp_offset + (i // 3) % 30, dt,
                                                   np.array([0.0, sc.controller.u_max]))
                    else:
                        msg = convert.accel_to_msg(a.vehicle, k, dt, np.array([1e300 if kind == "huge" else 0.0, 0.0]))
                        if kind == "nan":
                            msg.accel.linear.y = float("nan")
                    pub.publish(msg)
                    kinds[kind] += 1
                    out["sent"] += 1
                    time.sleep(1.0 / a.rate)
                out["acked"] = bool(pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0)))
            out["sent_by_kind"] = kinds
        else:
            pub = node.create_publisher(MultiDOFJointTrajectory, topics.intent(a.vehicle), _WRITER)
            while pub.get_subscription_count() < a.matches and time.monotonic() < end_wait:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            out["matched"] = pub.get_subscription_count()
            fuzz = Fuzzer({"intent": MALFORMED["intent"]}, a.seed)
            lie = np.tile([0.0, 9.81], (n, 1))
            period = 1.0 / a.rate
            while clock["k"] < a.after_step and time.monotonic() < end_wait + 600.0:
                rclpy.spin_once(node, timeout_sec=0.05)
                beacon.tick()
            if out["matched"]:
                for _ in range(a.count):
                    rclpy.spin_once(node, timeout_sec=0.0)
                    k = clock["k"] + a.stamp_offset
                    if a.mode == "wild":
                        def valid(k: int = k) -> Any:
                            return convert.intent_to_msg(a.vehicle, k, dt, lie)

                        msg = fuzz.break_("intent", valid, k, dt)
                    else:
                        msg = convert.intent_to_msg(a.vehicle, k, dt, lie)
                    pub.publish(msg)
                    out["sent"] += 1
                    out["matched"] = max(out["matched"], pub.get_subscription_count())
                    time.sleep(period)
                out["acked"] = bool(pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0)))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
