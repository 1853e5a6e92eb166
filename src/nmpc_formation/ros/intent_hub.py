"""One intent reader per topic for all the followers of a process, each message decoded once.

A process that flies several followers (``ros.follower_group``) used to give each member its own reader of every
intent it listens to: the leader's intent, read by all 8 members of a group, was taken from DDS and decoded 8 times
a step, and its writer sent it to 16 readers instead of 2 (py-spy, 16 followers 8 a process: a third of a group's
busy time in decoding intents). The hub keeps one raw reader per topic, created by the first member that listens
and destroyed when the last one stops, decodes each message once per check (dt, acceleration limit, horizon: the
same for every member of a scenario), and hands the result to every member listening, in the order they began.

A member that begins to listen to a topic the process already reads gets the messages the hub kept of it (the
last ``HISTORY``, as a new TRANSIENT_LOCAL reader gets the writer's history), at the next ``flush()``: the
follower calls it after its step, so that no intent arrives in the middle of one.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.errors import MeasurementError
from ..core.follower import Intent
from ..interfaces.qos import INTENT as _INTENT_SPEC
from . import convert, qos

__all__ = ["IntentHub", "IntentCheck", "Decoded", "Deliver", "HISTORY"]

HISTORY = _INTENT_SPEC.depth
"""Messages kept per topic for a member that begins to listen later: the intent writers' history depth."""

Decoded = tuple[int, Intent] | MeasurementError
"""An intent as a member gets it: (step, Intent), or why it was refused."""

Deliver = Callable[[str, Decoded], None]
"""A member's callback: (sender, decoded)."""


@dataclass(frozen=True)
class IntentCheck:
    """What an intent is decoded and checked against (``intent_cdr.intent_from_cdr``)."""

    dt: float
    """The step [s]."""
    accel_limit: float
    """The largest |a| a point may have [m/s^2]."""
    horizon: int
    """The points an intent must have."""

    def decode(self, data: bytes, sender: str) -> Decoded:
        """(step, Intent) with its accelerations read-only (every member of the process gets this one), or why not."""
        try:
            k, intent = convert.intent_from_cdr(data, sender, self.dt, self.accel_limit, self.horizon)
        except MeasurementError as exc:
            return exc
        intent.accel.flags.writeable = False
        return k, intent


@dataclass
class _Topic:
    sender: str
    owner: Node
    sub: Any = None
    listeners: dict[Deliver, IntentCheck] = field(default_factory=dict)
    history: deque[bytes] = field(default_factory=lambda: deque(maxlen=HISTORY))


class IntentHub:
    """The process's intent readers (``topics``: topic name -> reader and its listeners)."""

    def __init__(self) -> None:
        self.topics: dict[str, _Topic] = {}
        self._pending: list[tuple[Deliver, IntentCheck, str, bytes]] = []
        self.decodes = 0  # messages decoded (once per message and check)
        self.deliveries = 0  # decoded messages handed to members
        self.replayed: dict[Deliver, int] = {}  # kept messages handed to a member that began to listen later

    def listen(self, node: Node, topic: str, sender: str, check: IntentCheck, deliver: Deliver) -> Any:
        """``deliver`` gets every intent on ``topic`` from now on (and the kept ones at the next ``flush()``);
        returns the topic's subscription (shared: for its publisher count)."""
        t = self.topics.get(topic)
        if t is None:
            t = self.topics[topic] = _Topic(sender, node)
            t.sub = node.create_subscription(MultiDOFJointTrajectory, topic, lambda data: self._on_data(t, data),
                                             qos.INTENT_READER, raw=True)
        else:
            self._pending.extend((deliver, check, sender, data) for data in t.history)
        t.listeners[deliver] = check
        return t.sub

    def stop(self, topic: str, deliver: Deliver) -> None:
        """``deliver`` gets no more intents of ``topic``; the last member to stop destroys its reader."""
        t = self.topics[topic]
        t.listeners.pop(deliver, None)
        self._pending = [p for p in self._pending if not (p[0] is deliver and p[2] == t.sender)]
        if not t.listeners:
            t.owner.destroy_subscription(t.sub)
            del self.topics[topic]

    def flush(self) -> None:
        """Hand the members that began to listen to a topic already read the messages kept of it."""
        pending, self._pending = self._pending, []
        for deliver, check, sender, data in pending:
            self.decodes += 1
            self.deliveries += 1
            self.replayed[deliver] = self.replayed.get(deliver, 0) + 1
            deliver(sender, check.decode(data, sender))

    def _on_data(self, t: _Topic, data: bytes) -> None:
        t.history.append(data)
        decoded: dict[IntentCheck, Decoded] = {}
        for deliver, check in list(t.listeners.items()):
            d = decoded.get(check)
            if d is None:
                d = decoded[check] = check.decode(data, t.sender)
                self.decodes += 1
            self.deliveries += 1
            deliver(t.sender, d)
