"""Statuses of a serialized diagnostic_msgs/DiagnosticArray, read by hand (the viz node's raw /diagnostics reader).

Every node of a run writes /diagnostics, a follower one status of ~35 key/values per step; rclpy builds a Python
object for each KeyValue (~0.3 ms a message here). Walking the CDR bytes and keeping only the statuses asked for
costs a fraction of that and skips the others after their name.
"""

from __future__ import annotations

import struct
from collections.abc import Container

__all__ = ["statuses_from_cdr"]


def statuses_from_cdr(data: bytes, names: Container[str]) -> tuple[int, list[tuple[str, dict[str, str]]]]:
    """(header stamp [ns], [(status name, {key: value})]) of the statuses whose name is in ``names``, from the CDR
    (XCDR1, little or big endian) bytes of a DiagnosticArray. ValueError when the bytes are not one."""
    b = bytes(data)
    if len(b) < 4 or b[1] not in (0, 1):
        msg = "not a serialized DiagnosticArray (unknown encapsulation)"
        raise ValueError(msg)
    end = "<" if b[1] == 1 else ">"
    base = 4  # CDR alignment counts from the end of the encapsulation header

    def u32(o: int) -> tuple[int, int]:
        o += -(o - base) % 4
        return struct.unpack_from(end + "I", b, o)[0], o + 4

    def string(o: int) -> tuple[str, int]:
        n, o = u32(o)
        if n == 0 or o + n > len(b):
            msg = "not a serialized DiagnosticArray (bad string)"
            raise ValueError(msg)
        return b[o:o + n - 1].decode("utf-8"), o + n

    try:
        sec, o = u32(base)
        nsec, o = u32(o)
        _, o = string(o)  # frame_id
        count, o = u32(o)
        out = []
        for _ in range(count):
            o += 1  # level (byte)
            name, o = string(o)
            _, o = string(o)  # message
            _, o = string(o)  # hardware_id
            n, o = u32(o)
            want = name in names
            values: dict[str, str] = {}
            for _ in range(n):
                key, o = string(o)
                value, o = string(o)
                if want:
                    values[key] = value
            if want:
                out.append((name, values))
    except (struct.error, UnicodeDecodeError) as exc:
        msg = f"not a serialized DiagnosticArray ({exc})"
        raise ValueError(msg) from None
    return sec * 1_000_000_000 + nsec, out
