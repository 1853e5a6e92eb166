"""A follower's raw intent path: the checks of ``codec.intent_from_msg`` on the CDR bytes, decoded by hand.

Kept beside rosbags' and rclpy's deserializers because it is faster than both and because it can refuse
by size and by the point count in the CDR header before it reads any point (see BENCHMARKS.md,
"Intent decoding", and ``bench/intent_decode.py``).
"""

from __future__ import annotations

import math
import struct

import numpy as np

from ..core.errors import MeasurementError
from ..core.follower import Intent
from .codec import IntentPoints, Stamp, intent_checked
from .step_cdr import intent_point_dtype

__all__ = ["intent_cdr_limit", "intent_from_cdr"]


def intent_cdr_limit(points: int) -> int:
    """The most bytes a serialized intent of ``points`` points may take [B]: a header with names of up to 256
    bytes and, per point, one transform, one velocity and one acceleration (ours fill accelerations only:
    about 72 B a point)."""
    return 1024 + 256 * points


def intent_from_cdr(data: bytes, vehicle: str, dt: float, accel_limit: float,
                    points: int | None = None) -> tuple[int, Intent]:
    """``intent_from_msg`` on the serialized message (a raw subscription), 2x faster than rosbags'
    and 4.7-6.3x faster than rclpy's deserialization of a 50-point intent (BENCHMARKS.md); the same checks, the
    same floats.

    With ``points`` (the horizon) the size is checked before anything is decoded: more bytes than
    ``intent_cdr_limit(points)``, or a point count in the CDR header other than ``points``, is refused at once
    (a 100,000-point intent of 7.2 MB cost 321 ms to decode before its length was checked)."""
    what = f"intent of {vehicle}"
    if points is not None and len(data) > intent_cdr_limit(points):
        msg = (f"{what}: {len(data)} bytes: more than a {points}-point intent takes "
               f"({intent_cdr_limit(points)} bytes at most); not decoded")
        raise MeasurementError(msg)
    try:
        stamp, frame, joints, points_ = _parse_intent_cdr(bytes(data), points)
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        msg = f"{what}: not a valid serialized MultiDOFJointTrajectory ({exc})"
        raise MeasurementError(msg) from None
    except _PointCount as exc:
        msg = f"{what}: {exc.args[0]} points: must be the horizon, {points}; not decoded"
        raise MeasurementError(msg) from None
    return intent_checked(frame, joints, stamp, points_, vehicle, dt, accel_limit)


class _PointCount(Exception):
    """The CDR header's point count is not the one wanted (args[0]: the count)."""


_POINT = {"<": intent_point_dtype("<"), ">": intent_point_dtype(">")}
"""Our own point layout (``step_cdr.intent_cdr``), read as one view when a message holds it."""


def _parse_intent_cdr(b: bytes, want_points: int | None = None) -> tuple[Stamp, str, list[str], IntentPoints]:
    """Walk the CDR (XCDR1) bytes of a MultiDOFJointTrajectory: header, joint_names, per point
    time_from_start and accelerations[0].linear.x/y; transforms and velocities are skipped. With
    ``want_points``, a point count other than that raises ``_PointCount`` before any point is read.

    Points in our own layout (``step_cdr.intent_cdr``: one acceleration each) are read as one numpy view, 2-3x
    faster than point by point; any other layout, or a view that does not hold it, is walked point by point."""
    if len(b) < 4 or b[1] not in (0, 1):
        msg = "unknown encapsulation"
        raise ValueError(msg)
    e = "<" if b[1] == 1 else ">"
    off = 4

    def align(o: int, n: int) -> int:
        return o + (-(o - 4)) % n

    def u32(o: int) -> tuple[int, int]:
        o = align(o, 4)
        return struct.unpack_from(e + "I", b, o)[0], o + 4

    def string(o: int) -> tuple[str, int]:
        n, o = u32(o)
        if n < 1 or o + n > len(b):
            msg = "bad string length"
            raise ValueError(msg)
        return b[o:o + n - 1].decode("utf-8"), o + n

    sec, nsec = struct.unpack_from(e + "iI", b, off)
    off += 8
    frame, off = string(off)
    nj, off = u32(off)
    joints = []
    for _ in range(nj):
        name, off = string(off)
        joints.append(name)
    npts, off = u32(off)
    if want_points is not None and npts != want_points:
        raise _PointCount(npts)
    if npts > len(b):
        msg = "bad point count"
        raise ValueError(msg)
    times: list[int] = []
    acc: list[tuple[float, float]] = []
    has: list[bool] = []
    tried, tail = False, None
    while len(times) < npts:
        rest = npts - len(times)
        if not tried and (off - 4) % 8 == 0 and off + 72 * rest <= len(b):  # our layout from here on? (once)
            tried = True
            view = np.frombuffer(b, _POINT[e], count=rest, offset=off)
            if (view["nt"] == 0).all() and (view["nv"] == 0).all() and (view["na"] == 1).all():
                tail, off = view, off + 72 * rest
                break
        nt, off = u32(off)
        if nt:
            off = align(off, 8) + 56 * nt  # Transform: translation (3 doubles) + rotation (4 doubles)
        nv, off = u32(off)
        if nv:
            off = align(off, 8) + 48 * nv  # Twist: linear + angular (6 doubles)
        na, off = u32(off)
        a = (math.nan, math.nan)
        if na:
            off = align(off, 8)
            a = struct.unpack_from(e + "dd", b, off)
            off += 48 * na
        off = align(off, 4)
        ds, dn = struct.unpack_from(e + "iI", b, off)
        off += 8
        times.append(ds * 1_000_000_000 + dn)
        acc.append(a)
        has.append(bool(na))
    if off > len(b):
        msg = "truncated"
        raise ValueError(msg)
    t = np.array(times, dtype=np.int64)
    a2 = np.array(acc, dtype=np.float64).reshape(-1, 2)
    h = np.array(has, dtype=bool)
    if tail is not None:  # the points read as one view (all of them, or all after a first 4-aligned one)
        tt = tail["sec"].astype(np.int64) * 1_000_000_000 + tail["nsec"]
        ta = tail["acc"][:, :2].astype(np.float64)
        th = np.ones(tail.shape[0], dtype=bool)
        t, a2, h = (tt, ta, th) if not times else (np.concatenate([t, tt]), np.concatenate([a2, ta]),
                                                   np.concatenate([h, th]))
    return Stamp(sec, nsec), frame, joints, IntentPoints(t, a2, h)
