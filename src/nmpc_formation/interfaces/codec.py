"""Message <-> core-type codecs, one per message type, for rclpy and rosbags messages alike.

Encoders take a ``MessageFactory`` first (``rclpy_adapter.RCLPY`` or a ``rosbags_adapter.TypestoreFactory``)
and set every field they mean on its default-valued instances; decoders read any object with the
message's fields (see the package docstring). Time on the wire is simulated time t_k = k dt in every
header (``stamp``), so a step index travels exactly: ``step_of(stamp, dt)`` recovers k and every node
computes t_k as ``k * dt`` like the core. Decoders check what they read and raise ``MeasurementError``
with one sentence naming the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from ..core.errors import MeasurementError
from ..core.follower import Intent, Measurement
from ..core.measurement_check import check_polar, describe_row
from ..core.world import canonical_yaw, euler_to_quaternion, quaternion_to_euler, quaternion_to_yaw, yaw_to_quaternion
from . import topics

__all__ = ["MessageFactory", "Stamp", "STAMP_TOLERANCE_NS", "READY_KEY", "dt_ns", "stamp_of", "time_ns", "step_of",
           "truth_to_msg", "truth_from_msg", "truth_pose_from_msg", "track_orientation", "pose_fields", "nav_to_msg",
           "nav_from_msg", "polar_names", "polar_to_msg",
           "polar_rows_from_msg", "polar_from_msg", "measurement_from", "accel_to_msg", "accel_from_msg",
           "intent_to_msg", "intent_from_msg", "intent_checked", "IntentPoints", "slots_to_msg", "slots_from_msg",
           "clock_to_msg", "scenario_to_msg", "fmt", "status",
           "diagnostic", "is_ready_status"]

ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"
ACCEL_STAMPED = "geometry_msgs/msg/AccelStamped"
INTENT = "trajectory_msgs/msg/MultiDOFJointTrajectory"
CLOCK = "rosgraph_msgs/msg/Clock"
STRING = "std_msgs/msg/String"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

STAMP_TOLERANCE_NS = 1_000_000
"""A stamp more than this [ns] off the step grid k dt is refused (1 ms)."""

READY_KEY = "ready"
"""Key of the DiagnosticStatus value that says a node has all its connections (the lockstep start)."""


class MessageFactory(Protocol):
    """Builds a default-valued message of a type name such as ``"nav_msgs/msg/Odometry"``."""

    def __call__(self, msgtype: str) -> Any: ...


class Stamp(NamedTuple):
    """A builtin_interfaces/Time read from bytes (the raw intent path): the fields a decoder reads."""

    sec: int
    nanosec: int


def dt_ns(dt: float) -> int:
    """Sampling time [s] in integer nanoseconds."""
    return int(round(dt * 1e9))


def _time(new: MessageFactory, msgtype: str, ns: int) -> Any:
    t = new(msgtype)
    t.sec, t.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return t


def stamp_of(new: MessageFactory, k: int, dt: float) -> Any:
    """Header stamp of step k: t_k = k dt [s], exact in integer nanoseconds."""
    return _time(new, "builtin_interfaces/msg/Time", k * dt_ns(dt))


def time_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (or Duration) as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def step_of(stamp: Any, dt: float, what: str = "stamp") -> int:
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

def pose_fields(state: NDArray[np.float64], pose: NDArray[np.float64] | None) -> tuple[tuple[float, ...], ...]:
    """The Odometry fields of a truth: (position (3,), orientation (x, y, z, w), twist (6,) linear then angular).

    ``pose`` None (the point mass): position (X, Y, 0), the yaw quaternion of gamma, twist.linear.x = V along the
    body x (the velocity). A 6-DOF ``pose`` (core ``truth.POSE_COLUMNS``): position (X, Y, altitude), the
    attitude quaternion (roll, pitch, yaw: the heading), twist.linear = the velocity over the ground in the world
    frame (east, north, up: the ground track's V and gamma exactly, as the in-process truth has them),
    twist.angular = the body rates (x forward, y left, z up)."""
    if pose is None:
        return ((float(state[0]), float(state[1]), 0.0), yaw_to_quaternion(float(state[3])),
                (float(state[2]), 0.0, 0.0, 0.0, 0.0, 0.0))
    z, roll, pitch, yaw, p, q, r, ve, vn, vu = (float(c) for c in pose)
    return ((float(state[0]), float(state[1]), z), euler_to_quaternion(roll, pitch, yaw), (ve, vn, vu, p, q, r))


def truth_to_msg(new: MessageFactory, vehicle: str, k: int, dt: float, state: NDArray[np.float64],
                 pose: NDArray[np.float64] | None = None) -> Any:
    """Odometry of a vehicle state [X (m), Y (m), V (m/s), gamma (rad)] and, for a 6-DOF truth, its ``pose``
    (``pose_fields``)."""
    position, quat, twist = pose_fields(state, pose)
    msg = new(ODOMETRY)
    msg.header.stamp = stamp_of(new, k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = topics.body_frame(vehicle)
    pp = msg.pose.pose.position
    pp.x, pp.y, pp.z = position
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = quat
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = twist
    return msg


def _yaw(msg: Any, what: str) -> float:
    o = msg.pose.pose.orientation
    q = [_finite(o.x, f"{what} orientation.x"), _finite(o.y, f"{what} orientation.y"),
         _finite(o.z, f"{what} orientation.z"), _finite(o.w, f"{what} orientation.w")]
    norm = math.sqrt(sum(c * c for c in q))
    if abs(norm - 1.0) > 1e-6:
        msg_ = f"{what} orientation norm = {norm:.6g}: must be a unit quaternion"
        raise MeasurementError(msg_)
    return quaternion_to_yaw(*q)


def truth_from_msg(msg: Any, vehicle: str, dt: float, six_dof: bool = False) -> tuple[int, NDArray[np.float64]]:
    """(k, state (4,)) from a truth Odometry; gamma comes back in (-pi, pi] (see core canonical_states).

    Point mass: V is twist.linear.x with its sign (the core point mass may fly backwards, V < 0), gamma the yaw.
    ``six_dof`` (a scenario whose truth is not the point mass): V and gamma of the ground velocity twist.linear
    (east, north), the floats the in-process truth reports."""
    what = f"truth of {vehicle}"
    _frame(msg.header.frame_id, topics.WORLD_FRAME, f"{what} header.frame_id")
    _frame(msg.child_frame_id, topics.body_frame(vehicle), f"{what} child_frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    p = msg.pose.pose.position
    x, y = _finite(p.x, f"{what} position.x"), _finite(p.y, f"{what} position.y")
    lin = msg.twist.twist.linear
    if not six_dof:
        return k, np.array([x, y, _finite(lin.x, f"{what} twist.linear.x"), _yaw(msg, what)])
    _yaw(msg, what)  # the attitude: a unit quaternion too
    ve, vn = _finite(lin.x, f"{what} twist.linear.x"), _finite(lin.y, f"{what} twist.linear.y")
    return k, np.array([x, y, math.hypot(vn, ve), canonical_yaw(math.atan2(vn, ve))])


def track_orientation(msg: Any, six_dof: bool = False) -> tuple[float, float, float, float]:
    """The yaw quaternion (x, y, z, w) of a checked truth Odometry's ground track (what a follower's nav carries):
    the orientation itself for the point mass, that of the ground velocity's direction for a 6-DOF truth."""
    if not six_dof:
        o = msg.pose.pose.orientation
        return (o.x, o.y, o.z, o.w)
    lin = msg.twist.twist.linear
    return yaw_to_quaternion(math.atan2(lin.y, lin.x))


def truth_pose_from_msg(msg: Any, vehicle: str, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, pose (10,)) of a 6-DOF truth Odometry, the columns of core ``truth.POSE_COLUMNS`` (altitude; roll,
    pitch, yaw from the quaternion; body rates; ground velocity east, north, up)."""
    what = f"truth of {vehicle}"
    k, _ = truth_from_msg(msg, vehicle, dt, six_dof=True)
    o, t = msg.pose.pose.orientation, msg.twist.twist
    values = (msg.pose.pose.position.z, t.angular.x, t.angular.y, t.angular.z, t.linear.z)
    names = ("position.z", "twist.angular.x", "twist.angular.y", "twist.angular.z", "twist.linear.z")
    z, p, q, r, vu = (_finite(v, f"{what} {n}") for v, n in zip(values, names))
    roll, pitch, yaw = quaternion_to_euler(o.x, o.y, o.z, o.w)
    return k, np.array([z, roll, pitch, yaw, p, q, r, t.linear.x, t.linear.y, vu])


# --- own navigation: speed and heading only ----------------------------------------------------------

def nav_to_msg(new: MessageFactory, follower: str, k: int, dt: float, speed: float,
               orientation: tuple[float, float, float, float]) -> Any:
    """Own-motion sensor of a follower: twist.linear.x = V [m/s], orientation = heading; position unused (0)."""
    msg = new(ODOMETRY)
    msg.header.stamp = stamp_of(new, k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = topics.body_frame(follower)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(c) for c in orientation)
    msg.twist.twist.linear.x = float(speed)
    return msg


def nav_from_msg(msg: Any, follower: str, dt: float) -> tuple[int, NDArray[np.float64]]:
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


def polar_to_msg(new: MessageFactory, k: int, dt: float, others: Sequence[str], polar: NDArray[np.float64]) -> Any:
    """Polar measurements (M, 4) [rho, lambda, rho_dot, lambda_dot] (NaN = not measured) as JointState.

    position = [rho (m), lambda (rad)] per vehicle, velocity = their rates (NaN when not measured);
    lambda is an angle in the world frame. A lost measurement is NaN in position and velocity.
    """
    msg = new(JOINT_STATE)
    msg.header.stamp = stamp_of(new, k, dt)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.name = polar_names(others)
    p = np.asarray(polar, dtype=np.float64)
    msg.position = np.ascontiguousarray(p[:, :2]).reshape(-1)
    msg.velocity = np.ascontiguousarray(p[:, 2:4]).reshape(-1)
    return msg


def polar_rows_from_msg(msg: Any, follower: str, others: Sequence[str], dt: float) -> tuple[int, NDArray[np.float64]]:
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


def polar_from_msg(msg: Any, follower: str, others: Sequence[str],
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

def accel_to_msg(new: MessageFactory, vehicle: str, k: int, dt: float, command: NDArray[np.float64]) -> Any:
    """Command [a_T, a_N] [m/s^2] of step k: accel.linear.x = a_T, accel.linear.y = a_N, body frame."""
    msg = new(ACCEL_STAMPED)
    msg.header.stamp = stamp_of(new, k, dt)
    msg.header.frame_id = topics.body_frame(vehicle)
    msg.accel.linear.x = float(command[0])
    msg.accel.linear.y = float(command[1])
    return msg


def accel_from_msg(msg: Any, vehicle: str, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(k, command (2,)) from a vehicle's AccelStamped."""
    what = f"cmd_accel of {vehicle}"
    _frame(msg.header.frame_id, topics.body_frame(vehicle), f"{what} header.frame_id")
    k = step_of(msg.header.stamp, dt, f"{what} stamp")
    a = msg.accel.linear
    return k, np.array([_finite(a.x, f"{what} accel.linear.x"), _finite(a.y, f"{what} accel.linear.y")])


# --- intents: trajectory_msgs/MultiDOFJointTrajectory ------------------------------------------------

def intent_to_msg(new: MessageFactory, vehicle: str, k: int, dt: float, accel: NDArray[np.float64]) -> Any:
    """Planned [a_T, a_N] (n, 2) from t_k: points[i].accelerations[0].linear.x/y, time_from_start = i dt;
    transforms and velocities stay empty."""
    msg = new(INTENT)
    msg.header.stamp = stamp_of(new, k, dt)
    msg.header.frame_id = topics.body_frame(vehicle)
    msg.joint_names = [vehicle]
    step = dt_ns(dt)
    a = np.asarray(accel, dtype=np.float64)
    points = []
    for i in range(a.shape[0]):
        p = new("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint")
        acc = new("geometry_msgs/msg/Twist")
        acc.linear.x = float(a[i, 0])
        acc.linear.y = float(a[i, 1])
        p.accelerations = [acc]
        p.time_from_start = _time(new, "builtin_interfaces/msg/Duration", i * step)
        points.append(p)
    msg.points = points
    return msg


class IntentPoints(NamedTuple):
    """An intent's points as read from it: time_from_start [ns] (n,), accelerations[0].linear (x, y) [m/s^2]
    (n, 2) (NaN where a point has none), and whether each point has an acceleration (n,)."""

    time_ns: NDArray[np.int64]
    accel: NDArray[np.float64]
    has_accel: NDArray[np.bool_]


def intent_from_msg(msg: Any, vehicle: str, dt: float, accel_limit: float) -> tuple[int, Intent]:
    """(k, Intent) from a vehicle's intent; refuses another frame or joint, uneven times, |a| > accel_limit."""
    pts = msg.points
    has = np.array([len(p.accelerations) > 0 for p in pts], dtype=bool)
    acc = np.array([(p.accelerations[0].linear.x, p.accelerations[0].linear.y) if len(p.accelerations)
                    else (math.nan, math.nan) for p in pts], dtype=np.float64).reshape(-1, 2)
    times = np.array([time_ns(p.time_from_start) for p in pts], dtype=np.int64)
    return intent_checked(msg.header.frame_id, list(msg.joint_names), msg.header.stamp,
                          IntentPoints(times, acc, has), vehicle, dt, accel_limit)


def intent_checked(frame: str, joints: list[str], stamp: Any, points: IntentPoints, vehicle: str, dt: float,
                   accel_limit: float) -> tuple[int, Intent]:
    """The checks of an intent on the fields read from it (a message or its CDR bytes); the first point that fails
    is named, by the first of its checks that fails (time_from_start, an acceleration, x finite, y finite)."""
    what = f"intent of {vehicle}"
    _frame(frame, topics.body_frame(vehicle), f"{what} header.frame_id")
    if joints != [vehicle]:
        msg_ = f"{what} joint_names = {joints}: must be [{vehicle!r}]"
        raise MeasurementError(msg_)
    k = step_of(stamp, dt, f"{what} stamp")
    n = points.time_ns.shape[0]
    if n == 0:
        msg_ = f"{what}: no points"
        raise MeasurementError(msg_)
    step = dt_ns(dt)
    bad_time = np.abs(points.time_ns - np.arange(n, dtype=np.int64) * step) > STAMP_TOLERANCE_NS
    infinite = ~np.isfinite(points.accel)
    bad = bad_time | ~points.has_accel | infinite.any(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        if bad_time[i]:
            msg_ = (f"{what} points[{i}].time_from_start = {points.time_ns[i] * 1e-9:.9f} s: "
                    f"must be {i} dt = {i * dt:g} s")
        elif not points.has_accel[i]:
            msg_ = f"{what} points[{i}]: no accelerations"
        else:
            axis = 0 if infinite[i, 0] else 1
            msg_ = (f"{what} points[{i}].accelerations[0].linear.{'xy'[axis]} = {float(points.accel[i, axis])}: "
                    "must be finite")
        raise MeasurementError(msg_)
    a = np.ascontiguousarray(points.accel, dtype=np.float64)
    peak = float(np.hypot(a[:, 0], a[:, 1]).max())
    if peak > accel_limit:
        msg_ = f"{what}: |a| = {peak:.3g} m/s^2: must be <= {accel_limit:.3g} m/s^2"
        raise MeasurementError(msg_)
    return k, Intent(k * dt, dt, a)


# --- /clock and /scenario ------------------------------------------------------------------------------

# --- formation changes: sensor_msgs/JointState of slots, in the leader frame -----------------------

def slots_to_msg(new: MessageFactory, leader: str, stamp_ns: int, slots: Mapping[str, tuple[float, float]]) -> Any:
    """A slot request (ground station -> leader) or its relay (leader -> followers) as JointState.

    name = follower names, position = rho_d [m], velocity = theta_d [rad] (theta = gamma_L - lambda);
    header.frame_id = the leader's body frame; header.stamp = the simulated time it applies from (ground station:
    0 or the past = the leader's next steps; relay: the effective step, on the grid).
    """
    msg = new(JOINT_STATE)
    msg.header.stamp = _time(new, "builtin_interfaces/msg/Time", max(int(stamp_ns), 0))
    msg.header.frame_id = topics.body_frame(leader)
    msg.name = list(slots)
    msg.position = [float(v[0]) for v in slots.values()]
    msg.velocity = [float(v[1]) for v in slots.values()]
    return msg


def slots_from_msg(msg: Any, leader: str) -> tuple[int, list[str], list[float], list[float]]:
    """(stamp [ns], names, rho_d [m], theta_d [rad]) of a slot message, as received; another frame is refused.
    The values are core ``slot_changes.validate_slots``'s to judge (against the scenario)."""
    _frame(msg.header.frame_id, topics.body_frame(leader), "slots header.frame_id")
    return (time_ns(msg.header.stamp), [str(n) for n in msg.name], [float(v) for v in msg.position],
            [float(v) for v in msg.velocity])


def clock_to_msg(new: MessageFactory, k: int, dt: float) -> Any:
    """rosgraph_msgs/Clock of step k (t_k = k dt)."""
    msg = new(CLOCK)
    msg.clock = stamp_of(new, k, dt)
    return msg


def scenario_to_msg(new: MessageFactory, text: str) -> Any:
    """std_msgs/String holding the scenario YAML text."""
    msg = new(STRING)
    msg.data = text
    return msg


# --- /diagnostics: diagnostic_msgs/DiagnosticArray ---------------------------------------------------

def fmt(value: Any) -> str:
    """A diagnostic value as text: floats with 6 significant digits, bools lower case."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def status(new: MessageFactory, name: str, hardware_id: str, level: Any, message: str,
           values: Mapping[str, Any]) -> Any:
    """DiagnosticStatus; ``level`` as the library spells it (rclpy: DiagnosticStatus.OK, a byte)."""
    st = new("diagnostic_msgs/msg/DiagnosticStatus")
    st.level = level
    st.name = name
    st.hardware_id = hardware_id
    st.message = message
    kvs = []
    for key, v in values.items():
        kv = new("diagnostic_msgs/msg/KeyValue")
        kv.key, kv.value = key, fmt(v)
        kvs.append(kv)
    st.values = kvs
    return st


def diagnostic(new: MessageFactory, k: int, dt: float, statuses: list[Any]) -> Any:
    """DiagnosticArray stamped with the simulated time t_k (k < 0: zero)."""
    arr = new(DIAGNOSTIC_ARRAY)
    arr.header.stamp = stamp_of(new, max(k, 0), dt)
    arr.status = statuses
    return arr


def is_ready_status(st: Any) -> bool:
    """A DiagnosticStatus that says its node has all its connections (key READY_KEY = 'true')."""
    return any(kv.key == READY_KEY and kv.value == "true" for kv in st.values)
