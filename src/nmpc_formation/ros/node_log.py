"""A node's log lines at the cost of one rcutils call, for the nodes that log while they fly a step.

rclpy's ``RcutilsLogger`` finds its caller with ``inspect.getframeinfo``, which reads the caller's source lines:
measured here (rclpy 7.1.6, this 2-core VM; ``bench/log_cost.py``, BENCHMARKS.md) 28-33 ms for a process's first
line and 0.6-2 ms for every line after, against 0.02-0.24 ms for the same line through rcutils directly. On two
cores that is latency: the leader's first line, "t = 0.0 s: intent on", made its command of step 0 arrive 102-121 ms
after the truth (deadline 100 ms; 7-15 ms with ``NodeLog``), and at a radio failure every follower logs a lost link
and a mode switch in the same step. ``NodeLog`` takes the caller from ``sys._getframe`` (no source read) and calls
rcutils as rclpy does: the same line, logger name, severity and /rosout record; ``throttle_duration_sec`` as
rclpy's (the first call logs, then at most one per period, per call site, steady time).
"""

from __future__ import annotations

import sys
from typing import Any

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.logging import LoggingSeverity

from .common import LogThrottle

__all__ = ["NodeLog"]


class NodeLog:
    """The log of rclpy node ``node`` (its logger's name): ``info``, ``warning``, ``error`` like ``get_logger()``'s."""

    def __init__(self, node: Any) -> None:
        self.name: str = node.get_logger().name
        self._throttles: dict[float, LogThrottle] = {}  # per period [s]; keyed by call site (file:line)

    def _log(self, severity: LoggingSeverity, message: str, throttle_duration_sec: float | None) -> bool:
        if not _rclpy.rclpy_logging_logger_is_enabled_for(self.name, severity):
            return False
        frame = sys._getframe(2)  # the caller of info / warning / error
        code = frame.f_code
        if throttle_duration_sec:
            gate = self._throttles.get(throttle_duration_sec)
            if gate is None:
                gate = self._throttles[throttle_duration_sec] = LogThrottle(throttle_duration_sec)
            if not gate.due(f"{code.co_filename}:{frame.f_lineno}"):
                return False
        _rclpy.rclpy_logging_rcutils_log(severity, self.name, message, code.co_name, code.co_filename, frame.f_lineno)
        return True

    def debug(self, message: str, throttle_duration_sec: float | None = None) -> bool:
        return self._log(LoggingSeverity.DEBUG, message, throttle_duration_sec)

    def info(self, message: str, throttle_duration_sec: float | None = None) -> bool:
        return self._log(LoggingSeverity.INFO, message, throttle_duration_sec)

    def warning(self, message: str, throttle_duration_sec: float | None = None) -> bool:
        return self._log(LoggingSeverity.WARN, message, throttle_duration_sec)

    def error(self, message: str, throttle_duration_sec: float | None = None) -> bool:
        return self._log(LoggingSeverity.ERROR, message, throttle_duration_sec)
