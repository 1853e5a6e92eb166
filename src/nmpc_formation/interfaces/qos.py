"""QoS profiles of every topic as plain data, and the rules that derive a profile from offered ones.

State, commands and the radio link are RELIABLE. Sensor data is BEST_EFFORT in realtime (a late
sample is worth nothing) and RELIABLE in lockstep (every step must arrive; a best-effort reader
still matches it). Intents and /clock are TRANSIENT_LOCAL so that a late joiner gets the latest one.

The enum values are rmw's (and therefore rclpy's and rosbags'): the adapters convert by value
(``rclpy_adapter.qos_profile``, ``rosbags_adapter.bag_qos``). Times are integer nanoseconds, 0 = rmw's
default (no deadline, no lifespan, the default lease).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import IntEnum

__all__ = ["History", "Reliability", "Durability", "Liveliness", "QosSpec", "STATE", "STATE_READER", "COMMAND",
           "COMMAND_READER", "INTENT", "INTENT_READER", "SLOTS", "CLOCK", "CLOCK_READER", "SCENARIO", "DIAGNOSTICS",
           "VIZ", "VIZ_READER", "TF", "SENSOR_READER_DEPTH", "LOCKSTEP_SENSOR_READER_DEPTH", "sensor", "sensor_reader",
           "subscription_spec", "replay_spec"]


class History(IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class Reliability(IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Durability(IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Liveliness(IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_NODE = 2
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


@dataclass(frozen=True)
class QosSpec:
    """One QoS profile, library-neutral (the fields of rmw_qos_profile_t)."""

    history: History
    depth: int
    reliability: Reliability
    durability: Durability
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: Liveliness = Liveliness.SYSTEM_DEFAULT
    liveliness_lease_ns: int = 0
    avoid_ros_namespace_conventions: bool = False


def _keep_last(depth: int, reliability: Reliability, durability: Durability) -> QosSpec:
    return QosSpec(History.KEEP_LAST, depth, reliability, durability)


_DEPTH = 10
_R, _BE = Reliability.RELIABLE, Reliability.BEST_EFFORT
_VOL, _TL = Durability.VOLATILE, Durability.TRANSIENT_LOCAL

STATE = _keep_last(_DEPTH, _R, _VOL)
"""Truth odometry: every step, reliable."""

STATE_READER = _keep_last(500, _R, _VOL)
"""The sensor emulator's truth subscriptions: the queue is shared by every writer of the topic, so it is deep
enough that a flood of forged truth (500 messages) does not push the simulator's out before they are read."""

COMMAND = _keep_last(_DEPTH, _R, _VOL)
"""cmd_accel: reliable (the simulator holds the last one when they stop)."""

COMMAND_READER = _keep_last(500, _R, _VOL)
"""The simulator's cmd_accel subscriptions: the queue is shared by every writer of the topic, so it is deep enough
that a flood from another writer does not push a vehicle's true command out before it is read (issue 25)."""

INTENT = _keep_last(_DEPTH, _R, _TL)
"""Horizon intents (the radio link): reliable, transient local (a late subscriber gets the latest)."""

INTENT_READER = _keep_last(500, _R, _TL)
"""A follower's intent subscriptions: the queue is shared by every writer of the topic, so it is deep
enough that a flood of bad intents from a rogue writer does not push the true ones out before they are read."""

SLOTS = _keep_last(_DEPTH, _R, _TL)
"""Slot requests (ground station -> leader) and their relay (leader -> followers): reliable, transient local, so
a leader or follower that joins late still gets the last ten."""

CLOCK = _keep_last(_DEPTH, _R, _TL)
"""/clock as published; rclpy's own time source subscribes best effort, which matches it."""

CLOCK_READER = _keep_last(500, _R, _TL)
"""The leader's and the followers' /clock subscriptions: the queue is shared by every writer of /clock, so it is
deep enough that a flood (1 kHz: 10 deep was 10 ms of it) does not push the simulator's /clock of a step out
before it is read; a lost one cost a step's command (issue 25: the leader held at step 47, F1 at step 48)."""

SCENARIO = _keep_last(1, _R, _TL)
"""The scenario YAML text, latched for recorders and report tools."""

DIAGNOSTICS = _keep_last(50, _R, _VOL)
"""/diagnostics: reliable, deep enough for one status per step of every follower."""

VIZ = _keep_last(1, _R, _VOL)
"""The live view's markers, paths and series: reliable (RViz's and Foxglove's default readers match), depth 1
(a late sample is replaced by the next)."""

VIZ_READER = _keep_last(500, _BE, _VOL)
"""The viz node's readers of truth, intents and /diagnostics: best effort, so the guidance nodes' writers never
wait for its acknowledgements (it matches their reliable, and transient-local, writers); 500 deep, as it empties
them every 0.1 s (wall) instead of waking for each message and a lockstep run flies up to ~150 steps/s (100 deep
lost a third of the truth steps once lockstep got faster, issue 14)."""

TF = _keep_last(100, _R, _VOL)
"""/tf as tf2_ros' TransformBroadcaster offers it."""

SENSOR_READER_DEPTH = 100
"""A follower's sensor readers keep this many samples: the queue is shared by every writer of the topic, so a
flood from another writer (10x the sensor rate and more) must not push the true sample of a step out before
the executor reads it; the follower itself keeps only what it needs (the newest step in realtime)."""


def sensor(lockstep: bool) -> QosSpec:
    """Sensor topics (nav, polar): RELIABLE in lockstep, BEST_EFFORT depth 1 in realtime."""
    return _keep_last(_DEPTH, _R, _VOL) if lockstep else _keep_last(1, _BE, _VOL)


LOCKSTEP_SENSOR_READER_DEPTH = 1000
"""The same in lockstep, where every step's true sample must be read (a lost one is a dropout): a second of a 1 kHz
flood. 100 deep (a tenth of a second) lost a follower's true polar of a step in each of 2 lockstep 1 kHz floods
(issue 25); realtime keeps 100 (a late sample is worth nothing there, a backlog only costs reading)."""


def sensor_reader(lockstep: bool) -> QosSpec:
    """A follower's subscription to its sensors: ``sensor(lockstep)``'s reliability, SENSOR_READER_DEPTH deep
    (lockstep: LOCKSTEP_SENSOR_READER_DEPTH)."""
    return replace(sensor(lockstep), depth=LOCKSTEP_SENSOR_READER_DEPTH if lockstep else SENSOR_READER_DEPTH)


def subscription_spec(offered: Sequence[QosSpec], depth: int) -> QosSpec:
    """A profile that matches every offered one and loses nothing they can deliver: RELIABLE when all
    publishers are, TRANSIENT_LOCAL when all are (to get their history), KEEP_LAST ``depth``."""
    reliable = bool(offered) and all(q.reliability == _R for q in offered)
    latched = bool(offered) and all(q.durability == _TL for q in offered)
    return _keep_last(depth, _R if reliable else _BE, _TL if latched else _VOL)


def replay_spec(offered: Sequence[QosSpec], depth: int, live: QosSpec | None = None) -> QosSpec:
    """Publisher profile for replaying a topic: the recorded reliability and durability; others ``depth``.

    A latched (TRANSIENT_LOCAL) topic keeps the depth it had live, so that a late joiner gets what it
    would have got live (10 samples of /clock, not the last 1000): the recorded depth when the recording
    knows it (KEEP_LAST, depth > 0), else the live profile ``live`` of the topic when it is one of ours
    (DDS discovery reports a remote publisher's history as UNKNOWN, depth 0, which is what a recorder
    sees), else 1: the latest sample, what a latched topic means."""
    q = offered[0] if offered else None
    best_effort = q is not None and q.reliability == _BE
    latched = q is not None and q.durability == _TL
    d = depth
    if latched and q is not None:
        if q.history == History.KEEP_LAST and q.depth > 0:
            d = int(q.depth)
        else:
            d = max(int(live.depth), 1) if live is not None else 1
    return _keep_last(d, _BE if best_effort else _R, _TL if latched else _VOL)
