"""The per-step messages as CDR bytes, both ways, without rclpy's Python message objects.

Why: on two cores the lockstep run is CPU-bound, and building, serialising and deserialising rclpy message
objects was a third of every node's CPU (py-spy, docs/ros.md "Where a lockstep step goes"). The encoders here
produce exactly the bytes rclpy serialises for what ``codec.*_to_msg`` builds (asserted byte for byte in
test_step_cdr.py, against rclpy and rosbags); a publisher takes them as they are (``Publisher.publish(bytes)``).
The readers walk the bytes of a raw subscription into light views with the attribute names the ``codec``
decoders read (``msg.header.stamp.sec`` ...), so every check of a format is still spelled once, in ``codec``.
A truncated or garbled buffer raises MeasurementError naming the message; it is never half-read.

XCDR1, little-endian (what Fast DDS and rosbags write); a big-endian buffer is read too.
"""

from __future__ import annotations

import struct
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.errors import MeasurementError
from . import topics
from .codec import dt_ns, polar_names, pose_fields

__all__ = ["truth_cdr", "nav_cdr", "polar_cdr", "accel_cdr", "intent_cdr", "intent_point_dtype", "clock_cdr",
           "odometry_view",
           "joint_state_view", "accel_view", "clock_view"]

_LE = b"\x00\x01\x00\x00"  # encapsulation: CDR, little-endian
_ZERO36 = (0.0,) * 36


class _Writer:
    """Accumulates one struct format and its values, aligning as CDR does (offsets from after the 4-byte
    encapsulation header); ``bytes()`` packs it in one call."""

    __slots__ = ("fmt", "vals", "off")

    def __init__(self) -> None:
        self.fmt: list[str] = ["<"]
        self.vals: list[Any] = []
        self.off = 0

    def _align(self, n: int) -> None:
        pad = -self.off % n
        if pad:
            self.fmt.append(f"{pad}x")
            self.off += pad

    def u32(self, v: int) -> None:
        self._align(4)
        self.fmt.append("I")
        self.vals.append(v)
        self.off += 4

    def time(self, ns: int) -> None:
        """builtin_interfaces Time / Duration: int32 sec, uint32 nanosec."""
        self._align(4)
        self.fmt.append("iI")
        self.vals += (ns // 1_000_000_000, ns % 1_000_000_000)
        self.off += 8

    def string(self, s: str) -> None:
        b = s.encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.fmt.append(f"{len(b)}s")
        self.vals.append(b)
        self.off += len(b)

    def f64(self, *v: float) -> None:
        self._align(8)
        self.fmt.append(f"{len(v)}d")
        self.vals += v
        self.off += 8 * len(v)

    def f64_seq(self, v: NDArray[np.float64]) -> None:
        self.u32(len(v))
        if len(v):
            self.f64(*v.tolist())

    def header(self, k: int, dt: float, frame: str) -> None:
        self.time(k * dt_ns(dt))
        self.string(frame)

    def bytes(self) -> bytes:
        return _LE + struct.pack("".join(self.fmt), *self.vals)


def _odometry(k: int, dt: float, vehicle: str, position: tuple[float, ...], quat: tuple[float, ...],
              twist: tuple[float, ...]) -> bytes:
    w = _Writer()
    w.header(k, dt, topics.WORLD_FRAME)
    w.string(topics.body_frame(vehicle))
    w.f64(*position, *quat)  # pose.pose: position, orientation
    w.f64(*_ZERO36)  # pose.covariance
    w.f64(*twist)  # twist.twist: linear, angular
    w.f64(*_ZERO36)  # twist.covariance
    return w.bytes()


def truth_cdr(vehicle: str, k: int, dt: float, state: NDArray[np.float64],
              pose: NDArray[np.float64] | None = None) -> bytes:
    """The bytes of ``codec.truth_to_msg``: Odometry of [X (m), Y (m), V (m/s), gamma (rad)] and, for a 6-DOF
    truth, its pose (``codec.pose_fields``)."""
    return _odometry(k, dt, vehicle, *pose_fields(state, pose))


def nav_cdr(follower: str, k: int, dt: float, speed: float, orientation: tuple[float, float, float, float]) -> bytes:
    """The bytes of ``codec.nav_to_msg``: own speed V [m/s] and heading quaternion, position 0."""
    return _odometry(k, dt, follower, (0.0, 0.0, 0.0), tuple(float(c) for c in orientation),
                     (float(speed), 0.0, 0.0, 0.0, 0.0, 0.0))


def polar_cdr(k: int, dt: float, others: list[str] | tuple[str, ...], polar: NDArray[np.float64]) -> bytes:
    """The bytes of ``codec.polar_to_msg``: JointState of (M, 4) [rho, lambda, rho_dot, lambda_dot]."""
    p = np.asarray(polar, dtype=np.float64)
    w = _Writer()
    w.header(k, dt, topics.WORLD_FRAME)
    names = polar_names(others)
    w.u32(len(names))
    for n in names:
        w.string(n)
    w.f64_seq(p[:, :2].reshape(-1))
    w.f64_seq(p[:, 2:4].reshape(-1))
    w.u32(0)  # effort
    return w.bytes()


def accel_cdr(vehicle: str, k: int, dt: float, command: NDArray[np.float64]) -> bytes:
    """The bytes of ``codec.accel_to_msg``: AccelStamped [a_T, a_N] [m/s^2] in the body frame."""
    w = _Writer()
    w.header(k, dt, topics.body_frame(vehicle))
    w.f64(float(command[0]), float(command[1]), 0.0, 0.0, 0.0, 0.0)
    return w.bytes()


def intent_point_dtype(e: str = "<") -> np.dtype:
    """One point of our intents at an offset 8-aligned to the CDR origin: transforms and velocities empty, one
    acceleration (3 u32 counts and the padding before the Twist, its 6 doubles, time_from_start): 72 B."""
    return np.dtype([("nt", e + "u4"), ("nv", e + "u4"), ("na", e + "u4"), ("pad", e + "u4"),
                     ("acc", e + "f8", (6,)), ("sec", e + "i4"), ("nsec", e + "u4")])


_POINT_LE = intent_point_dtype("<")


def intent_cdr(vehicle: str, k: int, dt: float, accel: NDArray[np.float64]) -> bytes:
    """The bytes of ``codec.intent_to_msg``: (n, 2) planned [a_T, a_N] as n points of one acceleration each.

    The points as one numpy record array (``intent_point_dtype``), not one struct field at a time: a first point
    only 4-aligned (the vehicle's name decides) is written by hand, the rest are 72 B each."""
    a = np.asarray(accel, dtype=np.float64)
    n = a.shape[0]
    w = _Writer()
    w.header(k, dt, topics.body_frame(vehicle))
    w.u32(1)
    w.string(vehicle)
    w.u32(n)
    step = dt_ns(dt)
    first = 0
    if n and w.off % 8 == 4:  # its Twist is 8-aligned with no padding: 68 B, and the next point 8-aligned
        w.u32(0)  # transforms
        w.u32(0)  # velocities
        w.u32(1)  # accelerations: one Twist
        w.f64(float(a[0, 0]), float(a[0, 1]), 0.0, 0.0, 0.0, 0.0)
        w.time(0)  # time_from_start
        first = 1
    pts = np.zeros(n - first, dtype=_POINT_LE)
    pts["na"] = 1
    pts["acc"][:, :2] = a[first:]
    ns = np.arange(first, n, dtype=np.int64) * step
    pts["sec"] = ns // 1_000_000_000
    pts["nsec"] = ns % 1_000_000_000
    return w.bytes() + pts.tobytes()


def clock_cdr(k: int, dt: float) -> bytes:
    """The bytes of ``codec.clock_to_msg``: rosgraph_msgs/Clock of step k."""
    w = _Writer()
    w.time(k * dt_ns(dt))
    return w.bytes()


# --- readers -----------------------------------------------------------------------------------------

class _Reader:
    """Walks CDR bytes; any overrun or bad length raises ValueError (turned into one MeasurementError)."""

    __slots__ = ("b", "e", "off")

    def __init__(self, data: bytes) -> None:
        b = bytes(data)
        if len(b) < 4 or b[0] != 0 or b[1] not in (0, 1):
            msg = "unknown encapsulation"
            raise ValueError(msg)
        self.b, self.e, self.off = b, "<" if b[1] == 1 else ">", 4

    def _take(self, fmt: str, size: int, align: int) -> tuple[Any, ...]:
        self.off += -(self.off - 4) % align
        if self.off + size > len(self.b):
            msg = "truncated"
            raise ValueError(msg)
        v = struct.unpack_from(self.e + fmt, self.b, self.off)
        self.off += size
        return v

    def u32(self) -> int:
        return int(self._take("I", 4, 4)[0])

    def time(self) -> SimpleNamespace:
        sec, nsec = self._take("iI", 8, 4)
        return SimpleNamespace(sec=sec, nanosec=nsec)

    def string(self) -> str:
        n = self.u32()
        if n < 1 or self.off + n > len(self.b) or self.b[self.off + n - 1] != 0:
            msg = "bad string length"
            raise ValueError(msg)
        s = self.b[self.off:self.off + n - 1].decode("utf-8")
        self.off += n
        return s

    def f64(self, n: int) -> tuple[float, ...]:
        return self._take(f"{n}d", 8 * n, 8) if n else ()

    def count(self, item_bytes: int) -> int:
        """A sequence length, refused when the rest of the buffer cannot hold it."""
        n = self.u32()
        if n * item_bytes > len(self.b) - self.off:
            msg = f"sequence of {n} longer than the message"
            raise ValueError(msg)
        return n

    def header(self) -> SimpleNamespace:
        return SimpleNamespace(stamp=self.time(), frame_id=self.string())


def _vec(v: tuple[float, ...]) -> SimpleNamespace:
    return SimpleNamespace(x=v[0], y=v[1], z=v[2])


def _read(kind: str, data: bytes, parse: Any) -> Any:
    try:
        return parse(_Reader(data))
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        msg = f"{kind}: not a valid serialized message ({exc})"
        raise MeasurementError(msg) from None


def _odometry_view(r: _Reader) -> SimpleNamespace:
    header, child = r.header(), r.string()
    pose = r.f64(7)
    r.f64(36)
    twist = r.f64(6)
    r.f64(36)
    o = SimpleNamespace(x=pose[3], y=pose[4], z=pose[5], w=pose[6])
    return SimpleNamespace(header=header, child_frame_id=child,
                           pose=SimpleNamespace(pose=SimpleNamespace(position=_vec(pose[:3]), orientation=o)),
                           twist=SimpleNamespace(twist=SimpleNamespace(linear=_vec(twist[:3]),
                                                                       angular=_vec(twist[3:]))))


def odometry_view(data: bytes, what: str) -> Any:
    """An Odometry's fields read by ``codec.truth_from_msg`` / ``nav_from_msg`` (``what`` names it in errors)."""
    return _read(what, data, _odometry_view)


def _joint_state_view(r: _Reader) -> SimpleNamespace:
    header = r.header()
    names = [r.string() for _ in range(r.count(5))]
    seqs = [list(r.f64(r.count(8))) for _ in range(3)]
    return SimpleNamespace(header=header, name=names, position=seqs[0], velocity=seqs[1], effort=seqs[2])


def joint_state_view(data: bytes, what: str) -> Any:
    """A JointState's fields read by ``codec.polar_rows_from_msg`` (position, velocity as float arrays)."""
    return _read(what, data, _joint_state_view)


def _accel_view(r: _Reader) -> SimpleNamespace:
    header = r.header()
    a = r.f64(6)
    return SimpleNamespace(header=header, accel=SimpleNamespace(linear=_vec(a[:3]), angular=_vec(a[3:])))


def accel_view(data: bytes, what: str) -> Any:
    """An AccelStamped's fields read by ``codec.accel_from_msg``."""
    return _read(what, data, _accel_view)


CLOCK_MAX_BYTES = 64
"""A serialized rosgraph_msgs/Clock is 12 bytes; anything longer than this is refused before it is read."""


def clock_view(data: bytes, what: str) -> Any:
    """A Clock's field ``clock`` (sec, nanosec); MeasurementError when the bytes are not one (longer than
    CLOCK_MAX_BYTES: refused from the length alone)."""
    if len(data) > CLOCK_MAX_BYTES:
        msg = f"{what}: {len(data)} bytes, a serialized Clock is at most {CLOCK_MAX_BYTES}"
        raise MeasurementError(msg)
    return _read(what, data, lambda r: SimpleNamespace(clock=r.time()))
