"""Subscriptions read by hand, with each message's MessageInfo, for a node spun by rclpy's EventsExecutor.

That executor cannot call a callback that takes the MessageInfo (ros.run.spin_events), yet the /clock and truth
readers must tell writers apart by their publication sequence numbers (core StepClock, issue 10). So these readers
live on a second node of the same process that no executor spins (``PolledNode``), and their owner takes what
arrived (``PolledReader.take``) whenever anything that depends on it happens; a MessageInfo-free subscription to the
same topic on the spun node is the doorbell that says when something arrived.

The two are separate DDS readers: a bell can ring before its message is in the polled reader (the process's
receive thread hands a sample to one reader, then to the other). Taken then, the step waited for the next bell
or the owner's timer: more than 50 ms (up to 71 ms) on 19 of 600 steps of a 16-follower realtime run, every
one of its slow steps.
So a reader counts the bells (``ring``) against what it took, and a take after a bell waits, at most
``BELL_WAIT_S``, for a message the bell announced and the reader does not have yet.
"""

from __future__ import annotations

import time
from typing import Any

import rclpy
from rclpy.node import Node

__all__ = ["PolledNode", "PolledReader", "BELL_WAIT_S", "bell_counts"]

BELL_WAIT_S = 0.005
"""The longest a take after a bell waits for the message it announced [s] (then the bell is written off)."""

_POLL_S = 50e-6


class PolledReader:
    """One topic's messages with their MessageInfo, taken by hand (``take``), oldest first; its doorbell's count.

    ``waits``: takes that waited for a rung message, ``wait_max_s`` the longest of them, ``written_off``: bells whose
    message did not come within BELL_WAIT_S (a reader's queue overflowed in a flood, say)."""

    def __init__(self, sub: Any) -> None:
        self.sub = sub
        self.rung = 0
        self.taken = 0
        self.waits = 0
        self.wait_max_s = 0.0
        self.written_off = 0

    def ring(self) -> None:
        """The doorbell rang: one more message is on its way to this reader (or was taken already, before its bell:
        ``taken`` ahead of ``rung``; a bell its queue dropped in a flood leaves it ahead for good, and the reader
        waits for no bell again: the owner's timer takes what comes, as before)."""
        self.rung += 1

    def take(self) -> list[tuple[Any, dict[str, Any]]]:
        """Every (message, MessageInfo dict) that arrived since the last call; if fewer than the bells announced
        have come so far, waits for them (at most BELL_WAIT_S)."""
        out = self._take_all()
        if self.taken < self.rung:
            t0 = time.perf_counter()
            self.waits += 1
            while self.taken < self.rung and time.perf_counter() - t0 < BELL_WAIT_S:
                time.sleep(_POLL_S)
                out += self._take_all()
            self.wait_max_s = max(self.wait_max_s, time.perf_counter() - t0)
            if self.taken < self.rung:
                self.written_off += self.rung - self.taken
                self.rung = self.taken
        return out

    def _take_all(self) -> list[tuple[Any, dict[str, Any]]]:
        out: list[tuple[Any, dict[str, Any]]] = []
        with self.sub.handle:
            while True:
                got = self.sub.handle.take_message(self.sub.msg_type, self.sub.raw)
                if got is None:
                    self.taken += len(out)
                    return out
                out.append(got)

    def publisher_count(self) -> int:
        return int(self.sub.get_publisher_count())


def bell_counts(readers: list[PolledReader]) -> dict[str, float]:
    """For a report: takes that waited for a rung message, the longest wait [ms], bells written off."""
    return {"bell_waits": sum(r.waits for r in readers),
            "bell_wait_max_ms": round(max((r.wait_max_s for r in readers), default=0.0) * 1e3, 3),
            "bells_written_off": sum(r.written_off for r in readers)}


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
