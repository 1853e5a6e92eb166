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
forged messages. Since the 1 kHz flood of issue 10 item 4 the advance must also look like one writer's:
the sequence number advanced exactly as much as the step (the source's next message, or after lost ones),
or, for the next step only, by at most ``MAX_PER_STEP`` (the source's own writer with a few extra messages:
the fault harness). A flood writer that has out-counted the source (1000 messages a second do within a
second) used to be believed at once for the next step, became the source, and the true /clock was refused
for good (the leader and the followers stopped commanding for the rest of the run); its sequence numbers now
run away from any step it claims. And should a writer still have taken over (the window for the next
step), the true one comes back at its next step: a message whose sequence number minus step equals that of a
FORMER source (one writer, one message per step, keeps that offset) and whose step is later than the one
believed is believed at once (counted in ``ClockStats.recovered``). Only a former source: a forger's burst of
one message per step (500 future truths in a millisecond) keeps an offset too, but its own. What this cannot stop: a writer that first writes more messages
than the source has and then claims the step exactly its lead ahead (and goes on one message per step),
or the next step within MAX_PER_STEP of the source's number; it then becomes the source and the true one
is refused while the forger keeps writing. Only authentication (DDS Security) stops that (docs/security.md).

Without sequence numbers (``seq`` None: an rmw that does not give them) the old, weaker rule holds: a
jump of more than one step is believed only when the next message continues it by one step.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import MeasurementError

__all__ = ["StepClock", "ClockStats", "MAX_PER_STEP"]

MAX_PER_STEP = 8
"""For the next step, the source's sequence number may have advanced by up to this many (its writer also wrote
a few other messages: the fault harness writes 2-3 per step); any further advance must equal the step's."""
_FORMER = 4
"""Offsets (sequence number minus step) of former sources kept."""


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
    recovered: int = 0
    """Times a former source's message was believed again after another writer had taken over."""

    @property
    def refused(self) -> int:
        return self.refused_back + self.refused_source + self.refused_jump


class _Recovered(Exception):  # noqa: N818 - control flow inside offer(): the message was believed after all
    pass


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
        self._former: list[int] = []  # seq - k of the sources believed before the current one (newest last)

    def offer(self, k: int, seq: int | None = None) -> None:
        """Believe step ``k`` of a message with publication sequence number ``seq``, or raise MeasurementError."""
        try:
            self._offer(k, seq)
        except _Recovered:
            return

    def _offer(self, k: int, seq: int | None) -> None:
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
                self._refuse_source(k, seq)
                msg = (f"{self.topic} of step {k}: publication sequence number {seq} does not continue the "
                       f"source's ({self.seq}, step {self.k}): another writer")
                raise MeasurementError(msg)
            dk, dseq = k - self.k, seq - self.seq
            if dk > dseq:
                self._refuse_source(k, seq)
                msg = (f"{self.topic} of step {k}: {dk} steps ahead of step {self.k} in {dseq} "
                       f"message(s) of the writer; the source sends one per step: another writer")
                raise MeasurementError(msg)
            if dseq != dk and not (dk == 1 and dseq <= MAX_PER_STEP):
                self._refuse_source(k, seq)
                msg = (f"{self.topic} of step {k}: {dseq} messages of the writer for {dk} step(s) since step "
                       f"{self.k}; the source sends one per step: another writer")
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

    def _refuse_source(self, k: int, seq: int) -> None:
        """Count a message refused as not the source's, unless it is a former source's for a later step: then it
        is believed (the source again) and nothing is raised."""
        if seq - k in self._former and k > self.k:
            self.stats.recovered += 1
            self._former.remove(seq - k)
            self.seq = None  # the writer that took over is not remembered as a former source
            self._accept(k, seq)
            raise _Recovered
        self.stats.refused_source += 1

    def _accept(self, k: int, seq: int | None) -> None:
        if seq is not None and self.seq is not None and seq - k != self.seq - self.k:  # a new offset: keep the old
            old = self.seq - self.k
            self._former = [x for x in self._former if x != old][-(_FORMER - 1):] + [old]
        self.k = k
        self.seq = seq
        self._candidate = None
        self.stats.accepted += 1

