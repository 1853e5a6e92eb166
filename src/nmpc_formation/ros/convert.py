"""Message <-> array conversion for the nodes: pure functions, no node, no guidance; unit-tested.

Time on the wire is simulated time t_k = k dt in every header (``stamp``), so a step index travels
exactly: ``step_of(stamp, dt)`` recovers k and every node computes t_k as ``k * dt`` like the core.
Decoders check what they read and raise ``MeasurementError`` with one sentence naming the field.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import AccelStamped, Twist
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from ..core.errors import MeasurementError
from ..core.follower import Intent, Measurement
from ..core.measurement_check import check_polar, describe_row
from ..core.world import quaternion_to_yaw, yaw_to_quaternion
from . import topics

__all__ = ["dt_ns", "stamp_of", "step_of", "time_ns", "truth_to_msg", "truth_from_msg", "nav_to_msg",
           "nav_from_msg", "polar_to_msg", "polar_from_msg", "polar_rows_from_msg", "polar_names", "accel_to_msg", "accel_from_msg",
           "intent_to_msg", "intent_from_msg", "intent_from_cdr", "intent_cdr_limit", "measurement_from",
           "STAMP_TOLERANCE_NS"]

STAMP_TOLERANCE_NS = 1_000_000
"""A stamp more than this [ns] off the step grid k dt is refused (1 ms)."""


def dt_ns(dt: float) -> int:
    """Sampling time [s] in integer nanoseconds."""
    return int(round(dt * 1e9))


def stamp_of(k: int, dt: float) -> Time:
    """Header stamp of step k: t_k = k dt [s], exact in integer nanoseconds."""
    ns = k * dt_ns(dt)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def step_of(stamp: Time, dt: float, what: str = "stamp") -> int:
    """Step index k of a stamp on the grid k dt; refuses stamps off the grid or before 0."""
    ns = time_ns(stamp)
    step = dt_ns(dt)
    k = int(round(ns / step))
    if k < 0 or abs(ns - k * step) > STAMP_TOLERANCE_NS:
        msg = f"{what} {ns * 1e-9:.9f} s is not a multiple of dt = {dt} s"
        raise MeasurementError(msg)
    return k


def _finite(value: float, what: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        msg = f"{what} = {v}: must be finite"
        raise MeasurementError(msg)
    return v


def _frame(got: str, want: str, what: str) -> None:
    if got != want:
        msg = f"{what} = {got!r}: must be {want!r}"
        raise MeasurementError(msg)


# --- truth: nav_msgs/Odometry, world frame, twist in the body frame ---------------------------------

def truth_to_msg(vehicle: str, k: int, dt: float, state: NDArray[np.float64]) -> Odometry:
    """Odometry of a vehicle state [X (m), Y (m), V (m/s), gamma (rad)]: pose in world, V along body x."""
    msg = Odometry()
    msg.header.stamp = stamp_of(k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = topics.body_frame(vehicle)
    msg.pose.pose.position.x = float(state[0])
    msg.pose.pose.position.y = float(state[1])
    qx, qy, qz, qw = yaw_to_quaternion(float(state[3]))
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = qx, qy, qz, qw
    msg.twist.twist.linear.x = float(state[2])
    return msg


def _yaw(msg: Odometry, what: str) -> float:
    o = msg.pose.pose.orientation
    q = [_finite(o.x, f"{what} orientation.x"), _finite(o.y, f"{what} orientation.y"),
         _finite(o.z, f"{what} orientation.z"), _finite(o.w, f"{what} orientation.w")]
    norm = math.sqrt(sum(c * c for c in q))
    if abs(norm - 1.0) > 1e-6:
        msg_ = f"{what} orientation norm = {norm:.6g}: must be a unit quaternion"
        raise MeasurementError(msg_)
    return quaternion_to_yaw(*q)


def truth_from_msg(msg: Odometry, vehicle: str, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, state (4,)) from a truth Odometry; gamma comes back in (-pi, pi] (see core canonical_states)."""
    what = f"truth of {vehicle}"
    _frame(msg.header.frame_id, topics.WORLD_FRAME, f"{what} header.frame_id")
    _frame(msg.child_frame_id, topics.body_frame(vehicle), f"{what} child_frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    p = msg.pose.pose.position
    state = np.array([_finite(p.x, f"{what} position.x"), _finite(p.y, f"{what} position.y"),
                      _finite(msg.twist.twist.linear.x, f"{what} twist.linear.x"), _yaw(msg, what)])
    return k, state


# --- own navigation: speed and heading only ----------------------------------------------------------

def nav_to_msg(follower: str, k: int, dt: float, speed: float,
               orientation: tuple[float, float, float, float]) -> Odometry:
    """Own-motion sensor of a follower: twist.linear.x = V [m/s], orientation = heading; position unused (0)."""
    msg = Odometry()
    msg.header.stamp = stamp_of(k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = topics.body_frame(follower)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(c) for c in orientation)
    msg.twist.twist.linear.x = float(speed)
    return msg


def nav_from_msg(msg: Odometry, follower: str, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, own (2,) [V (m/s), gamma (rad)]) from the follower's nav Odometry."""
    what = f"nav of {follower}"
    _frame(msg.header.frame_id, topics.WORLD_FRAME, f"{what} header.frame_id")
    _frame(msg.child_frame_id, topics.body_frame(follower), f"{what} child_frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    # no sign check: the core point mass may fly backwards (V < 0) and the follower must still see it
    v = _finite(msg.twist.twist.linear.x, f"{what} twist.linear.x")
    return k, np.array([v, _yaw(msg, what)])


# --- passive polar measurements: sensor_msgs/JointState ----------------------------------------------

def polar_names(others: Sequence[str]) -> list[str]:
    """Joint names of a polar message: '<other>/range', '<other>/los' per other vehicle, in order."""
    out = []
    for o in others:
        out += [f"{o}/range", f"{o}/los"]
    return out


def polar_to_msg(k: int, dt: float, others: Sequence[str], polar: NDArray[np.float64]) -> JointState:
    """Polar measurements (M, 4) [rho, lambda, rho_dot, lambda_dot] (NaN = not measured) as JointState.

    position = [rho (m), lambda (rad)] per vehicle, velocity = their rates (NaN when not measured);
    lambda is an angle in the world frame. A lost measurement is NaN in position and velocity.
    """
    msg = JointState()
    msg.header.stamp = stamp_of(k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.name = polar_names(others)
    p = np.asarray(polar, dtype=np.float64)
    msg.position = [float(x) for x in p[:, :2].reshape(-1)]
    msg.velocity = [float(x) for x in p[:, 2:4].reshape(-1)]
    return msg


def polar_rows_from_msg(msg: JointState, follower: str, others: Sequence[str],
                        dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, polar (M, 4)) in the order of ``others``, as received: the values of each row are not checked.

    Refused (the whole message, which cannot be read): another frame, a stamp off the dt grid, names not
    exactly one '/range' and one '/los' per other vehicle, lengths that do not match. Which rows are
    plausible is core ``measurement_check.check_polar``'s to say, row by row.
    """
    what = f"polar of {follower}"
    _frame(msg.header.frame_id, topics.WORLD_FRAME, f"{what} header.frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    names = list(msg.name)
    want = polar_names(others)
    if len(names) != len(set(names)) or set(names) != set(want):
        msg_ = f"{what} names {names}: must be {want}"
        raise MeasurementError(msg_)
    n = len(names)
    pos, vel = list(msg.position), list(msg.velocity)
    if len(pos) != n or len(vel) not in (0, n):
        msg_ = f"{what}: {n} names, {len(pos)} positions, {len(vel)} velocities: need {n}, {n}, {n} or 0"
        raise MeasurementError(msg_)
    idx = {name: i for i, name in enumerate(names)}
    m = len(others)
    polar = np.full((m, 4), np.nan)
    for j, o in enumerate(others):
        for c, suffix in enumerate(("range", "los")):
            i = idx[f"{o}/{suffix}"]
            polar[j, c] = pos[i]
            if vel:
                polar[j, 2 + c] = vel[i]
    return k, polar


def polar_from_msg(msg: JointState, follower: str, others: Sequence[str],
                   dt: float) -> tuple[int, NDArray[np.float64], NDArray[np.bool_]]:
    """(k, polar (M, 4), valid (M,)) in the order of ``others``; both range and LOS NaN = not measured.

    Strict: the whole message is refused when it cannot be read (``polar_rows_from_msg``) or when any
    row is implausible by ``check_polar`` without a range limit (infinite values, a range <= 0, one of
    range/LOS NaN without the other, abs(LOS) > pi). The follower node refuses such rows one by one instead.
    """
    k, polar = polar_rows_from_msg(msg, follower, others, dt)
    check = check_polar(polar)
    if check.refused:
        j = check.refused[0]
        msg_ = f"polar of {follower}: {describe_row(polar, j, check.reasons[j], others[j])}"
        raise MeasurementError(msg_)
    polar[~check.valid] = np.nan
    return k, polar, check.valid


def measurement_from(k: int, dt: float, own: NDArray[np.float64], polar: NDArray[np.float64],
                     valid: NDArray[np.bool_]) -> Measurement:
    """The core Measurement of step k (t = k dt exactly as the in-process simulator computes it)."""
    return Measurement(t=k * dt, own=own, polar=polar, valid=valid)


# --- commands: geometry_msgs/AccelStamped in the body frame ------------------------------------------

def accel_to_msg(vehicle: str, k: int, dt: float, command: NDArray[np.float64]) -> AccelStamped:
    """Command [a_T, a_N] [m/s^2] of step k: accel.linear.x = a_T, accel.linear.y = a_N, body frame."""
    msg = AccelStamped()
    msg.header.stamp = stamp_of(k, dt)
    msg.header.frame_id = topics.body_frame(vehicle)
    msg.accel.linear.x = float(command[0])
    msg.accel.linear.y = float(command[1])
    return msg


def accel_from_msg(msg: AccelStamped, vehicle: str, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, command (2,)) from a vehicle's AccelStamped."""
    what = f"cmd_accel of {vehicle}"
    _frame(msg.header.frame_id, topics.body_frame(vehicle), f"{what} header.frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    a = msg.accel.linear
    return k, np.array([_finite(a.x, f"{what} accel.linear.x"), _finite(a.y, f"{what} accel.linear.y")])


# --- intents: trajectory_msgs/MultiDOFJointTrajectory ------------------------------------------------

def intent_to_msg(vehicle: str, k: int, dt: float, accel: NDArray[np.float64]) -> MultiDOFJointTrajectory:
    """Planned [a_T, a_N] (n, 2) from t_k: points[i].accelerations[0].linear.x/y, time_from_start = i dt."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = stamp_of(k, dt)
    msg.header.frame_id = topics.body_frame(vehicle)
    msg.joint_names = [vehicle]
    step = dt_ns(dt)
    a = np.asarray(accel, dtype=np.float64)
    points = []
    for i in range(a.shape[0]):
        p = MultiDOFJointTrajectoryPoint()  # accelerations only: transforms / velocities stay empty
        acc = Twist()
        acc.linear.x = float(a[i, 0])
        acc.linear.y = float(a[i, 1])
        p.accelerations = [acc]
        ns = i * step
        p.time_from_start = Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        points.append(p)
    msg.points = points
    return msg


def intent_from_msg(msg: MultiDOFJointTrajectory, vehicle: str, dt: float,
                    accel_limit: float) -> tuple[int, Intent]:
    """(k, Intent) from a vehicle's intent; refuses another frame or joint, uneven times, |a| > accel_limit."""
    points = [(int(p.time_from_start.sec) * 1_000_000_000 + int(p.time_from_start.nanosec),
               (p.accelerations[0].linear.x, p.accelerations[0].linear.y) if len(p.accelerations) else None)
              for p in msg.points]
    return _intent_checked(msg.header.frame_id, list(msg.joint_names), msg.header.stamp, points, vehicle, dt,
                           accel_limit)


def intent_cdr_limit(points: int) -> int:
    """The most bytes a serialized intent of ``points`` points may take [B]: a header with names of up to 256
    bytes and, per point, one transform, one velocity and one acceleration (ours fill accelerations only:
    about 72 B a point)."""
    return 1024 + 256 * points


def intent_from_cdr(data: bytes, vehicle: str, dt: float, accel_limit: float,
                    points: int | None = None) -> tuple[int, Intent]:
    """``intent_from_msg`` on the serialized message (a raw subscription), about 25x cheaper than rclpy's
    deserialization of a 50-point MultiDOFJointTrajectory; the same checks, the same floats.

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
    return _intent_checked(frame, joints, stamp, points_, vehicle, dt, accel_limit)


class _PointCount(Exception):
    """The CDR header's point count is not the one wanted (args[0]: the count)."""


def _parse_intent_cdr(b: bytes, want_points: int | None = None) -> tuple[Time, str, list[str],
                                                                         list[tuple[int, tuple[float, float] | None]]]:
    """Walk the CDR (XCDR1) bytes of a MultiDOFJointTrajectory: header, joint_names, per point
    time_from_start and accelerations[0].linear.x/y; transforms and velocities are skipped. With
    ``want_points``, a point count other than that raises ``_PointCount`` before any point is read."""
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
    points: list[tuple[int, tuple[float, float] | None]] = []
    for _ in range(npts):
        nt, off = u32(off)
        if nt:
            off = align(off, 8) + 56 * nt  # Transform: translation (3 doubles) + rotation (4 doubles)
        nv, off = u32(off)
        if nv:
            off = align(off, 8) + 48 * nv  # Twist: linear + angular (6 doubles)
        na, off = u32(off)
        acc = None
        if na:
            off = align(off, 8)
            ax, ay = struct.unpack_from(e + "dd", b, off)
            acc = (ax, ay)
            off += 48 * na
        off = align(off, 4)
        ds, dn = struct.unpack_from(e + "iI", b, off)
        off += 8
        points.append((ds * 1_000_000_000 + dn, acc))
    if off > len(b):
        msg = "truncated"
        raise ValueError(msg)
    return Time(sec=sec, nanosec=nsec), frame, joints, points


def _intent_checked(frame: str, joints: list[str], stamp: Time, points: list[tuple[int, tuple[float, float] | None]],
                    vehicle: str, dt: float, accel_limit: float) -> tuple[int, Intent]:
    what = f"intent of {vehicle}"
    _frame(frame, topics.body_frame(vehicle), f"{what} header.frame_id")
    if joints != [vehicle]:
        msg_ = f"{what} joint_names = {joints}: must be [{vehicle!r}]"
        raise MeasurementError(msg_)
    k = step_of(stamp, dt, f"{what} stamp")
    if len(points) == 0:
        msg_ = f"{what}: no points"
        raise MeasurementError(msg_)
    step = dt_ns(dt)
    a = np.empty((len(points), 2))
    for i, (d, acc) in enumerate(points):
        if abs(d - i * step) > STAMP_TOLERANCE_NS:
            msg_ = f"{what} points[{i}].time_from_start = {d * 1e-9:.9f} s: must be {i} dt = {i * dt:g} s"
            raise MeasurementError(msg_)
        if acc is None:
            msg_ = f"{what} points[{i}]: no accelerations"
            raise MeasurementError(msg_)
        a[i, 0] = _finite(acc[0], f"{what} points[{i}].accelerations[0].linear.x")
        a[i, 1] = _finite(acc[1], f"{what} points[{i}].accelerations[0].linear.y")
    peak = float(np.hypot(a[:, 0], a[:, 1]).max())
    if peak > accel_limit:
        msg_ = f"{what}: |a| = {peak:.3g} m/s^2: must be <= {accel_limit:.3g} m/s^2"
        raise MeasurementError(msg_)
    return k, Intent(k * dt, dt, a)
