"""A hostile ground station on the slot channel, for the measurements of RELIABILITY.md "The slot channel under
attack (issue 25)": run beside a flight (``scripts/run_formation.sh --domain-id N``) in the same domain, from the
checkout with PYTHONPATH=test (``python -m support.faults.slot_attack ...``):

    PYTHONPATH=test .venv/bin/python -m support.faults.slot_attack big-request --domain-id N --names 100000 --after 8
    ... big-relay --domain-id N --names 100000 --after 8
    ... swaps --domain-id N --rate 10 --after 2
    ... rogue-relay --domain-id N --rate 1 --after 2
    ... flood --domain-id N --count 10000 --rate 1000 --after 2

``big-*``: one request of ``--names`` names (32 bytes each in CDR) to the leader (/formation/slots) or straight on the
followers' relay topic (/leader/slots); ``swaps``: valid requests to the leader that swap the first two followers'
slots of the scenario's first mission back and forth at ``--rate`` Hz, "now" (stamp 0), until /clock stops;
``rogue-relay``: the same swap written on /leader/slots directly, stamped 5 steps past /clock, at ``--rate`` Hz;
``flood``: ``--count`` valid requests at ``--rate`` Hz. Each waits for /clock to reach ``--after`` s first. Prints
one line: what it sent.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.interfaces import topics
from nmpc_formation.launch import ros_env
from nmpc_formation.ros import convert, qos


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("attack", choices=("big-request", "big-relay", "swaps", "rogue-relay", "flood"))
    ap.add_argument("--domain-id", type=int, required=True)
    ap.add_argument("--scenario", default="config/scenarios/paper.yaml")
    ap.add_argument("--names", type=int, default=100_000)
    ap.add_argument("--rate", type=float, default=10.0, help="messages a second [Hz, wall]")
    ap.add_argument("--count", type=int, default=10_000)
    ap.add_argument("--after", type=float, default=2.0, help="start once /clock is at this time [s]")
    args = ap.parse_args()
    os.environ.update(ros_env(args.domain_id))
    sc = load_scenario(args.scenario)
    first = sc.missions[0].slots
    a, b = (f.name for f in sc.followers[:2])
    swap = {**first, a: first[b], b: first[a]}
    lead = sc.leader.name
    rclpy.init()
    node = rclpy.create_node("slot_attack")
    now = {"t": -1.0, "wall": time.monotonic()}

    def on_clock(msg: Clock) -> None:
        now["t"], now["wall"] = msg.clock.sec + msg.clock.nanosec * 1e-9, time.monotonic()

    node.create_subscription(Clock, topics.CLOCK, on_clock, qos.CLOCK)
    req = node.create_publisher(JointState, topics.relative(topics.FORMATION_SLOTS), qos.SLOTS)
    relay = node.create_publisher(JointState, topics.relative(topics.slots(lead)), qos.SLOTS)
    end = time.monotonic() + 120
    while now["t"] < args.after and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    if now["t"] < args.after:
        print("slot_attack: no /clock reached --after within 120 s", file=sys.stderr)
        return 1
    dt_ns = convert.dt_ns(sc.controller.dt)
    sent, t0 = 0, time.monotonic()
    if args.attack.startswith("big-"):
        big = {f"X{i:07d}": (100.0, 0.1) for i in range(args.names)}
        (req if args.attack == "big-request" else relay).publish(convert.slots_to_msg(lead, 0, big))
        sent = 1
        time.sleep(2.0)
    else:
        pub = relay if args.attack == "rogue-relay" else req
        limit = args.count if args.attack == "flood" else 10**9
        while sent < limit and time.monotonic() - now["wall"] < 3.0:  # until /clock has stopped for 3 s
            stamp = (round(now["t"] / sc.controller.dt) + 5) * dt_ns if args.attack == "rogue-relay" else 0
            pub.publish(convert.slots_to_msg(lead, stamp, swap if sent % 2 == 0 else first))
            sent += 1
            target = t0 + sent / args.rate
            while (left := target - time.monotonic()) > 0:
                rclpy.spin_once(node, timeout_sec=left)
    print(f"slot_attack {args.attack}: sent {sent} in {time.monotonic() - t0:.1f} s from t = {args.after:g} s",
          flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
