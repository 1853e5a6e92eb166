"""QoS between rclpy and rosbags: what a publisher offered, and what to subscribe or replay with."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

__all__ = ["to_bag_qos", "subscription_qos", "replay_qos"]

_INF_NS = 2**63 - 1


def _enum(cls: Any, value: int) -> Any:
    try:
        return cls(int(value))
    except ValueError:
        return cls.UNKNOWN


def _time(d: Any) -> QosTime:
    ns = int(d.nanoseconds)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def to_bag_qos(profile: Any) -> Qos:
    """rclpy QoSProfile (as get_publishers_info_by_topic gives it) -> rosbags Qos (same enum values)."""
    return Qos(_enum(QosHistory, profile.history), int(profile.depth), _enum(QosReliability, profile.reliability),
               _enum(QosDurability, profile.durability), _time(profile.deadline), _time(profile.lifespan),
               _enum(QosLiveliness, profile.liveliness), _time(profile.liveliness_lease_duration),
               bool(profile.avoid_ros_namespace_conventions))


def subscription_qos(offered: Sequence[Qos], depth: int) -> Any:
    """A profile that matches every offered one and loses nothing they can deliver: RELIABLE when all
    publishers are, TRANSIENT_LOCAL when all are (to get their history), KEEP_LAST ``depth``."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = bool(offered) and all(q.reliability == QosReliability.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def replay_qos(offered: Sequence[Qos], depth: int) -> Any:
    """Publisher profile for replaying a topic: the recorded reliability and durability; a latched
    topic keeps its recorded depth (late joiners get what they would have got), others ``depth``."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    q = offered[0] if offered else None
    best_effort = q is not None and q.reliability == QosReliability.BEST_EFFORT
    latched = q is not None and q.durability == QosDurability.TRANSIENT_LOCAL
    d = max(int(q.depth), 1) if (latched and q is not None and q.history == QosHistory.KEEP_LAST) else depth
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=d,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
