"""Which step a stream of step stamps (/clock, a vehicle's truth) has reached: the rule every node believes.

The simulator writes each of these topics with one writer and exactly one message per step, so
for the messages of that writer the step can never advance faster than the writer's publication
sequence number (DDS numbers every sample a writer sends, 1, 2, 3, ...; rclpy hands the number to a
callback that takes a second argument, ``MessageInfo['publication_sequence_number']``). A
``StepClock`` believes the first message it gets (that writer becomes *the source*), then a message
only if

* its step is later than the step believed (a step back or a repeat is refused), and
* its sequence number is later than the source's last one and has advanced at least as much as
  the step has (``1 <= k - k_last <= seq - seq_last``): a message of the source, or of the source
  after the reader lost some of its messages (both then jump by the same amount).

Every other writer (a forger) starts its own count at 1, so while it has written fewer messages than
the source it is refused, whatever step it claims, and a forged jump can never be "confirmed" by two
forged messages. What this cannot stop: a writer that first writes more messages than the source has
(they reach us and are refused and counted, or are written before it matches us and are not seen at
all) and then claims a step no further ahead than its lead; it then becomes the source and the true
one is refused from then on. Only authentication (DDS Security) stops that (docs/security.md).

Without sequence numbers (``seq`` None: an rmw that does not give them) the old, weaker rule holds: a
jump of more than one step is believed only when the next message continues it by one step.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import MeasurementError

__all__ = ["StepClock", "ClockStats"]


@dataclass
class ClockStats:
    """What a StepClock did with the messages it was offered."""

    accepted: int = 0
    refused_back: int = 0
    """A step before or equal to the one believed."""
    refused_source: int = 0
    """Not from the source: a sequence number that does not continue the source's, or a step that advances
    faster than the source's sequence numbers."""
    refused_jump: int = 0
    """Without sequence numbers: a jump not (yet) continued by the next message."""

    @property
    def refused(self) -> int:
        return self.refused_back + self.refused_source + self.refused_jump


class StepClock:
    """The step a stamped stream has reached, believing only the writer that has been publishing it.

    ``offer(k, seq)`` raises ``MeasurementError`` (a sentence naming the topic, the step and why) for a
    message it does not believe and changes nothing then; otherwise ``k`` becomes the step believed.
    """

    def __init__(self, topic: str) -> None:
        self.topic = topic
        """Name used in the refusals (``/clock``, ``truth of F1``)."""
        self.k = -1
        """Step believed; -1 before the first message."""
        self.seq: int | None = None
        """Publication sequence number of the last message believed (None: not known)."""
        self.stats = ClockStats()
        self._candidate: int | None = None  # without sequence numbers: the step of an unconfirmed jump

    def offer(self, k: int, seq: int | None = None) -> None:
        """Believe step ``k`` of a message with publication sequence number ``seq``, or raise MeasurementError."""
        if self.k < 0:
            self._accept(k, seq)
            return
        if k <= self.k:
            self.stats.refused_back += 1
            how = "repeats" if k == self.k else "went back from"
            msg = f"{self.topic} {how} step {self.k}" + ("" if k == self.k else f" to {k}")
            raise MeasurementError(msg)
        if seq is not None and self.seq is not None:
            if seq <= self.seq:
                self.stats.refused_source += 1
                msg = (f"{self.topic} of step {k}: publication sequence number {seq} does not continue the "
                       f"source's ({self.seq}, step {self.k}): another writer")
                raise MeasurementError(msg)
            if k - self.k > seq - self.seq:
                self.stats.refused_source += 1
                msg = (f"{self.topic} of step {k}: {k - self.k} steps ahead of step {self.k} in {seq - self.seq} "
                       f"message(s) of the writer; the source sends one per step: another writer")
                raise MeasurementError(msg)
            self._accept(k, seq)
            return
        if k > self.k + 1:  # no sequence numbers: a jump must be continued by the very next message
            confirmed = self._candidate is not None and k == self._candidate + 1
            self._candidate = None if confirmed else k
            if not confirmed:
                self.stats.refused_jump += 1
                msg = f"{self.topic} jumped ahead from step {self.k} to {k} (believed once the next message continues it)"
                raise MeasurementError(msg)
        self._accept(k, seq)

    def _accept(self, k: int, seq: int | None) -> None:
        self.k = k
        self.seq = seq
        self._candidate = None
        self.stats.accepted += 1

