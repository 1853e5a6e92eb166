"""A subscription read by hand, with each message's MessageInfo, for a node spun by rclpy's EventsExecutor.

That executor cannot call a callback that takes the MessageInfo (ros.run.spin_events), yet a /clock reader must
tell writers apart by their publication sequence numbers (core StepClock, issue 10). So the reader lives on a
second node of the same process that no executor spins, and its owner takes what arrived (``take``) whenever
anything that depends on it happens; a MessageInfo-free subscription to the same topic on the spun node is the
doorbell that says when something arrived.
"""

from __future__ import annotations

from typing import Any

import rclpy
from rclpy.node import Node

__all__ = ["PolledReader"]


class PolledReader:
    """Messages of ``topic`` with their MessageInfo, taken by hand (``take``), oldest first."""

    def __init__(self, owner: Node, name: str, msg_type: Any, topic: str, qos_profile: Any) -> None:
        self.node = rclpy.create_node(name, namespace=owner.get_namespace(), context=owner.context,
                                      use_global_arguments=False, start_parameter_services=False)
        self.sub = self.node.create_subscription(msg_type, topic, self._never, qos_profile)

    @staticmethod
    def _never(msg: Any, info: Any) -> None:  # (no executor spins this node)
        pass

    def take(self) -> list[tuple[Any, dict[str, Any]]]:
        """Every (message, MessageInfo dict) that arrived since the last call."""
        out: list[tuple[Any, dict[str, Any]]] = []
        with self.sub.handle:
            while True:
                got = self.sub.handle.take_message(self.sub.msg_type, self.sub.raw)
                if got is None:
                    return out
                out.append(got)

    def publisher_count(self) -> int:
        return self.sub.get_publisher_count()

    def destroy(self) -> None:
        self.node.destroy_node()
