"""The live view's messages from a core ``Scene``: visualization_msgs/MarkerArray, nav_msgs/Path, tf2_msgs/TFMessage,
and the per-follower series the Foxglove layout plots (rclpy and rosbags alike, through a ``MessageFactory``).

Every marker is in the ``world`` frame (topics.WORLD_FRAME), stamped with the scene's simulated time t_k, and
has a fixed (namespace, id), so each publication replaces the last (lifetime 0). Namespaces: ``vehicles`` (an
arrow along the velocity), ``labels`` (name and active mode), ``slots`` and ``slot_labels`` (a sphere and
"slot F1" per follower), ``collision_radius`` (R_c circle around every vehicle), ``predicted_paths`` (each
follower's plan flown from its true state; DELETE when it has none) and ``links`` (one line per radio link,
coloured by state: core ``scene.LINK_COLOURS``). Sizes are metres.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.scene import LINK_COLOURS, Scene, circle, vehicle_colour
from ..core.world import yaw_to_quaternion
from . import topics
from .codec import MessageFactory, dt_ns

__all__ = ["MARKER_ARRAY", "PATH", "TF_MESSAGE", "VECTOR3_STAMPED", "ACCEL_STAMPED", "ARROW", "SPHERE",
           "LINE_STRIP", "LINE_LIST", "TEXT", "ADD", "DELETE", "NAMESPACES", "markers_to_msg", "path_to_msg",
           "path_of", "pose_stamped", "pose_cdr", "path_cdr",
           "tf_to_msg", "output_error_to_msg", "estimate_to_msg", "time_of"]

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
PATH = "nav_msgs/msg/Path"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
ACCEL_STAMPED = "geometry_msgs/msg/AccelStamped"

ARROW, SPHERE, LINE_STRIP, LINE_LIST, TEXT = 0, 2, 4, 5, 9
"""visualization_msgs/Marker types used (ARROW, SPHERE, LINE_STRIP, LINE_LIST, TEXT_VIEW_FACING)."""
ADD, DELETE = 0, 2
"""visualization_msgs/Marker actions."""

NAMESPACES = ("vehicles", "labels", "slots", "slot_labels", "collision_radius", "predicted_paths", "links")

_ARROW_M = (14.0, 4.0, 4.0)  # length, shaft and head width [m]
_SLOT_M = 5.0
_TEXT_M = 7.0
_LINE_M = 0.6


def time_of(new: MessageFactory, ns: int) -> Any:
    """builtin_interfaces/Time of ``ns`` integer nanoseconds."""
    t = new("builtin_interfaces/msg/Time")
    t.sec, t.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return t


def _point(new: MessageFactory, x: float, y: float, z: float = 0.0) -> Any:
    p = new("geometry_msgs/msg/Point")
    p.x, p.y, p.z = float(x), float(y), float(z)
    return p


def _colour(new: MessageFactory, rgba: Sequence[float]) -> Any:
    c = new("std_msgs/msg/ColorRGBA")
    c.r, c.g, c.b, c.a = (float(v) for v in rgba)
    return c


def _marker(new: MessageFactory, stamp: Any, ns: str, mid: int, kind: int, rgba: Sequence[float],
            scale: Sequence[float], x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> Any:
    m = new("visualization_msgs/msg/Marker")
    m.header.stamp = stamp
    m.header.frame_id = topics.WORLD_FRAME
    m.ns, m.id, m.type, m.action = ns, int(mid), kind, ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), 0.0
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(yaw)
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
    m.color = _colour(new, rgba)
    return m


def _line(new: MessageFactory, stamp: Any, ns: str, mid: int, rgba: Sequence[float],
          pts: NDArray[np.float64]) -> Any:
    m = _marker(new, stamp, ns, mid, LINE_STRIP, rgba, (_LINE_M, 0.0, 0.0))
    m.points = [_point(new, p[0], p[1]) for p in pts]
    return m


_RINGS: dict[tuple[int, float, int], list[Any]] = {}


def _ring(new: MessageFactory, radius: float, n: int) -> list[Any]:
    """The points of an R_c circle around the origin, made once per factory, radius and n (shared by every
    message: do not modify them)."""
    key = (id(new), float(radius), int(n))
    pts = _RINGS.get(key)
    if pts is None:
        pts = _RINGS[key] = [_point(new, p[0], p[1]) for p in circle(np.zeros(2), radius, n)]
    return pts


def markers_to_msg(new: MessageFactory, scene: Scene, dt: float) -> Any:
    """visualization_msgs/MarkerArray of a scene (namespaces and ids in the module docstring); dt [s] of the run."""
    stamp = time_of(new, scene.k * dt_ns(dt))
    index = {n: i for i, n in enumerate(scene.names)}
    out = []
    for i in range(len(scene.names)):
        x, y, _, g = (float(v) for v in scene.states[i])
        rgba = scene.colour(i)  # an intruder's its own (core.scene.INTRUDER_COLOUR)
        out.append(_marker(new, stamp, "vehicles", i, ARROW, rgba, _ARROW_M, x, y, g))
        label = _marker(new, stamp, "labels", i, TEXT, rgba, (0.0, 0.0, _TEXT_M), x, y + 12.0)
        label.text = scene.label(i)
        out.append(label)
        faded = (*rgba[:3], 0.45)
        ring = _marker(new, stamp, "collision_radius", i, LINE_STRIP, faded, (_LINE_M, 0.0, 0.0), x, y)
        ring.points = _ring(new, scene.collision_radius, scene.circle_points)  # around the pose: built once
        out.append(ring)
    for f, p in scene.slots.items():
        i = index[f]
        rgba = vehicle_colour(i)
        out.append(_marker(new, stamp, "slots", i, SPHERE, (*rgba[:3], 0.6), (_SLOT_M,) * 3, p[0], p[1]))
        text = _marker(new, stamp, "slot_labels", i, TEXT, rgba, (0.0, 0.0, _TEXT_M * 0.8), p[0], p[1] - 9.0)
        text.text = f"slot {f}"
        out.append(text)
    for f in scene.slots:
        i = index[f]
        path = scene.paths.get(f)
        if path is None:
            gone = _marker(new, stamp, "predicted_paths", i, LINE_STRIP, vehicle_colour(i), (_LINE_M, 0.0, 0.0))
            gone.action = DELETE
            out.append(gone)
        else:
            out.append(_line(new, stamp, "predicted_paths", i, vehicle_colour(i), path))
    by_follower: dict[str, list[Any]] = {}
    for link in scene.links:
        by_follower.setdefault(link.follower, []).append(link)
    for f in scene.slots:
        i = index[f]
        m = _marker(new, stamp, "links", i, LINE_LIST, LINK_COLOURS["up"], (_LINE_M * 0.5, 0.0, 0.0))
        links = by_follower.get(f, [])
        if not links:
            m.action = DELETE
        pts, cols = [], []
        for link in links:
            a, b = scene.states[index[link.follower], :2], scene.states[index[link.other], :2]
            pts += [_point(new, a[0], a[1]), _point(new, b[0], b[1])]
            cols += [_colour(new, LINK_COLOURS[link.state])] * 2
        m.points, m.colors = pts, cols
        out.append(m)
    arr = new(MARKER_ARRAY)
    arr.markers = out
    return arr


def pose_stamped(new: MessageFactory, t_ns: int, x: float, y: float, yaw: float) -> Any:
    """geometry_msgs/PoseStamped in the world frame at t_ns [ns]: position X, Y [m], heading ``yaw`` [rad]."""
    ps = new("geometry_msgs/msg/PoseStamped")
    ps.header.stamp = time_of(new, int(t_ns))
    ps.header.frame_id = topics.WORLD_FRAME
    ps.pose.position.x, ps.pose.position.y = float(x), float(y)
    o = ps.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(float(yaw))
    return ps


def path_of(new: MessageFactory, poses: list[Any]) -> Any:
    """nav_msgs/Path in the world frame of PoseStamped messages (oldest first), stamped with the newest."""
    msg = new(PATH)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.poses = poses
    if poses:
        msg.header.stamp = poses[-1].header.stamp
    return msg


_CDR_LE = b"\x00\x01\x00\x00"  # CDR little-endian encapsulation
_WORLD = topics.WORLD_FRAME.encode() + b"\x00"


def _cdr_header(t_ns: int) -> bytes:
    """std_msgs/Header (stamp t_ns, frame 'world') at a 4-aligned offset: sec, nanosec, frame_id."""
    return struct.pack("<iII", t_ns // 1_000_000_000, t_ns % 1_000_000_000, len(_WORLD)) + _WORLD


def pose_cdr(t_ns: int, x: float, y: float, yaw: float) -> bytes:
    """One geometry_msgs/PoseStamped (world frame) as it sits in a Path's CDR poses: 80 bytes, the same at any
    index, since the poses start 8-aligned and each is a multiple of 8 long (``path_cdr``)."""
    head = _cdr_header(t_ns)
    pad = b"\x00" * (-(len(head)) % 8)
    return head + pad + struct.pack("<7d", float(x), float(y), 0.0, *yaw_to_quaternion(float(yaw)))


def path_cdr(t_ns: int, poses: bytes, count: int) -> bytes:
    """Serialized nav_msgs/Path (world frame, stamp t_ns) of ``count`` poses already encoded by ``pose_cdr``
    and joined: what rclpy's publisher takes as raw bytes, the bytes rclpy and rosbags serialise (a test)."""
    head = _cdr_header(t_ns)
    head += b"\x00" * (-len(head) % 4) + struct.pack("<I", count)
    if count and len(head) % 8:  # (4-byte encapsulation header not counted: offsets are from the payload)
        msg = "path_cdr: the poses would not start 8-aligned"
        raise AssertionError(msg)
    return _CDR_LE + head + poses


def path_to_msg(new: MessageFactory, trail: NDArray[np.float64]) -> Any:
    """nav_msgs/Path in the world frame of a vehicle's trail (n, 4) [t_ns, X (m), Y (m), gamma (rad)], oldest first:
    one PoseStamped per row, stamped with its t; the header with the newest."""
    return path_of(new, [pose_stamped(new, int(r[0]), r[1], r[2], r[3]) for r in trail])


def tf_to_msg(new: MessageFactory, scene: Scene, dt: float) -> Any:
    """tf2_msgs/TFMessage: world -> <v>/base_link of every vehicle (x along its velocity), stamped t_k."""
    stamp = time_of(new, scene.k * dt_ns(dt))
    out = []
    for i, name in enumerate(scene.names):
        tr = new("geometry_msgs/msg/TransformStamped")
        tr.header.stamp = stamp
        tr.header.frame_id = topics.WORLD_FRAME
        tr.child_frame_id = topics.body_frame(name)
        tr.transform.translation.x = float(scene.states[i, 0])
        tr.transform.translation.y = float(scene.states[i, 1])
        q = tr.transform.rotation
        q.x, q.y, q.z, q.w = yaw_to_quaternion(float(scene.states[i, 3]))
        out.append(tr)
    msg = new(TF_MESSAGE)
    msg.transforms = out
    return msg


def output_error_to_msg(new: MessageFactory, k: int, dt: float, errors: NDArray[np.float64]) -> Any:
    """geometry_msgs/Vector3Stamped of one follower's row of ``core.scene.output_errors`` at step k:
    vector.x = rho_d - rho [m], vector.y = theta_d - theta [deg], vector.z = slot error [m]."""
    msg = new(VECTOR3_STAMPED)
    msg.header.stamp = time_of(new, k * dt_ns(dt))
    msg.header.frame_id = topics.WORLD_FRAME
    msg.vector.x, msg.vector.y, msg.vector.z = float(errors[0]), math.degrees(float(errors[1])), float(errors[2])
    return msg


def estimate_to_msg(new: MessageFactory, leader: str, k: int, dt: float, a_t: float, a_n: float) -> Any:
    """geometry_msgs/AccelStamped of a follower's estimate of the leader's [a_T, a_N] (m/s^2) at step k: the fields
    and frame of the leader's own ``cmd_accel`` (the truth), so that a plot puts one over the other."""
    msg = new(ACCEL_STAMPED)
    msg.header.stamp = time_of(new, k * dt_ns(dt))
    msg.header.frame_id = topics.body_frame(leader)
    msg.accel.linear.x, msg.accel.linear.y = float(a_t), float(a_n)
    return msg
