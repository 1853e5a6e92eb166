"""The interfaces codecs bound to rclpy messages: what the nodes call (``convert.truth_to_msg(...)`` etc.).

Thin on purpose: every format is spelled once, in ``interfaces.codec`` (and the raw intent path in
``interfaces.intent_cdr``); here the encoders get the rclpy message factory, the decoders are the codec's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.errors import MeasurementError
from ..interfaces import codec, topics
from ..interfaces.codec import (
    STAMP_TOLERANCE_NS,
    accel_from_msg,
    dt_ns,
    intent_from_msg,
    measurement_from,
    nav_from_msg,
    polar_from_msg,
    polar_names,
    polar_rows_from_msg,
    slots_from_msg,
    step_of,
    time_ns,
    track_orientation,
    truth_from_msg,
    truth_pose_from_msg,
)
from ..interfaces.intent_cdr import intent_cdr_limit, intent_from_cdr
from ..interfaces.polar_cdr import PolarCdr
from ..interfaces.rclpy_adapter import RCLPY
from ..interfaces.step_cdr import (
    accel_cdr,
    accel_view,
    clock_cdr,
    clock_view,
    intent_cdr,
    joint_state_view,
    nav_cdr,
    odometry_view,
    truth_cdr,
)

__all__ = ["polar_of", "dt_ns", "stamp_of", "step_of", "time_ns", "truth_to_msg", "truth_from_msg",
           "truth_pose_from_msg", "track_orientation", "nav_to_msg",
           "nav_from_msg", "polar_to_msg", "polar_from_msg", "polar_rows_from_msg", "polar_names", "accel_to_msg",
           "accel_from_msg", "intent_to_msg", "intent_from_msg", "intent_from_cdr", "intent_cdr_limit",
           "slots_to_msg", "slots_from_msg", "slots_from_cdr",
           "measurement_from", "STAMP_TOLERANCE_NS", "truth_cdr", "nav_cdr", "accel_cdr", "intent_cdr", "clock_cdr",
           "odometry_view", "accel_view", "joint_state_view", "clock_view", "PolarCdr"]


def polar_of(cdr: PolarCdr, data: bytes, vehicle: str, others: Any, dt: float) -> tuple[int, NDArray[np.float64]]:
    """(capture step, polar (M, 4)) of ``vehicle``'s raw polar message: read as views when it has the emulator's
    exact layout (``cdr``, its names cached), else decoded in full; a malformed one raises MeasurementError."""
    fast = cdr.decode(data)
    if fast is not None:
        return step_of(fast[0], dt, f"polar of {vehicle} stamp"), fast[1]
    return polar_rows_from_msg(joint_state_view(data, f"polar of {vehicle}"), vehicle, others, dt)


def stamp_of(k: int, dt: float) -> Any:
    """builtin_interfaces/Time of step k (``codec.stamp_of``)."""
    return codec.stamp_of(RCLPY, k, dt)


def truth_to_msg(vehicle: str, k: int, dt: float, state: NDArray[np.float64],
                 pose: NDArray[np.float64] | None = None) -> Any:
    """nav_msgs/Odometry of a true state and, for a 6-DOF truth, its pose (``codec.truth_to_msg``)."""
    return codec.truth_to_msg(RCLPY, vehicle, k, dt, state, pose)


def nav_to_msg(follower: str, k: int, dt: float, speed: float, orientation: tuple[float, float, float, float]) -> Any:
    """nav_msgs/Odometry of a follower's own motion (``codec.nav_to_msg``)."""
    return codec.nav_to_msg(RCLPY, follower, k, dt, speed, orientation)


def polar_to_msg(k: int, dt: float, others: list[str] | tuple[str, ...], polar: NDArray[np.float64]) -> Any:
    """sensor_msgs/JointState of polar measurements (``codec.polar_to_msg``)."""
    return codec.polar_to_msg(RCLPY, k, dt, others, polar)


def accel_to_msg(vehicle: str, k: int, dt: float, command: NDArray[np.float64]) -> Any:
    """geometry_msgs/AccelStamped of a command (``codec.accel_to_msg``)."""
    return codec.accel_to_msg(RCLPY, vehicle, k, dt, command)


def intent_to_msg(vehicle: str, k: int, dt: float, accel: NDArray[np.float64]) -> Any:
    """trajectory_msgs/MultiDOFJointTrajectory of a planned horizon (``codec.intent_to_msg``)."""
    return codec.intent_to_msg(RCLPY, vehicle, k, dt, accel)


def slots_to_msg(leader: str, stamp_ns: int, slots: dict[str, tuple[float, float]]) -> Any:
    """sensor_msgs/JointState of a slot request or relay (``codec.slots_to_msg``)."""
    return codec.slots_to_msg(RCLPY, leader, stamp_ns, slots)


def slots_from_cdr(data: bytes, leader: str) -> Any:
    """The sensor_msgs/JointState of a serialized slot message for ``leader`` (its size checked by the caller first,
    core ``slot_changes.check_size``); MeasurementError, one line that does not repeat the message, when the bytes
    are not one or its frame is not the leader's body frame."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    try:
        msg = deserialize_message(bytes(data), JointState)
    except RuntimeError:
        text = f"slot message of {len(data)} bytes: not a sensor_msgs/JointState"
        raise MeasurementError(text) from None
    want = topics.body_frame(leader)
    if msg.header.frame_id != want:
        text = f"slot message header.frame_id of {len(msg.header.frame_id)} characters: must be {want!r}"
        raise MeasurementError(text)
    return msg
