"""Work of a step that can wait while the process's followers answer it: the deadline path first (realtime).

A group's members (``ros.follower_group``) solve one after another in one thread, so whatever a member does between
its command and the next member's sensors adds to the latency of every member behind it. Two things of a step are
not needed before the next step, dt later: a member's own intent (the others fly it from step k + 1) and the
decoding of the intents that came in (``IntentHub`` keeps them raw; a member's next step decodes what is left first).
While the group is busy - some member has flown the step /clock announced and some has not - they wait, until the
last member has answered or at most ``MAX_WAIT_S``; otherwise (before the step's sensors come, after the last
answer) they are done at once. A follower alone in its process has no slack: it is never busy, and it keeps the
order it flew before, intent then command (BENCHMARKS.md, "The deadline path first").

Realtime only: in lockstep the simulator waits for every command and the followers for every intent, so nothing is
gained and the order of the messages is the flight's.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from rclpy.node import Node

from .common import wall

__all__ = ["Slack", "MAX_WAIT_S"]

MAX_WAIT_S = 0.05
"""The longest a piece of work waits for the members [s wall]: a member whose sensors do not come holds it no longer."""


class Slack:
    """The process's deferred work (``work``, oldest first) and its members' 'not yet answered' predicates."""

    def __init__(self) -> None:
        self.dues: list[Callable[[], bool]] = []
        self.work: deque[Callable[[], None]] = deque()
        self.since = 0.0  # wall time the oldest waiting work was deferred
        self.timer: Any = None
        self.runs = 0  # times the waiting work was done once the group was no longer busy
        self.forced = 0  # times it was done because it had waited MAX_WAIT_S
        self._flushing = False

    def join(self, node: Node, due: Callable[[], bool]) -> None:
        """A member whose ``due()`` says it has not yet flown the step /clock announced."""
        if self.timer is None:  # the deadline for waiting work, armed only while there is some
            self.timer = node.create_timer(MAX_WAIT_S, self._on_timer)
            self.timer.cancel()
        self.dues.append(due)

    def defer(self, work: Callable[[], None]) -> None:
        """Do ``work`` now if the group is not busy and nothing waits; else once it is not (``run``), at the latest
        MAX_WAIT_S from now."""
        if not self.work and not self._flushing and not self._busy():
            work()
            return
        if not self.work:
            self.since = wall()
            if self.timer is not None:
                self.timer.reset()
        self.work.append(work)

    def run(self) -> None:
        """After a member's step: the waiting work, if the group is no longer busy (or it has waited enough)."""
        if not self.work:
            return
        if not self._busy():
            self.runs += 1
            self.flush()
        elif wall() - self.since >= MAX_WAIT_S:
            self.forced += 1
            self.flush()

    def flush(self) -> None:
        """Do all the waiting work now, oldest first (work deferred meanwhile included)."""
        if self.timer is not None:
            self.timer.cancel()
        self._flushing = True
        try:
            while self.work:
                self.work.popleft()()
        finally:
            self._flushing = False

    def drop(self) -> None:
        """Forget the waiting work (shutdown: its publishers are being destroyed)."""
        self.work.clear()

    def _busy(self) -> bool:
        """Some member has answered the step /clock announced and some has not."""
        due = [d() for d in self.dues]
        return any(due) and not all(due)

    def _on_timer(self) -> None:
        if not self.work:
            if self.timer is not None:
                self.timer.cancel()
            return
        self.run()
