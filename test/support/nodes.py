"""One ROS node in a test's own process: a DDS domain of its own, rclpy initialised with the node's shipped
parameter file, the scenario and further ``name:=value`` parameters, and torn down after."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy

from nmpc_formation.launch.domain import reserve_domain
from support.paths import PAPER, ROOT

__all__ = ["ros_node"]


def ros_node(monkeypatch: pytest.MonkeyPatch, name: str, make: Callable[[], Any], *params: str,
             scenario: Path = PAPER) -> Iterator[Any]:
    """Yield ``make()`` built with config/ros/<name>.yaml, ``scenario`` and ``params``; destroyed and rclpy shut down
    after (a generator for a fixture: ``yield from ros_node(...)``)."""
    dom, lock = reserve_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(dom))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    args = ["--ros-args", "--params-file", str(ROOT / "config" / "ros" / f"{name}.yaml"), "-p", f"scenario:={scenario}"]
    for p in params:
        args += ["-p", p]
    rclpy.init(args=args)
    node = make()
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        lock.close()
