"""A forger of the simulator's topics: /clock and truth stamps from a second writer (issue 10 item 2).

    python -m support.faults.forge --scenario S.yaml --after-step 50 --clock 149 150 --truth 150
    python -m support.faults.forge --scenario S.yaml --after-step 50 --clock-ahead 1000 --count 200

Once the true /clock reached --after-step it sends, with its own rclpy writers and the simulator's QoS:
``--clock K ...`` one /clock per listed step (``149 150``: a forged jump and its "confirmation");
``--truth K`` the truth of every vehicle stamped at step K (each at its scenario start state: well formed
and plausible); ``--truth-flood N`` N truth messages of the first vehicle (the leader) stamped 1..N steps past the
step /clock announced (steps that never complete: a buffer flood); ``--clock-ahead D --count N`` N /clock messages each D steps past the true /clock.
Waits up to --wait-s for --matches subscribers of /clock first (meanwhile it says whether it hears every node of the
run, ``observer.beacon_of``: a lockstep run waits for /forger); prints one JSON line
{"clock_sent", "truth_sent", "matched", "acked"} and exits 0.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.world import TeamTruth
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import convert, qos

from .observer import beacon_of

__all__ = ["main"]


def _keep_all(profile: QoSProfile) -> QoSProfile:
    """The topic's QoS with every sample kept until acknowledged (what is sent is what the victims get)."""
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=profile.reliability, durability=profile.durability)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="faults.forge", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--after-step", type=int, default=0, help="send once the true /clock announced this step")
    ap.add_argument("--clock", type=int, nargs="*", default=[], metavar="K", help="forged /clock steps, in order")
    ap.add_argument("--clock-ahead", type=int, default=0, metavar="D", help="with --count: /clock D steps ahead")
    ap.add_argument("--count", type=int, default=0)
    ap.add_argument("--truth", type=int, default=None, metavar="K", help="truth of every vehicle at step K")
    ap.add_argument("--truth-flood", type=int, default=0, metavar="N", help="N future-stamped truth messages")
    ap.add_argument("--rate", type=float, default=200.0, help="messages per second (wall)")
    ap.add_argument("--matches", type=int, default=1, help="/clock subscribers to wait for")
    ap.add_argument("--wait-s", type=float, default=60.0)
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    dt = sc.controller.dt
    start = TeamTruth.from_scenario(sc).states
    rclpy.init(args=[])
    node = Node("forger")
    clock = {"k": -1}

    def on_clock(msg: Clock) -> None:
        clock["k"] = max(clock["k"], convert.step_of(msg.clock, dt))  # the forger believes everything

    beacon = beacon_of(node, sc, node.create_subscription(Clock, topics.CLOCK, on_clock, qos.CLOCK))
    pub_clock = node.create_publisher(Clock, topics.CLOCK, _keep_all(qos.CLOCK))
    pub_truth = {n: node.create_publisher(Odometry, topics.truth(n), _keep_all(qos.STATE)) for n in sc.names}
    out = {"clock_sent": 0, "truth_sent": 0, "matched": 0}
    period = 1.0 / a.rate

    def send_clock(k: int) -> None:
        msg = Clock()
        msg.clock = convert.stamp_of(k, dt)
        pub_clock.publish(msg)
        out["clock_sent"] += 1
        time.sleep(period)

    def send_truth(k: int, vehicles: int = len(sc.names)) -> None:
        for i, n in enumerate(sc.names[:vehicles]):
            pub_truth[n].publish(convert.truth_to_msg(n, k, dt, np.asarray(start[i], dtype=np.float64)))
            out["truth_sent"] += 1
            time.sleep(period)

    end_wait = time.monotonic() + a.wait_s
    try:
        while pub_clock.get_subscription_count() < a.matches and time.monotonic() < end_wait:
            rclpy.spin_once(node, timeout_sec=0.05)
            beacon.tick()
        while clock["k"] < a.after_step and time.monotonic() < end_wait + 600.0:
            rclpy.spin_once(node, timeout_sec=0.05)
            beacon.tick()
        out["matched"] = pub_clock.get_subscription_count()
        if out["matched"]:
            for k in a.clock:
                send_clock(k)
            for _ in range(a.count):
                rclpy.spin_once(node, timeout_sec=0.0)
                send_clock(clock["k"] + a.clock_ahead)
            if a.truth is not None:
                send_truth(a.truth)
            base = clock["k"]
            for j in range(1, a.truth_flood + 1):
                send_truth(base + j, 1)
            acked = pub_clock.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
            acked = all([acked, *(p.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
                                  for p in pub_truth.values())])
            out["acked"] = bool(acked)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
