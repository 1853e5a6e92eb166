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

Realtime (``defer_to``): a message is kept raw as it comes and decoded when the process's members are done with the
step (``ros.slack``), or before a member's step that needs it (``deliver_arrived``): decoding is off the path of the
members still to answer, and a member still gets every intent that came before its step.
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
        self._defer: Callable[[Callable[[], None]], None] | None = None
        self._arrived: deque[tuple[_Topic, bytes]] = deque()  # (deferred) raw, not yet decoded, oldest first

    def defer_to(self, defer: Callable[[Callable[[], None]], None]) -> None:
        """Keep each message raw as it comes and have ``defer`` (``Slack.defer``) call ``deliver_arrived`` later."""
        self._defer = defer

    def deliver_arrived(self) -> None:
        """Decode and hand out every message kept raw, oldest first (a member's callback may call this again)."""
        while self._arrived:
            t, data = self._arrived.popleft()
            self._deliver(t, data)

    def listen(self, node: Node, topic: str, sender: str, check: IntentCheck, deliver: Deliver) -> Any:
        """``deliver`` gets every intent on ``topic`` from now on (and the kept ones at the next ``flush()``);
        returns the topic's subscription (shared: for its publisher count)."""
        t = self.topics.get(topic)
        if t is None:
            t = self.topics[topic] = _Topic(sender, node)
            t.sub = node.create_subscription(MultiDOFJointTrajectory, topic, lambda data: self._on_data(t, data),
                                             qos.INTENT_READER, raw=True)
        else:  # (the ones still kept raw it gets as they are decoded)
            raw = {id(data) for tt, data in self._arrived if tt is t}
            self._pending.extend((deliver, check, sender, data) for data in t.history if id(data) not in raw)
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
        if self._defer is not None:
            self._arrived.append((t, data))
            if len(self._arrived) == 1:  # one deferred delivery for all that come before it is done (maybe at once)
                self._defer(self.deliver_arrived)
            return
        self._deliver(t, data)

    def _deliver(self, t: _Topic, data: bytes) -> None:
        decoded: dict[IntentCheck, Decoded] = {}
        for deliver, check in list(t.listeners.items()):
            d = decoded.get(check)
            if d is None:
                d = decoded[check] = check.decode(data, t.sender)
                self.decodes += 1
            self.deliveries += 1
            deliver(t.sender, d)
