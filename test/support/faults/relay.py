"""Relay between the sensor emulator and a follower that blanks chosen measurements (a sensor fault).

Start the sensor emulator with ``-r /F1/sensors/polar:=/F1/sensors/polar_raw`` and this relay with
``--blank F1:leader:10:13``: F1 then gets every polar message, in order, with the leader's range and LOS
"not measured" (NaN, as a dropout) from t = 10 s to 13 s; nav passes untouched (it is not relayed).

    python -m support.faults.relay --scenario S.yaml --blank F1:leader:10:13 [--ros-args ...]
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from nmpc_formation.core.errors import FormationError
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import convert, qos

from .blanking import Blank, blank_polar_msg, parse_blank

__all__ = ["BlankRelay", "main", "raw_topic"]


def raw_topic(follower: str) -> str:
    """Where the sensor emulator publishes F's polar message when the relay sits in between."""
    return topics.polar(follower) + "_raw"


class BlankRelay(Node):
    def __init__(self, dt: float, blanks: list[Blank], lockstep: bool) -> None:
        super().__init__("fault_relay")
        self.dt = dt
        self.blanks = blanks
        self.relayed = 0
        self.blanked = 0
        self.subs = []
        self.pubs = {}
        for f in sorted({b.follower for b in blanks}):
            self.pubs[f] = self.create_publisher(JointState, topics.polar(f), qos.sensor(lockstep))
            self.subs.append(self.create_subscription(JointState, raw_topic(f), lambda m, f=f: self._on(f, m),
                                                      qos.sensor(lockstep)))

    def _on(self, follower: str, msg: JointState) -> None:
        k = convert.time_ns(msg.header.stamp) // convert.dt_ns(self.dt)
        gone = [b.vehicle for b in self.blanks if b.follower == follower and b.active(int(k))]
        if gone:
            msg = blank_polar_msg(msg, gone)
            self.blanked += 1
        self.pubs[follower].publish(msg)
        self.relayed += 1


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    ros_args = args[args.index("--ros-args"):] if "--ros-args" in args else []
    own = args[: len(args) - len(ros_args)]
    ap = argparse.ArgumentParser(prog="faults.relay", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--blank", action="append", default=[], metavar="F:VEHICLE:FROM_S:TO_S")
    ap.add_argument("--timing", default="lockstep", choices=("lockstep", "realtime"))
    a = ap.parse_args(own)
    try:
        sc = load_scenario(a.scenario)
        blanks = [parse_blank(b, sc.controller.dt) for b in a.blank]
    except (FormationError, ValueError) as exc:
        print(f"faults.relay: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    rclpy.init(args=["--ros-args", *ros_args[1:]] if ros_args else None)
    node = BlankRelay(sc.controller.dt, blanks, a.timing == "lockstep")
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
