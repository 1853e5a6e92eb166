"""The follower's timers at shutdown (issue 25): "[FATAL] Exception in 'timers' callback" in a follower log at the end
of 2 of 32 flights: a timer that ran after SIGINT shut the context down published on it (RCLError), and the
EventsExecutor logs what a timer raises as FATAL. One FollowerNode in this process, no other node."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy

from nmpc_formation.launch.domain import reserve_domain
from support.paths import PAPER, ROOT


@pytest.fixture()
def follower(monkeypatch: pytest.MonkeyPatch) -> Iterator[object]:
    dom, lock = reserve_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(dom))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from nmpc_formation.ros.follower_node import FollowerNode

    rclpy.init(args=["--ros-args", "--params-file", str(ROOT / "config" / "ros" / "follower.yaml"), "-p", "name:=F1",
                     "-p", f"scenario:={PAPER}"])
    node = FollowerNode()
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        lock.close()


def test_a_timer_that_fires_after_the_context_is_shut_down_does_nothing_and_raises_nothing(follower) -> None:  # type: ignore[no-untyped-def]
    follower._on_poll()  # before the first step: publishes its status
    rclpy.shutdown()  # what SIGINT does; the executor may still run a timer that was ready
    follower._on_poll()
    follower._on_watchdog()


def test_while_rclpy_runs_an_error_in_a_timer_still_raises(follower, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    def broken(k: int) -> None:
        raise ValueError("a bug")

    monkeypatch.setattr(follower, "_publish_diag", broken)
    with pytest.raises(ValueError, match="a bug"):
        follower._on_poll()
