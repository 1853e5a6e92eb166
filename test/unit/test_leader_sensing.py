"""The leader's sensor inputs (leader.safety_filter, ros.leader_sensing): a malformed or implausible nav or polar is
refused, counted per input and reason, and logged as it comes in one line (at most one per input and 5 s), as a
follower's own inputs are. One LeaderNode in a domain of its own; the callbacks are fed raw bytes directly."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from nmpc_formation.ros import convert
from support.nodes import ros_node
from support.paths import ROOT

SCENARIO = ROOT / "config" / "scenarios" / "failed_follower_leader.yaml"


@pytest.fixture()
def leader(monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    from nmpc_formation.ros.leader_node import LeaderNode

    yield from ros_node(monkeypatch, "leader", LeaderNode, scenario=SCENARIO)


def test_the_leaders_bad_sensor_inputs_are_refused_counted_and_logged_as_they_come(leader: Any) -> None:
    lines: list[str] = []
    leader.log.warning = lines.append  # (NodeLog's warning: the line as the node would log it)
    sensing = leader.sensing
    assert sensing is not None
    sensing.at_clock(0)
    sensing._on_nav(b"\x00\x01 not a message")
    assert leader.refusals.by_input == {"nav:leader": {"malformed": 1}}
    assert len(lines) == 1 and lines[0].startswith("rejected nav (1 refusals so far): ") and "\n" not in lines[0]
    sensing._on_nav(b"\x00\x01 again")  # counted, not logged again within 5 s
    assert leader.refusals.by_input["nav:leader"]["malformed"] == 2 and len(lines) == 1
    # a polar whose one row is a range no sensor gives: the message counts once, its row is not used
    polar = np.array([[-5.0, 0.3, 0.0, 0.0]])
    sensing._on_polar(bytes(serialize_message(convert.polar_to_msg(1, 0.1, ["F1"], polar))))
    assert leader.refusals.by_input["polar:leader"] == {"implausible rows": 1}
    assert len(lines) == 2 and lines[1].startswith("rejected polar (3 refusals so far): polar of step 1: F1/")
    assert "1 of 1 rows refused, the others used" in lines[1]
    rows, valid, clean = sensing.inbox.polar[1]  # kept as not measured, the step not clean
    assert math.isnan(rows[0, 0]) and not valid[0] and not clean
