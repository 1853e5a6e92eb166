"""Subscriptions read by hand, with each message's MessageInfo, for a node spun by rclpy's EventsExecutor.

That executor cannot call a callback that takes the MessageInfo (ros.run.spin_events), yet the /clock and truth
readers must tell writers apart by their publication sequence numbers (core StepClock, issue 10). So these readers
live on a second node of the same process that no executor spins (``PolledNode``), and their owner takes what
arrived (``PolledReader.take``) whenever anything that depends on it happens; a MessageInfo-free subscription to the
same topic on the spun node is the doorbell that says when something arrived.
"""

from __future__ import annotations

from typing import Any

import rclpy
from rclpy.node import Node

__all__ = ["PolledNode", "PolledReader"]


class PolledReader:
    """One topic's messages with their MessageInfo, taken by hand (``take``), oldest first."""

    def __init__(self, sub: Any) -> None:
        self.sub = sub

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
        return int(self.sub.get_publisher_count())


class PolledNode:
    """The unspun node (``<owner's namespace>/<name>``) that holds an owner's polled readers."""

    def __init__(self, owner: Node, name: str) -> None:
        self.node = rclpy.create_node(name, namespace=owner.get_namespace(), context=owner.context,
                                      use_global_arguments=False, start_parameter_services=False)

    def reader(self, msg_type: Any, topic: str, qos_profile: Any, raw: bool = False) -> PolledReader:
        return PolledReader(self.node.create_subscription(msg_type, topic, _never, qos_profile, raw=raw))

    def destroy(self) -> None:
        self.node.destroy_node()


def _never(msg: Any, info: Any) -> None:  # (no executor spins a PolledNode)
    pass
