"""One /clock reader for all the followers of a process (EventsExecutor): one doorbell, one polled reader.

Each follower read /clock by hand (``ros.polled_reader``: the StepClock needs the MessageInfo) behind a doorbell
subscription of its own: two DDS readers a follower, so each /clock went to 32 readers with 16 followers, and
every one of them woke up and took it at the very moment the sensor emulator needed the cores for the step's
sensors. A process's followers (``ros.follower_group``) now share one: the first member that joins creates it,
every /clock message is handed to each member in the order they joined, and the last member to leave destroys it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from . import qos
from .polled_reader import PolledNode, PolledReader

__all__ = ["ClockShare"]

OnClock = Callable[[Any, Any], None]
"""A member's /clock callback: (the serialized Clock, bytes; MessageInfo dict)."""


class ClockShare:
    """The process's /clock doorbell (``bell``) and polled reader (``reader``), and the members they serve."""

    def __init__(self) -> None:
        self.members: list[OnClock] = []
        self.topic = ""
        self.polled: PolledNode | None = None
        self.reader: PolledReader | None = None
        self.bell: Any = None
        self._draining = False

    def join(self, node: Node, topic: str, on_clock: OnClock) -> Any:
        """``on_clock`` gets every /clock message of ``topic`` from now on; returns the doorbell subscription."""
        if self.polled is None:
            self.topic = topic
            self.polled = PolledNode(node, "follower_clock")
            self.reader = self.polled.reader(Clock, topic, qos.CLOCK_READER, raw=True)  # members decode
            self.bell = node.create_subscription(Clock, topic, self._on_bell, qos.CLOCK_READER, raw=True)
        elif topic != self.topic:
            msg = f"/clock topic {topic!r}: this process's followers read {self.topic!r}"
            raise ValueError(msg)
        self.members.append(on_clock)
        return self.bell

    def leave(self, on_clock: OnClock) -> None:
        """``on_clock`` gets no more /clock; the last member to leave destroys the reader."""
        if on_clock in self.members:
            self.members.remove(on_clock)
        if not self.members and self.polled is not None:
            self.polled.destroy()
            self.polled = self.reader = None

    def _on_bell(self, _data: bytes) -> None:
        if self.reader is not None:
            self.reader.ring()  # (the take waits for it if the reader does not have it yet: ros.polled_reader)
        self.drain()

    def drain(self) -> None:
        """Take the /clock messages that arrived and hand each to every member, oldest first. A member's callback that
        drains again (its step publishes, another member's input comes in) returns at once: the loop here goes on
        until the reader is empty, so no member sees a later /clock before an earlier one."""
        if self._draining or self.reader is None:
            return
        self._draining = True
        try:
            while msgs := self.reader.take():
                for msg, info in msgs:
                    for member in list(self.members):
                        member(msg, info)
        finally:
            self._draining = False
