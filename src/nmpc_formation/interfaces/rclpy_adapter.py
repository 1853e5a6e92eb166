"""The rclpy side of the interfaces: message classes by type name, QoS specs as rclpy profiles, a MessageInfo's
publication sequence number.

rclpy and the message packages are imported on first use, so that this package imports without them.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from functools import cache
from typing import Any

from . import codec
from .qos import Durability, History, Liveliness, QosSpec, Reliability

__all__ = ["RCLPY", "message_class", "qos_profile", "qos_spec", "sequence_number"]


@cache
def message_class(msgtype: str) -> Any:
    """The rclpy message class of 'pkg/msg/Name' (ImportError/AttributeError when not installed)."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _new(msgtype: str) -> Any:
    return message_class(msgtype)()


RCLPY: codec.MessageFactory = _new
"""Message factory of rclpy: a default-constructed message of the type name."""


def qos_profile(spec: QosSpec) -> Any:
    """rclpy QoSProfile of a spec (same enum values; times in nanoseconds, 0 = rmw's default)."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy(int(spec.history)), depth=spec.depth,
                      reliability=ReliabilityPolicy(int(spec.reliability)),
                      durability=DurabilityPolicy(int(spec.durability)),
                      deadline=Duration(nanoseconds=spec.deadline_ns), lifespan=Duration(nanoseconds=spec.lifespan_ns),
                      liveliness=LivelinessPolicy(int(spec.liveliness)),
                      liveliness_lease_duration=Duration(nanoseconds=spec.liveliness_lease_ns),
                      avoid_ros_namespace_conventions=spec.avoid_ros_namespace_conventions)


def _enum(cls: Any, value: Any) -> Any:
    try:
        return cls(int(value))
    except ValueError:
        return cls.UNKNOWN


def qos_spec(profile: Any) -> QosSpec:
    """The spec of an rclpy QoSProfile (as get_publishers_info_by_topic gives it); unknown enum values: UNKNOWN."""
    return QosSpec(_enum(History, profile.history), int(profile.depth), _enum(Reliability, profile.reliability),
                   _enum(Durability, profile.durability), int(profile.deadline.nanoseconds),
                   int(profile.lifespan.nanoseconds), _enum(Liveliness, profile.liveliness),
                   int(profile.liveliness_lease_duration.nanoseconds), bool(profile.avoid_ros_namespace_conventions))


def sequence_number(info: Any) -> int | None:
    """The writer's publication sequence number in an rclpy MessageInfo (a dict), or None when the rmw gives none.

    (rmw's RMW_MESSAGE_INFO_SEQUENCE_NUMBER_UNSUPPORTED is UINT64_MAX; 0 is never a sample's number.)"""
    seq = info.get("publication_sequence_number") if isinstance(info, Mapping) else None
    if not isinstance(seq, int) or isinstance(seq, bool) or seq <= 0 or seq >= 2**64 - 1:
        return None
    return seq
