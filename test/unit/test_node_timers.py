"""Every node's timers at shutdown (issue 25): "[FATAL] Exception in 'timers' callback" in a follower log at the end
of 2 of 32 flights, and the same path in the leader, simulator and sensor emulator. A timer the executor runs after
SIGINT shut the context down published on it (RCLError: the EventsExecutor logs that as FATAL, rclpy.spin leaves
with it). Each node's timer callbacks do nothing on a shut-down context; while rclpy runs, an error still raises.
One node per test."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
import rclpy

from support.nodes import ros_node


@pytest.fixture()
def leader(monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    from nmpc_formation.ros.leader_node import LeaderNode

    yield from ros_node(monkeypatch, "leader", LeaderNode)


@pytest.fixture()
def simulator(monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    from nmpc_formation.ros.simulator_node import SimulatorNode

    yield from ros_node(monkeypatch, "simulator", SimulatorNode, "timing:=realtime")


@pytest.fixture()
def emulator(monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    from nmpc_formation.ros.sensor_emulator_node import SensorEmulatorNode

    yield from ros_node(monkeypatch, "sensor_emulator", SensorEmulatorNode, "executor:=events")


@pytest.fixture()
def follower(monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    from nmpc_formation.ros.follower_node import FollowerNode

    yield from ros_node(monkeypatch, "follower", FollowerNode, "name:=F1")


def test_a_follower_timer_that_fires_after_the_context_is_shut_down_does_nothing_and_raises_nothing(
        follower: Any) -> None:
    follower._on_poll()  # before the first step: publishes its status
    rclpy.shutdown()  # what SIGINT does; the executor may still run a timer that was ready
    follower._on_poll()
    follower._on_watchdog()


def test_while_rclpy_runs_an_error_in_a_follower_timer_still_raises(follower: Any,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(k: int) -> None:
        raise ValueError("a bug")

    monkeypatch.setattr(follower, "_publish_diag", broken)
    with pytest.raises(ValueError, match="a bug"):
        follower._on_poll()


def test_leader_timer_after_shutdown_does_nothing(leader: Any) -> None:
    leader.diag_timer.callback()
    rclpy.shutdown()
    leader.diag_timer.callback()  # before: RCLError (publisher's context is invalid)


def test_simulator_timers_after_shutdown_do_nothing(simulator: Any) -> None:
    simulator.poll.callback()  # waiting: publishes its status
    simulator.phase = "running"  # as in a realtime flight: the step timer publishes /clock and the truth
    simulator._advance_realtime()  # (the callback of rt_timer, made when the flight starts)
    rclpy.shutdown()
    simulator.poll.callback()
    simulator._advance_realtime()
    simulator._on_pace()


def test_sensor_emulator_timer_after_shutdown_does_nothing(emulator: Any) -> None:
    emulator.timer.callback()
    rclpy.shutdown()
    emulator.timer.callback()


@pytest.mark.parametrize("which", ["leader", "simulator", "emulator"])
def test_while_rclpy_runs_an_error_in_a_timer_still_raises(which: str, request: pytest.FixtureRequest,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    node = request.getfixturevalue(which)

    def broken(*_a: Any) -> None:
        raise ValueError("a bug")

    monkeypatch.setattr(node, "_publish_diag", broken)
    with pytest.raises(ValueError, match="a bug"):
        timer = {"leader": "diag_timer", "simulator": "poll", "emulator": "timer"}[which]
        getattr(node, timer).callback()
