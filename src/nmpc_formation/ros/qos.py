"""QoS profiles of every topic as rclpy profiles: ``interfaces.qos`` (the one place they are defined) converted.

See ``interfaces.qos`` for what each profile is for, and docs/ros.md for the interface table.
"""

from __future__ import annotations

from typing import Any

from ..interfaces import qos as _spec
from ..interfaces.qos import SENSOR_READER_DEPTH
from ..interfaces.rclpy_adapter import qos_profile

__all__ = ["STATE", "STATE_READER", "COMMAND", "COMMAND_READER", "INTENT", "INTENT_READER", "SLOTS", "CLOCK",
           "CLOCK_READER", "SCENARIO", "DIAGNOSTICS",
           "VIZ", "VIZ_READER", "TF", "sensor", "sensor_reader", "SENSOR_READER_DEPTH"]

STATE = qos_profile(_spec.STATE)
STATE_READER = qos_profile(_spec.STATE_READER)
COMMAND = qos_profile(_spec.COMMAND)
COMMAND_READER = qos_profile(_spec.COMMAND_READER)
INTENT = qos_profile(_spec.INTENT)
INTENT_READER = qos_profile(_spec.INTENT_READER)
SLOTS = qos_profile(_spec.SLOTS)
CLOCK = qos_profile(_spec.CLOCK)
CLOCK_READER = qos_profile(_spec.CLOCK_READER)
SCENARIO = qos_profile(_spec.SCENARIO)
DIAGNOSTICS = qos_profile(_spec.DIAGNOSTICS)
VIZ = qos_profile(_spec.VIZ)
VIZ_READER = qos_profile(_spec.VIZ_READER)
TF = qos_profile(_spec.TF)


def sensor(lockstep: bool) -> Any:
    """Sensor topics (nav, polar): RELIABLE in lockstep, BEST_EFFORT depth 1 in realtime."""
    return qos_profile(_spec.sensor(lockstep))


def sensor_reader(lockstep: bool) -> Any:
    """A follower's subscription to its sensors: ``sensor(lockstep)``'s reliability, SENSOR_READER_DEPTH deep
    (lockstep: interfaces.qos.LOCKSTEP_SENSOR_READER_DEPTH)."""
    return qos_profile(_spec.sensor_reader(lockstep))
