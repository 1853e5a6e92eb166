"""One serialized 50-point intent decoded to a core Intent three ways: the hand CDR parser, rosbags, rclpy.

    .venv/bin/python bench/intent_decode.py [--repeat 2000] [--rounds 7]

Each way does the whole job the follower needs (bytes -> checked Intent); the rounds interleave the three
so that a change of machine load hits all alike. Prints per-decode medians over rounds and the ratios.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nmpc_formation.bag.reader import jazzy_typestore
from nmpc_formation.interfaces import codec
from nmpc_formation.interfaces.intent_cdr import intent_from_cdr
from nmpc_formation.interfaces.rclpy_adapter import RCLPY

DT, N, LIMIT = 0.1, 50, 30.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2000, help="decodes per way and round")
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    accel = np.random.default_rng(0).uniform(-19.0, 19.0, (N, 2))
    data = bytes(serialize_message(codec.intent_to_msg(RCLPY, "leader", 3, DT, accel)))
    ts = jazzy_typestore()
    ways = {
        "hand parser (intent_cdr)": lambda: intent_from_cdr(data, "leader", DT, LIMIT, N),
        "rosbags deserialize_cdr + codec": lambda: codec.intent_from_msg(
            ts.deserialize_cdr(data, codec.INTENT), "leader", DT, LIMIT),
        "rclpy deserialize_message + codec": lambda: codec.intent_from_msg(
            deserialize_message(data, MultiDOFJointTrajectory), "leader", DT, LIMIT),
    }
    for f in ways.values():  # same answer, and warm
        assert np.array_equal(f()[1].accel, accel)
    times: dict[str, list[float]] = {k: [] for k in ways}
    for _ in range(a.rounds):
        for name, f in ways.items():
            t0 = time.perf_counter()
            for _ in range(a.repeat):
                f()
            times[name].append((time.perf_counter() - t0) / a.repeat * 1e6)
    med = {k: statistics.median(v) for k, v in times.items()}
    hand = med["hand parser (intent_cdr)"]
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, {len(data)} B intent, "
          f"{a.rounds} rounds x {a.repeat}")
    for name, m in med.items():
        print(f"  {name:36s} median {m:7.1f} us  ({m / hand:4.1f}x the hand parser; rounds {min(times[name]):.1f}"
              f"-{max(times[name]):.1f} us)")


if __name__ == "__main__":
    main()
