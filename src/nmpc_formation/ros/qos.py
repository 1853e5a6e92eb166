"""QoS profiles of every topic, in one place (see docs/ros.md, interface table).

State, commands and the radio link are RELIABLE. Sensor data is BEST_EFFORT in realtime (a late
sample is worth nothing) and RELIABLE in lockstep (every step must arrive; a best-effort reader
still matches it). Intents and /clock are TRANSIENT_LOCAL so that a late joiner gets the latest one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["STATE", "STATE_READER", "COMMAND", "INTENT", "INTENT_READER", "CLOCK", "SCENARIO", "DIAGNOSTICS", "sensor"]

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


def sensor(lockstep: bool) -> QoSProfile:
    """Sensor topics (nav, polar): RELIABLE in lockstep, BEST_EFFORT depth 1 in realtime."""
    if lockstep:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
