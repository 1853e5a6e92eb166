"""One log line of a node two ways: rclpy's ``get_logger().info`` and ``ros.node_log.NodeLog.info`` (rcutils direct).

    .venv/bin/python bench/log_cost.py [--lines 200] 2>/dev/null

Each way's first line in a fresh process is timed in a process of its own (rclpy's reads and caches source files on
its first line), then ``--lines`` lines alternating the two ways in one process; prints the first line's cost and the
medians [ms]. The log lines themselves go to stderr. Needs no other node: discovery is off.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time


def _first(way: str) -> float:
    """Cost [ms] of the first line of a fresh process logging ``way``."""
    pick = "n.get_logger()" if way == "rclpy" else "NodeLog(n)"
    code = ("import time, rclpy\nfrom nmpc_formation.ros.node_log import NodeLog\nrclpy.init()\n"
            f"n = rclpy.create_node('log_cost')\nlog = {pick}\n"
            "t = time.perf_counter(); log.info('first'); print((time.perf_counter() - t) * 1e3)\n")
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=200, help="lines per way after the first")
    a = ap.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"
    import rclpy

    from nmpc_formation.ros.node_log import NodeLog

    first = {w: _first(w) for w in ("rclpy", "NodeLog")}
    rclpy.init()
    node = rclpy.create_node("log_cost")
    ways = {"rclpy": node.get_logger().info, "NodeLog": NodeLog(node).info}
    for w in ways.values():
        w("warm")
    times: dict[str, list[float]] = {w: [] for w in ways}
    for i in range(a.lines):
        for name, log in ways.items():
            t = time.perf_counter()
            log(f"line {i}")
            times[name].append((time.perf_counter() - t) * 1e3)
    node.destroy_node()
    rclpy.try_shutdown()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}")
    for name in ways:
        print(f"{name:8s} first line {first[name]:7.3f} ms, then median {statistics.median(times[name]):.3f} ms "
              f"(p90 {statistics.quantiles(times[name], n=10)[-1]:.3f}) over {a.lines}")
    ratio = statistics.median(times["rclpy"]) / statistics.median(times["NodeLog"])
    print(f"ratio rclpy / NodeLog, median: {ratio:.0f}x")


if __name__ == "__main__":
    main()
