"""Helpers every node shares: /diagnostics statuses, the ready report, one-line fatal errors, wall time."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from ..interfaces import codec
from ..interfaces.codec import READY_KEY, fmt, is_ready_status
from ..interfaces.rclpy_adapter import RCLPY

__all__ = ["diagnostic", "status", "fatal", "wall", "READY_KEY", "is_ready_status", "fmt", "sequence_number"]

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def wall() -> float:
    """Monotonic wall time [s] (timeouts, latency)."""
    return time.monotonic()


def sequence_number(info: Any) -> int | None:
    """The writer's publication sequence number in an rclpy MessageInfo (a dict), or None when the rmw gives none.

    (rmw's RMW_MESSAGE_INFO_SEQUENCE_NUMBER_UNSUPPORTED is UINT64_MAX; 0 is never a sample's number.)"""
    seq = info.get("publication_sequence_number") if isinstance(info, Mapping) else None
    if not isinstance(seq, int) or isinstance(seq, bool) or seq <= 0 or seq >= 2**64 - 1:
        return None
    return seq


def status(name: str, hardware_id: str, level: bytes, message: str, values: Mapping[str, Any]) -> DiagnosticStatus:
    """DiagnosticStatus of rclpy (``codec.status``)."""
    st: DiagnosticStatus = codec.status(RCLPY, name, hardware_id, level, message, values)
    return st


def diagnostic(k: int, dt: float, statuses: list[DiagnosticStatus]) -> DiagnosticArray:
    """DiagnosticArray stamped with the simulated time t_k (k < 0: zero) (``codec.diagnostic``)."""
    arr: DiagnosticArray = codec.diagnostic(RCLPY, k, dt, statuses)
    return arr


def fatal(prog: str, exc: BaseException) -> None:
    """Print one line for a human and exit 2 (bad parameter, unreadable scenario)."""
    print(f"{prog}: {exc}", file=sys.stderr, flush=True)
    raise SystemExit(2)
