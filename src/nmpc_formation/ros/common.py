"""Helpers every node shares: /diagnostics statuses, the ready report, one-line fatal errors, wall time."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from . import convert

__all__ = ["diagnostic", "status", "fatal", "wall", "READY_KEY", "is_ready_status", "fmt", "sequence_number"]

READY_KEY = "ready"
"""Key of the DiagnosticStatus value that says a node has all its connections (the lockstep start)."""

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


def fmt(value: Any) -> str:
    """A diagnostic value as text: floats with 6 significant digits, bools lower case."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def status(name: str, hardware_id: str, level: bytes, message: str, values: Mapping[str, Any]) -> DiagnosticStatus:
    st = DiagnosticStatus()
    st.level = level
    st.name = name
    st.hardware_id = hardware_id
    st.message = message
    st.values = [KeyValue(key=k, value=fmt(v)) for k, v in values.items()]
    return st


def diagnostic(k: int, dt: float, statuses: list[DiagnosticStatus]) -> DiagnosticArray:
    """DiagnosticArray stamped with the simulated time t_k (k < 0: zero)."""
    arr = DiagnosticArray()
    arr.header.stamp = convert.stamp_of(max(k, 0), dt)
    arr.status = statuses
    return arr


def is_ready_status(st: DiagnosticStatus) -> bool:
    return any(kv.key == READY_KEY and kv.value == "true" for kv in st.values)


def fatal(prog: str, exc: BaseException) -> None:
    """Print one line for a human and exit 2 (bad parameter, unreadable scenario)."""
    print(f"{prog}: {exc}", file=sys.stderr, flush=True)
    raise SystemExit(2)
