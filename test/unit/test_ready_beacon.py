"""ros.ready_beacon: an observer says ready only once it heard every node it watches; the launcher puts its monitor
and every --wait-for node in the simulator's wait set (no DDS: a stand-in node collects what is published)."""

from __future__ import annotations

import argparse
from typing import Any

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch.args import parse_args
from nmpc_formation.launch.run import _monitor_watch, _waited_observers
from nmpc_formation.ros import ready_beacon
from nmpc_formation.ros.ready_beacon import ReadyBeacon
from support.paths import ROOT

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"


class _Node:
    def __init__(self, name: str) -> None:
        self.name, self.sent = name, []

    def get_fully_qualified_name(self) -> str:
        return self.name

    def create_publisher(self, *_: Any) -> Any:
        node = self

        class _Pub:
            def publish(self, msg: Any) -> None:
                node.sent.append({kv.key: kv.value for kv in msg.status[0].values} | {"name": msg.status[0].name})
        return _Pub()


def _due(b: ReadyBeacon) -> None:
    b.last -= ready_beacon.BEACON_PERIOD_S  # the period is over


def test_ready_only_once_every_watched_node_was_heard_and_the_extra_condition_holds() -> None:
    node, clock = _Node("/watcher"), {"matched": False}
    b = ReadyBeacon(node, ("/leader", "/F1/follower", "/watcher"), lambda: clock["matched"])
    b.tick()
    assert node.sent == [{"ready": "false", "not_heard": "/F1/follower,/leader", "name": "/watcher"}]
    b.tick()  # within its period: nothing more
    assert len(node.sent) == 1
    for name in ("/leader", "/watcher", "/someone_else"):
        b.heard(name)
    _due(b)
    b.tick()
    assert node.sent[-1]["ready"] == "false" and node.sent[-1]["not_heard"] == "/F1/follower"
    b.heard("/F1/follower")
    _due(b)
    b.tick()
    assert node.sent[-1] == {"ready": "false", "not_heard": "", "name": "/watcher"}  # its /clock is not matched
    clock["matched"] = True
    _due(b)
    b.tick()
    assert node.sent[-1] == {"ready": "true", "not_heard": "", "name": "/watcher"} and b.ready


def test_the_simulator_waits_for_the_monitor_the_recorder_and_every_wait_for_node() -> None:
    args = parse_args(["--wait-for", "/my_logger", "--wait-for", "/team2/logger"])
    assert _waited_observers(args, recording=False) == ("/run_formation", "/my_logger", "/team2/logger")
    team = argparse.Namespace(namespace="/team2", wait_for=[])
    assert _waited_observers(team, recording=True) == ("/recorder", "/team2/run_formation")
    assert _monitor_watch(load_scenario(PAPER), "/team2") == (
        "/team2/leader", "/team2/sensor_emulator", "/team2/F1/follower", "/team2/F2/follower", "/team2/simulator")


@pytest.mark.parametrize("bad", ["my_logger", "/", "/2nd", "/a b", "/a//b"])
def test_a_bad_wait_for_name_is_one_line_and_exit_2(bad: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        parse_args(["--wait-for", bad])
    assert exc.value.code == 2
    assert f"--wait-for {bad!r}: must be a node's full name such as /my_logger" in capsys.readouterr().err
