"""Simulated time of the messages of a bag, from their own stamps (``replay.sh --clock-from header``).

A lockstep bag's bag times are wall receive times: 150 s of flight are recorded in 20-50 s of wall
time, unevenly. The flight's own time is in the messages: every type whose first field is a
``std_msgs/Header`` carries ``header.stamp`` = t_k, and ``/clock`` carries t_k itself. In CDR both are
the first eight bytes after the encapsulation header (int32 sec, uint32 nanosec), so they are read
without decoding the message.

The sim time of a message, in bag order: its own stamp if its type has one, else that of the message
before it; then the running maximum, so that the bag's (causal) order is kept and a late message of an
earlier step (an intent of k-1 after the sensors of k) goes out at once. Messages before the first
stamped one get its time. Types without a header (``/scenario``, ``/rosout``, ``/parameter_events``,
whose stamps are the node's wall clock) never move the time.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator

from rosbags.interfaces import Connection
from rosbags.typesys.store import Typestore

__all__ = ["stamped_types", "stamp_of_raw", "with_sim_time", "first_sim_time", "CLOCK_TYPE"]

CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
_HEADER = "std_msgs/msg/Header"


def stamped_types(typestore: Typestore, msgtypes: Iterable[str]) -> set[str]:
    """Those of ``msgtypes`` whose serialized form starts with a sim-time stamp (Header first, or Clock)."""
    out = set()
    for t in msgtypes:
        if t == CLOCK_TYPE:
            out.add(t)
            continue
        fields = typestore.fielddefs.get(t)
        if not fields or not fields[1]:
            continue
        _, (node, ref) = fields[1][0]
        if ref == _HEADER:
            out.add(t)
    return out


def stamp_of_raw(raw: bytes) -> int | None:
    """The stamp [ns] at the start of a CDR message (after its 4-byte encapsulation header), or None."""
    if len(raw) < 12 or raw[0] != 0:
        return None
    fmt = "<iI" if raw[1] & 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, raw, 4)
    if sec < 0 or nsec >= 1_000_000_000:
        return None
    return int(sec) * 1_000_000_000 + int(nsec)


def with_sim_time(messages: Iterable[tuple[Connection, int, bytes]], stamped: set[str],
                  first: int) -> Iterator[tuple[Connection, int, bytes, int]]:
    """(connection, bag time, bytes, sim time [ns]) in bag order; ``first``: the sim time of the messages
    before the first stamped one (``first_sim_time``)."""
    now = first
    for conn, ts, raw in messages:
        if conn.msgtype in stamped and (s := stamp_of_raw(raw)) is not None and s > now:
            now = s
        yield conn, ts, raw, now


def first_sim_time(messages: Iterable[tuple[Connection, int, bytes]], stamped: set[str]) -> int | None:
    """The first stamp of a stamped message in bag order (None: the bag has none)."""
    for conn, _, raw in messages:
        if conn.msgtype in stamped and (s := stamp_of_raw(raw)) is not None:
            return s
    return None
