"""What a recorder can prove about its own connections and losses: plain logic, no rclpy (``bag.recorder_node``).

A recorder's reader that is matched (publisher count > 0) does not prove that the writer has matched the reader:
DDS matches each side when it has read the other side's endpoint announcement, and a reliable, volatile writer sends
only to the readers it has matched, so what it publishes before then is lost to the recorder (docs/testing.md, "The
recorder's start race": under load, up to 226 of 400 lockstep commands of a vehicle).

``WriterProof`` says which writers provably reach the recorder. The recorder announces its readers to every other
participant on one reliable stream, in the order it made them, and a participant matches its writers to a reader
when it reads that reader's announcement. A /diagnostics status of node N that arrives on a probe reader made after
every recorded reader therefore proves that N's process has read the announcements of all of them, and matched its
writers to them.

``SequenceGaps`` counts the messages the recorder can prove it missed, from the writers' publication sequence
numbers (a writer numbers its samples 1, 2, 3, ...).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["WriterProof", "SequenceGaps", "TopicGaps", "format_missed", "MISSED_KEY", "MISSED_TOPICS_KEY"]

MISSED_KEY = "nmpc_formation.missed"
"""metadata.yaml custom_data: how many messages the recorder can prove it missed, '0' for none."""
MISSED_TOPICS_KEY = "nmpc_formation.missed_topics"
"""metadata.yaml custom_data, when something was missed: ``format_missed`` of it ('topic=count,...')."""


class WriterProof:
    """Which nodes' writers provably reach the recorder's readers (see the module docstring).

    ``new_probe`` whenever readers were made (a new probe reader is then made after them: the proofs start over);
    ``heard`` for each status that arrives on the probe, ``spoke`` for each status heard on any reader."""

    def __init__(self) -> None:
        self.generation = 0
        """Number of the current probe reader (0: none yet)."""
        self.proven: set[str] = set()
        """Nodes (fully qualified names) heard on the current probe."""
        self.speakers: set[str] = set()
        """Nodes that were heard on /diagnostics at all (a node that says nothing can prove nothing)."""

    def new_probe(self) -> int:
        """New readers were made: the number of the probe reader to make after them (earlier proofs do not cover
        the new readers)."""
        self.generation += 1
        self.proven = set()
        return self.generation

    def heard(self, node: str, generation: int) -> None:
        """A status of ``node`` arrived on the probe reader number ``generation``."""
        self.speakers.add(node)
        if generation == self.generation:
            self.proven.add(node)

    def spoke(self, node: str) -> None:
        """A status of ``node`` arrived on another /diagnostics reader."""
        self.speakers.add(node)

    def unproven(self, writers: Iterable[str], formation: Iterable[str]) -> list[str]:
        """The writer nodes, of ``writers``, still to be heard on the probe, sorted: every node of ``formation`` (the
        run's own nodes, which all speak on /diagnostics) and every other node that was heard at all. A node that
        never says anything (a rogue writer) cannot be proven and is not waited for."""
        team = set(formation)
        return sorted({w for w in writers if w in team or w in self.speakers} - self.proven)


@dataclass
class TopicGaps:
    """What one topic's writers numbered and the recorder did not get."""

    before_first: int = 0
    """Samples published before the first one the recorder got of each writer (its first number - 1)."""
    skipped: int = 0
    """Samples whose numbers were skipped after that."""
    last: int | None = None
    """Last number of the current writer (None: none yet, or not counting while several writers interleave)."""
    shared: bool = False
    """The topic had several writers at once (their numbers interleave): nothing is known of that spell."""


class SequenceGaps:
    """Messages the recorder can prove it missed, per topic, from the writers' publication sequence numbers.

    Counted while the topic has exactly one writer (the numbers of several writers interleave); a number that goes
    back is a new writer (a restarted node), which counts from its own first number."""

    def __init__(self) -> None:
        self.topics: dict[str, TopicGaps] = {}

    def seen(self, topic: str, seq: int | None, writers: int) -> int:
        """A message of ``topic`` with publication sequence number ``seq`` (None: the middleware gives none), while
        the topic has ``writers`` matched writers. Returns how many messages this one proves missed (>= 0)."""
        g = self.topics.setdefault(topic, TopicGaps())
        if seq is None or writers != 1:
            g.last, g.shared = None, g.shared or writers > 1
            return 0
        if g.last is None and g.shared:  # one writer again after a spell of several: count from here
            g.last = seq
            return 0
        if g.last is None or seq <= g.last:  # the topic's first writer, or a new one (a number back)
            g.last = seq
            g.before_first += seq - 1
            return seq - 1
        missed = seq - g.last - 1
        g.skipped += missed
        g.last = seq
        return missed

    def missed(self, before_first_of: Iterable[str]) -> dict[str, int]:
        """Missed messages per topic (topics with none left out): the skipped numbers of every topic, and what was
        published before the first recorded message only for ``before_first_of`` (topics of which nothing is
        published before the recorder subscribes, e.g. a run's truth and commands; on others, such as /rosout, the
        numbers before the first one are what the writer said before the recorder existed)."""
        first = set(before_first_of)
        out = {}
        for t, g in sorted(self.topics.items()):
            n = g.skipped + (g.before_first if t in first else 0)
            if n:
                out[t] = n
        return out


def format_missed(missed: dict[str, int]) -> str:
    """'/F1/cmd_accel=78,/leader/cmd_accel=77' (topic=count, sorted by topic); '' for none."""
    return ",".join(f"{t}={n}" for t, n in sorted(missed.items()))
