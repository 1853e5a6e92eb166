"""The live view on the Foxglove WebSocket protocol (the official ``foxglove-sdk``), for a machine without ROS.

``FoxgloveScene`` serves, on ws://host:port (subprotocol ``foxglove.sdk.v1``):

- ``/viz/scene`` (foxglove.SceneUpdate, protobuf): one SceneEntity per vehicle, id = its name, frame ``world``:
  an arrow along its velocity, its label (name and active mode), its R_c circle and, for a follower, its
  slot (sphere and "slot F1"), its predicted path and its radio links (one line each, coloured by state);
- ``/viz/tf`` (foxglove.FrameTransforms): world -> <v>/base_link;
- JSON copies of the series the layout plots, under the ROS topic names and field paths (so that
  ``config/foxglove/formation.json`` works on either connection): ``/viz/<F>/output_error``
  (``vector.x/y/z``), ``/viz/<F>/leader_accel_estimate`` and ``/<leader>/cmd_accel`` (``accel.linear.x/y``),
  and ``/diagnostics`` (the followers' statuses: ``status[].name``, ``values[].key/value``).

Every message is logged with log_time = its simulated time t_k [ns]. Sizes are metres, as in ``scene_msgs``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import foxglove
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from ..core.scene import LINK_COLOURS, Scene, circle
from ..core.world import yaw_to_quaternion
from . import topics
from .codec import dt_ns

__all__ = ["SCENE_TOPIC", "TF_TOPIC", "scene_update", "frame_transforms", "stamp_json", "FoxgloveScene"]

SCENE_TOPIC = "/viz/scene"
TF_TOPIC = "/viz/tf"


def _colour(rgba: Sequence[float]) -> Color:
    return Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _pose(x: float, y: float, yaw: float = 0.0) -> Pose:
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return Pose(position=Vector3(x=float(x), y=float(y), z=0.0), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def _timestamp(ns: int) -> Timestamp:
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _line(points: Any, rgba: Sequence[float], thickness: float = 0.6) -> LinePrimitive:
    return LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose(0.0, 0.0), thickness=thickness,
                         points=[Point3(x=float(p[0]), y=float(p[1]), z=0.0) for p in points], color=_colour(rgba))


def scene_update(scene: Scene, dt: float) -> SceneUpdate:
    """foxglove.SceneUpdate of a scene: one entity per vehicle (see the module docstring); dt [s] of the run."""
    ts = _timestamp(scene.k * dt_ns(dt))
    index = {n: i for i, n in enumerate(scene.names)}
    entities = []
    for i, name in enumerate(scene.names):
        x, y, _, g = (float(v) for v in scene.states[i])
        rgba = scene.colour(i)  # an intruder's its own (core.scene.INTRUDER_COLOUR)
        texts = [TextPrimitive(pose=_pose(x, y + 12.0), billboard=True, font_size=14.0, scale_invariant=True,
                               color=_colour(rgba), text=scene.label(i))]
        lines = [_line(circle(scene.states[i, :2], scene.collision_radius, scene.circle_points), (*rgba[:3], 0.45))]
        spheres = []
        if name in scene.slots:
            sx, sy = (float(v) for v in scene.slots[name])
            spheres.append(SpherePrimitive(pose=_pose(sx, sy), size=Vector3(x=5.0, y=5.0, z=5.0),
                                           color=_colour((*rgba[:3], 0.6))))
            texts.append(TextPrimitive(pose=_pose(sx, sy - 9.0), billboard=True, font_size=12.0,
                                       scale_invariant=True, color=_colour(rgba), text=f"slot {name}"))
        if name in scene.paths:
            lines.append(_line(scene.paths[name], rgba))
        for link in scene.links:
            if link.follower == name:
                b = scene.states[index[link.other], :2]
                lines.append(_line(((x, y), (float(b[0]), float(b[1]))), LINK_COLOURS[link.state], 0.3))
        entities.append(SceneEntity(
            timestamp=ts, frame_id=topics.WORLD_FRAME, id=name,
            arrows=[ArrowPrimitive(pose=_pose(x, y, g), shaft_length=9.0, shaft_diameter=2.0, head_length=5.0,
                                   head_diameter=4.0, color=_colour(rgba))],
            spheres=spheres, lines=lines, texts=texts))
    return SceneUpdate(entities=entities)


def frame_transforms(scene: Scene, dt: float) -> FrameTransforms:
    """foxglove.FrameTransforms world -> <v>/base_link of every vehicle at t_k."""
    ts = _timestamp(scene.k * dt_ns(dt))
    out = []
    for i, name in enumerate(scene.names):
        qx, qy, qz, qw = yaw_to_quaternion(float(scene.states[i, 3]))
        out.append(FrameTransform(timestamp=ts, parent_frame_id=topics.WORLD_FRAME,
                                  child_frame_id=topics.body_frame(name),
                                  translation=Vector3(x=float(scene.states[i, 0]), y=float(scene.states[i, 1]), z=0.0),
                                  rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)))
    return FrameTransforms(transforms=out)


def stamp_json(ns: int, frame: str) -> dict[str, Any]:
    """A std_msgs/Header as JSON (``stamp.sec``, ``stamp.nanosec``, ``frame_id``)."""
    return {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}, "frame_id": frame}


class FoxgloveScene:
    """A Foxglove WebSocket server in its own context (``foxglove.start_server``); ``port`` is the bound one."""

    def __init__(self, host: str, port: int, followers: Sequence[str], leader: str, dt: float) -> None:
        self.dt = dt
        self.context = foxglove.Context()
        self.server = foxglove.start_server(name="nmpc_formation viz", host=host, port=port, context=self.context)
        self.port = int(self.server.port)
        self.scene_ch = SceneUpdateChannel(SCENE_TOPIC, context=self.context)
        self.tf_ch = FrameTransformsChannel(TF_TOPIC, context=self.context)
        self.json: dict[str, foxglove.Channel] = {}
        for f in followers:
            for topic in (topics.viz_output_error(f), topics.viz_leader_estimate(f)):
                self.json[topic] = foxglove.Channel(topic, context=self.context)
        for topic in (topics.cmd_accel(leader), topics.DIAGNOSTICS):
            self.json[topic] = foxglove.Channel(topic, context=self.context)

    def publish_scene(self, scene: Scene) -> None:
        """Log the scene and the frame transforms at t_k."""
        t = scene.k * dt_ns(self.dt)
        self.scene_ch.log(scene_update(scene, self.dt), log_time=t)
        self.tf_ch.log(frame_transforms(scene, self.dt), log_time=t)

    def publish_output_error(self, follower: str, k: int, errors: Sequence[float]) -> None:
        """``/viz/<F>/output_error`` as JSON: vector.x = rho_d - rho [m], .y = theta_d - theta [deg], .z slot [m]."""
        t = k * dt_ns(self.dt)
        self.json[topics.viz_output_error(follower)].log(
            {"header": stamp_json(t, topics.WORLD_FRAME),
             "vector": {"x": float(errors[0]), "y": math.degrees(float(errors[1])), "z": float(errors[2])}}, log_time=t)

    def publish_accel(self, topic: str, frame: str, k: int, a_t: float, a_n: float) -> None:
        """An AccelStamped as JSON (``accel.linear.x`` = a_T, ``.y`` = a_N [m/s^2]) on ``topic``."""
        t = k * dt_ns(self.dt)
        self.json[topic].log({"header": stamp_json(t, frame),
                              "accel": {"linear": {"x": float(a_t), "y": float(a_n), "z": 0.0}}}, log_time=t)

    def publish_status(self, k: int, name: str, values: Mapping[str, str]) -> None:
        """One follower's /diagnostics status as JSON (the fields the layout's message paths read)."""
        t = k * dt_ns(self.dt)
        self.json[topics.DIAGNOSTICS].log(
            {"header": stamp_json(t, ""), "status": [{"name": name, "values": [
                {"key": key, "value": v} for key, v in values.items()]}]}, log_time=t)

    def close(self) -> None:
        self.server.stop()
