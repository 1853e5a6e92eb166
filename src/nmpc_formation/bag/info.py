"""``formation-bag info BAG``: what ``ros2 bag info`` prints (files, size, storage, duration, start and end,
messages, per topic type, count, serialization format and offered QoS), plus the span of simulated time and
a check of every message (``check``): counts as declared, each decodes as its type, stamps that are times."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from rosbags.interfaces import Qos

from .check import Tally, checked
from .errors import short
from .reader import BagInfo, BagReader
from .simtime import first_sim_time, stamp_of_raw, stamped_types, with_sim_time

__all__ = ["format_info", "human_size", "qos_text", "sim_span", "check_bag"]

_W = 19  # the label column of ros2 bag info


def human_size(n: int) -> str:
    """Bytes as ros2 bag info shows them (B, KiB, MiB, GiB)."""
    size = float(n)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    return f"{n} B"


def _stamp(ns: int) -> str:
    try:
        t = datetime.fromtimestamp(ns // 1_000_000_000, UTC)
    except (OverflowError, ValueError, OSError, TypeError):  # a metadata.yaml that declares no time
        return f"{short(repr(ns), 24)} (not a time)"
    return f"{t:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000:09d} UTC ({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})"


def _count(n: object) -> str:
    return str(n) if isinstance(n, int) else f"{short(repr(n), 24)} (not a count)"


def qos_text(profiles: tuple[Qos, ...]) -> str:
    """The offered QoS of a topic in one field: reliability, durability, history and depth of each profile
    (distinct ones only; 'unknown 0' is what DDS discovery says of the history of a remote publisher)."""
    if not profiles:
        return "-"
    seen: list[str] = []
    for q in profiles:
        s = f"{q.reliability.name.lower()}, {q.durability.name.lower()}, {q.history.name.lower()} {q.depth}"
        if s not in seen:
            seen.append(s)
    return "; ".join(seen)


def sim_span(reader: BagReader) -> tuple[int, int] | None:
    """(first, last) simulated time [ns] from the messages' own stamps (``simtime``), or None without any."""
    conns = reader.connections
    stamped = stamped_types(reader.typestore(), {c.msgtype for c in conns})
    names = [c.topic for c in conns if c.msgtype in stamped]
    if not names:
        return None
    first = first_sim_time(reader.messages(names), stamped)
    if first is None:
        return None
    last = first
    for *_, s in with_sim_time(reader.messages(names), stamped, first):
        last = s
    return first, last


def check_bag(reader: BagReader) -> tuple[Tally, tuple[int, int] | None]:
    """One pass over every message: the tally of what holds (``check.checked``) and the span of simulated
    time [ns] of the messages that hold (first stamp in bag order, largest stamp), None without any."""
    tally = Tally.of(reader.info)
    stamped = stamped_types(reader.typestore(), {c.msgtype for c in reader.connections})
    first: int | None = None
    last = 0
    for conn, _, raw, _ in checked(reader, tally):
        if conn.msgtype in stamped and (s := stamp_of_raw(raw)) is not None:
            first = s if first is None else first
            last = max(last, s)
    return tally, None if first is None else (first, last)


def format_info(info: BagInfo, sim: tuple[int, int] | None = None, check: Tally | None = None) -> str:
    """The text of ``formation-bag info`` (one line per field, one per topic)."""
    def row(label: str, value: str) -> str:
        return f"{label + ':':<{_W}}{value}"

    files = [Path(f) for f in info.files]
    size = sum(f.stat().st_size for f in files if f.exists())
    lines = [row("Files", files[0].name if files else "-")]
    lines += [" " * _W + f.name for f in files[1:]]
    lines += [row("Bag size", human_size(size)), row("Storage id", info.storage)]
    if info.compression:
        lines.append(row("Compression", info.compression))
    times = all(isinstance(x, int) for x in (info.start_ns, info.end_ns))
    dur = max(0, info.end_ns - info.start_ns - 1) if info.message_count and times else 0  # end: last + 1 ns
    lines.append(row("Duration", f"{dur // 1_000_000_000}.{dur % 1_000_000_000:09d}s" if times else
                     "- (metadata.yaml declares no time)"))
    if info.message_count and times:
        lines += [row("Start", _stamp(info.start_ns)), row("End", _stamp(info.start_ns + dur))]
    if sim is not None:
        first, last = sim[0] * 1e-9, sim[1] * 1e-9
        lines.append(row("Sim time", f"{first:.3f} s to {last:.3f} s ({last - first:.3f} s of flight, header "
                                     "stamps; replay.sh --clock-from header plays by them)"))
    lines.append(row("Messages", _count(info.message_count)))
    if check is not None:
        lines.append(row("Check", check.summary()))
    for i, (name, t) in enumerate(sorted(info.topics.items())):
        text = (f"Topic: {short(name, 256)} | Type: {short(t.msgtype, 256)} | Count: {_count(t.count)} | "
                f"Serialization Format: "
                f"{short(t.serialization_format)} | "
                f"QoS: {qos_text(t.offered_qos)}")
        lines.append(row("Topic information", text) if i == 0 else " " * _W + text)
    if not info.topics:
        lines.append(row("Topic information", "-"))
    return "\n".join(lines)
