"""The recorder's start: 'ready' only once every writer provably reaches it, and a count of what it missed.

A reader matched on the recorder's side does not mean the writer has matched it (a reliable, volatile writer sends
only to the readers it has matched): under load the recorder said ready while the leader's and F1's writers had
not matched it, and the bag lacked their first 77-78 lockstep commands (docs/testing.md). A node of the run that
says nothing on /diagnostics here cannot prove its writers reach the recorder, so the recorder must not be ready.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from nmpc_formation.bag import open_bag
from nmpc_formation.core.recording import MISSED_KEY, MISSED_TOPICS_KEY
from support.paths import ROOT

pytestmark = pytest.mark.ros

SCENARIO = "name: start\nleader: {name: leader}\nfollowers: {}\n"
"""A run of the leader alone: the recorder waits for /leader/truth/odom and /leader/cmd_accel, and for the run's
nodes /simulator, /leader and /sensor_emulator among their writers."""


class _Leader:
    """A node named /leader in the test process: /scenario (latched), its truth and command writers, a /diagnostics
    writer that says its status only when ``speak`` is set, and a reader of the recorder's status."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import AccelStamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import String

        from nmpc_formation.ros import qos

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)  # the domain fixture's ROS_DOMAIN_ID, localhost discovery
        self.node = rclpy.create_node("leader", context=self.ctx)
        self.node.create_publisher(String, "/scenario", qos.SCENARIO).publish(String(data=SCENARIO))
        self.cmd = self.node.create_publisher(AccelStamped, "/leader/cmd_accel", qos.COMMAND)
        self.truth = self.node.create_publisher(Odometry, "/leader/truth/odom", qos.STATE)
        self.diag = self.node.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self.recorder: list[dict[str, str]] = []
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos.DIAGNOSTICS)
        self.speak = False
        self._said = 0.0
        from rclpy.executors import SingleThreadedExecutor

        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def _on_diag(self, msg: Any) -> None:
        self.recorder += [{kv.key: kv.value for kv in st.values} for st in msg.status if st.name == "/recorder"]

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)
            if self.speak and time.monotonic() - self._said >= 0.1:
                self._said = time.monotonic()
                self._say()

    def _say(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        st = DiagnosticStatus(name=self.node.get_fully_qualified_name(), hardware_id="leader", message="waiting",
                              values=[KeyValue(key="ready", value="true")])
        self.diag.publish(DiagnosticArray(status=[st]))

    def recorder_says(self, cond: Callable[[dict[str, str]], bool], timeout: float = 30.0) -> dict[str, str]:
        """The first status of the recorder, from now on, for which ``cond`` holds (bounded wait)."""
        seen = len(self.recorder)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.spin(0.05)
            for v in self.recorder[seen:]:
                if cond(v):
                    return v
            seen = len(self.recorder)
        raise AssertionError(f"no such status of the recorder in {timeout} s; last: {self.recorder[-1:]}")

    def commands(self, steps: range) -> None:
        from geometry_msgs.msg import AccelStamped

        for k in steps:
            m = AccelStamped()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 100_000_000, 1_000_000_000)
            m.header.frame_id = "leader"
            m.accel.linear.x = float(k)
            self.cmd.publish(m)

    def close(self) -> None:
        import rclpy

        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _recorder(bag: Path, env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "nmpc_formation.bag.recorder_node", "--ros-args",
                             "-p", f"path:={bag}", "-p", "announce_ready:=true"], env=env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stop(rec: subprocess.Popen[str]) -> tuple[int, str]:
    rec.send_signal(signal.SIGINT)
    _, err = rec.communicate(timeout=20)
    return rec.returncode, err


def _commands_in(bag: Path) -> tuple[list[int], dict[str, str]]:
    with open_bag(bag) as r:
        steps = [round(r.decode(raw, conn.msgtype).accel.linear.x)
                 for conn, _, raw in r.messages(["/leader/cmd_accel"])]
        return steps, dict(r.info.custom_data)


def test_the_recorder_is_not_ready_while_a_writer_of_the_run_is_unproven_then_records_from_the_first(
        domain: Any, tmp_path: Path) -> None:
    """Its readers are matched, but /leader says nothing: nothing proves that /leader's writers have matched them
    (before the fix, 'ready' on the readers' side alone: this status said ready). Once /leader speaks it is ready,
    and the commands sent at once, as a lockstep start sends them, are all in the bag: nothing missed."""
    bag = tmp_path / "bag"
    leader = _Leader()
    rec = _recorder(bag, domain.env)
    try:
        st = leader.recorder_says(lambda v: v.get("readers") == "true")
        assert st["ready"] == "false" and st["unproven"] == "/leader", st
        leader.spin(1.0)  # still so: silence proves nothing, however long
        assert [v["ready"] for v in leader.recorder[-2:]] == ["false", "false"], leader.recorder[-2:]
        leader.speak = True
        st = leader.recorder_says(lambda v: v["ready"] == "true")
        assert st["unproven"] == "" and st["missed"] == "0", st
        leader.commands(range(50))  # at once
        leader.recorder_says(lambda v: int(v["messages"]) >= 52)  # the scenario, the commands, a status or more
    finally:
        rc, err = _stop(rec)
        leader.close()
    assert rc == 0, err
    steps, custom = _commands_in(bag)
    assert steps == list(range(50))
    assert custom[MISSED_KEY] == "0" and MISSED_TOPICS_KEY not in custom, custom


def test_the_recorder_counts_the_commands_a_writer_sent_before_it_was_there(domain: Any, tmp_path: Path) -> None:
    """Five commands before the recorder exists are lost to it (a volatile writer keeps nothing for later readers):
    its writer numbered them, so the first recorded one (number 6) proves them missed; /diagnostics, the close
    line and metadata.yaml say so."""
    bag = tmp_path / "bag"
    leader = _Leader()
    leader.speak = True
    leader.commands(range(5))
    rec = _recorder(bag, domain.env)
    try:
        leader.recorder_says(lambda v: v["ready"] == "true")
        leader.commands(range(5, 15))
        st = leader.recorder_says(lambda v: v["missed"] != "0")
        assert st["missed"] == "5" and st["missed_topics"] == "/leader/cmd_accel=5", st
    finally:
        rc, err = _stop(rec)
        leader.close()
    assert rc == 0, err
    steps, custom = _commands_in(bag)
    assert steps == list(range(5, 15))
    assert custom[MISSED_KEY] == "5" and custom[MISSED_TOPICS_KEY] == "/leader/cmd_accel=5", custom
    assert "missed 5 messages" in err and "/leader/cmd_accel=5" in err, err
