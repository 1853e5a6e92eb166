"""Several followers in one process: one DDS participant and one executor for a group of FollowerNodes.

    python -m nmpc_formation.ros.follower_group F1 F2 F3 [--team /T] [--report-dir DIR] \\
        --ros-args --params-file config/ros/follower.yaml -p scenario:=... -p mode:=...

Each follower is the FollowerNode it is in a process of its own (``/<team>/<name>/follower``, the same topics,
status and report ``<DIR>/follower_<name>.json``); only the process is shared. ``scripts/run_formation.sh
--followers-per-process N`` starts them so. Why: rmw_fastrtps (Jazzy) under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
announces a participant only to the first 32 participant indices of the host (``maxInitialPeersRange = 32``), so a
team of 32 followers, one process each, never fully connects; and on a small computer 16 processes of one
interpreter each cost more than a few (docs/ros.md, "Followers per process"). The group's followers are solved
one after the other, in its one thread: a group is as fast as the sum of its members. They share one reader per
intent topic (``ros.intent_hub``: each intent is taken and decoded once for the group) and one /clock reader
(``ros.clock_share``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rclpy.utilities import remove_ros_args

from .clock_share import ClockShare
from .follower_node import FollowerNode
from .intent_hub import IntentHub
from .run import run_node, spin_by_parameter
from .slack import Slack

__all__ = ["FollowerGroup", "main", "parse_group"]

PROG = "follower_group"


def parse_group(argv: list[str]) -> argparse.Namespace:
    """The group's own arguments (those before --ros-args): follower names, team namespace, report folder."""
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("followers", nargs="+", help="the followers this process flies, e.g. F1 F2")
    ap.add_argument("--team", default="", help="the team's namespace ('' = root): a follower runs in <team>/<name>")
    ap.add_argument("--report-dir", default="", help="each follower's report follower_<name>.json here ('' = none)")
    a = ap.parse_args(argv)
    if len(set(a.followers)) != len(a.followers):
        ap.error(f"followers {a.followers}: each name once")
    return a


class FollowerGroup:
    """The group's FollowerNodes, in the order given, each ``<team>/<name>/follower`` with its own report."""

    def __init__(self, a: argparse.Namespace) -> None:
        self.nodes: list[FollowerNode] = []
        self.hub = IntentHub()  # one reader per intent topic for the whole group, each message decoded once
        self.clock = ClockShare()  # and one /clock reader
        self.slack = Slack()  # realtime: the intents out and in once every member has answered (ros.slack)
        for name in a.followers:
            over: dict[str, Any] = {"name": name}
            if a.report_dir:
                over["report_path"] = str(Path(a.report_dir) / f"follower_{name}.json")
            self.nodes.append(FollowerNode(namespace=f"{a.team.rstrip('/')}/{name}", overrides=over, hub=self.hub,
                                           clock_share=self.clock, slack=self.slack))

    def write_reports(self) -> None:
        for n in self.nodes:
            n.write_report()

    def destroy_node(self) -> None:
        for n in self.nodes:
            n.destroy_node()


def _spin(group: FollowerGroup) -> int:
    first, *more = group.nodes
    return spin_by_parameter(first, more=tuple(more))


def main(args: list[str] | None = None) -> None:
    """``run_node`` for a group: a bad parameter of any member is one line and exit 2, Ctrl-C ends quietly, every
    member writes its report at exit."""
    argv = sys.argv if args is None else args
    a = parse_group(remove_ros_args(argv)[1:])
    run_node(PROG, lambda: FollowerGroup(a), argv, spin=_spin, at_exit=FollowerGroup.write_reports)


if __name__ == "__main__":
    main()
