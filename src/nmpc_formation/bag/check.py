"""What a bag claims against what is in it, checked while its messages are read (one linear pass).

A message holds when it is read, decodes as its topic's declared type (rosbags' CDR decoder, which also
refuses a size mismatch) and, for a type that starts with a stamp (``simtime``), its stamp is a time
(sec >= 0, nanosec < 1e9). The counts of metadata.yaml (or of a bare file's summary) are compared with
the messages read, per topic and in all. ``formation-bag info`` and ``export`` and ``replay.sh`` read
through ``checked``: what does not hold is counted, never used, and the tools say "damaged".
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Connection
from rosbags.typesys.store import Typestore

from .errors import BagError, short
from .files import read_metadata_text
from .reader import BagInfo, BagReader
from .simtime import stamp_of_raw, stamped_types

__all__ = ["Tally", "checked", "judge"]


def _count(x: Any) -> str:
    return str(x) if isinstance(x, int) else short(repr(x), 24)


@dataclass
class Tally:
    """Per topic: the count the bag declares, messages read, and of those the ones that do not hold."""

    declared: dict[str, Any]
    """topic -> declared count (an int when the bag is sound; whatever metadata.yaml holds otherwise)."""
    declared_total: Any
    read: Counter[str] = field(default_factory=Counter)
    undecodable: Counter[str] = field(default_factory=Counter)
    bad_stamp: Counter[str] = field(default_factory=Counter)
    unknown: Counter[str] = field(default_factory=Counter)
    """Messages of a type neither Jazzy nor the bag defines: not checked, not a damage."""
    stopped: str = ""
    """Why reading ended before the end of the bag ('' when it got to the end)."""
    declared_files: Any = None
    """The sum of the per-file counts of metadata.yaml's ``files`` (None: not declared, or not all topics read)."""

    @classmethod
    def of(cls, info: BagInfo, topics: Iterable[str] | None = None) -> Tally:
        """An empty tally of ``topics`` (None: all) with the counts ``info`` declares."""
        want = set(info.topics) if topics is None else set(topics) & set(info.topics)
        declared = {t: info.topics[t].count for t in sorted(want)}
        if want != set(info.topics):
            return cls(declared, sum(c for c in declared.values() if isinstance(c, int)))
        return cls(declared, info.message_count, declared_files=_file_counts(info.path))

    def _totals(self) -> list[Any]:
        return [self.declared_total] + ([] if self.declared_files is None else [self.declared_files])

    def miscounted(self) -> list[str]:
        """Topics whose declared count is not the number of messages read."""
        return [t for t, n in self.declared.items() if not (isinstance(n, int) and n == self.read[t])]

    def _wrong_totals(self) -> list[Any]:
        n = sum(self.read.values())
        return [x for x in self._totals() if not (isinstance(x, int) and x == n)]

    @property
    def damaged(self) -> bool:
        return bool(self.stopped or self.miscounted() or self._wrong_totals() or self.undecodable
                    or self.bad_stamp)

    def summary(self) -> str:
        """One line: 'sound: N messages ...' or 'damaged: ...' with every count that does not hold."""
        n = sum(self.read.values())
        if not self.damaged:
            return f"sound: {n} messages read, each decodes as its type, counts as declared{self._unchecked()}"
        parts = [f"{_count(x)} messages declared, {n} read" for x in self._wrong_totals()[:1]]
        wrong = self.miscounted()
        if wrong:
            t = wrong[0]
            more = f"; and {len(wrong) - 1} more" if len(wrong) > 1 else ""
            parts.append(f"{len(wrong)} of {len(self.declared)} topics not as declared ({short(t)}: "
                         f"{_count(self.declared[t])} declared, {self.read[t]} read{more})")
        for label, c in (("do not decode as their declared type", self.undecodable),
                         ("have no valid stamp", self.bad_stamp)):
            if c:
                t, k = c.most_common(1)[0]
                parts.append(f"{sum(c.values())} messages {label} ({short(t)}: {k})")
        if self.stopped:
            parts.append(f"reading stopped early ({short(self.stopped, 160)})")
        return "damaged: " + "; ".join(parts) + self._unchecked()

    def _unchecked(self) -> str:
        if not self.unknown:
            return ""
        t, k = self.unknown.most_common(1)[0]
        return (f"; {sum(self.unknown.values())} messages of a type without a definition not checked "
                f"({short(t)}: {k})")


def _file_counts(path: Path) -> Any:
    """The sum of metadata.yaml's per-file ``message_count`` (a non-int when one is not a count; None without
    metadata.yaml or its ``files``)."""
    meta = path / "metadata.yaml"
    if not path.is_dir():
        return None
    try:
        files = yaml.safe_load(read_metadata_text(meta))["rosbag2_bagfile_information"]["files"]
        counts = [f["message_count"] for f in files]
    except Exception:  # no metadata.yaml or no files list: the reader has judged it already
        return None
    bad = next((c for c in counts if not isinstance(c, int) or isinstance(c, bool)), None)
    return sum(counts) if bad is None else bad


def judge(store: Typestore, stamped: set[str], conn: Connection, raw: bytes) -> tuple[str, Any]:
    """('', the decoded message) when ``raw`` holds as a message of ``conn``'s type, else ('undecodable',
    'bad_stamp' or 'unknown_type': neither Jazzy nor the bag defines it, None)."""
    if conn.msgtype not in store.types:
        return "unknown_type", None
    try:
        msg = store.deserialize_cdr(raw, conn.msgtype)
    except Exception:  # rosbags: SerdeError, KeyError of an unknown type, ...
        return "undecodable", None
    if conn.msgtype in stamped and stamp_of_raw(raw) is None:
        return "bad_stamp", None
    return "", msg


def checked(reader: BagReader, tally: Tally, topics: Iterable[str] | None = None, start_ns: int | None = None,
            stop_ns: int | None = None) -> Iterator[tuple[Connection, int, bytes, Any]]:
    """(connection, bag time [ns], CDR bytes, decoded message) of the messages that hold, in bag order;
    the others are counted in ``tally`` (a message of an unknown type in ``tally.unknown``, not yielded).
    A read error ends the iteration and is kept in ``tally.stopped``."""
    store = reader.typestore()
    stamped = stamped_types(store, {c.msgtype for c in reader.connections})
    faults = {"undecodable": tally.undecodable, "bad_stamp": tally.bad_stamp, "unknown_type": tally.unknown}
    try:
        for conn, ts, raw in reader.messages(topics, start_ns, stop_ns):
            tally.read[conn.topic] += 1
            why, msg = judge(store, stamped, conn, raw)
            if why:
                faults[why][conn.topic] += 1
            else:
                yield conn, ts, raw, msg
    except BagError as exc:
        tally.stopped = _reason(exc)


def _reason(exc: BagError) -> str:
    """The reader's own words in a ``BagReader`` error ('bag B: unreadable, ... (WORDS); if ...')."""
    text = str(exc)
    return text.split(" (", 1)[-1].rsplit(");", 1)[0] if " (" in text and ");" in text else text
