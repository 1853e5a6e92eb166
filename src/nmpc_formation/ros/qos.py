"""QoS profiles of every topic, in one place (see docs/ros.md, interface table).

State, commands and the radio link are RELIABLE. Sensor data is BEST_EFFORT in realtime (a late
sample is worth nothing) and RELIABLE in lockstep (every step must arrive; a best-effort reader
still matches it). Intents and /clock are TRANSIENT_LOCAL so that a late joiner gets the latest one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["STATE", "STATE_READER", "COMMAND", "INTENT", "INTENT_READER", "CLOCK", "SCENARIO", "DIAGNOSTICS", "sensor",
           "sensor_reader", "SENSOR_READER_DEPTH"]

_DEPTH = 10

STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
"""Truth odometry: every step, reliable."""

STATE_READER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
"""The sensor emulator's truth subscriptions: the queue is shared by every writer of the topic, so it is deep
enough that a flood of forged truth (500 messages) does not push the simulator's out before they are read."""

COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
"""cmd_accel: reliable (the simulator holds the last one when they stop)."""

INTENT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Horizon intents (the radio link): reliable, transient local (a late subscriber gets the latest)."""

INTENT_READER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""A follower's intent subscriptions: the queue is shared by every writer of the topic, so it is deep
enough that a flood of bad intents from a rogue writer does not push the true ones out before they are read."""

CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""/clock as published; rclpy's own time source subscribes best effort, which matches it."""

SCENARIO = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The scenario YAML text, latched for recorders and report tools."""

DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
"""/diagnostics: reliable, deep enough for one status per step of every follower."""


SENSOR_READER_DEPTH = 100
"""A follower's sensor readers keep this many samples: the queue is shared by every writer of the topic, so a
flood from another writer (10x the sensor rate and more) must not push the true sample of a step out before
the executor reads it; the follower itself keeps only what it needs (the newest step in realtime)."""


def sensor_reader(lockstep: bool) -> QoSProfile:
    """A follower's subscription to its sensors: ``sensor(lockstep)``'s reliability, SENSOR_READER_DEPTH deep."""
    w = sensor(lockstep)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SENSOR_READER_DEPTH, reliability=w.reliability,
                      durability=w.durability)


def sensor(lockstep: bool) -> QoSProfile:
    """Sensor topics (nav, polar): RELIABLE in lockstep, BEST_EFFORT depth 1 in realtime."""
    if lockstep:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
