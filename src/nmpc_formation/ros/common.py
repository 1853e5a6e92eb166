"""Helpers every node shares: /diagnostics statuses, the ready report, one-line fatal errors, wall time,
the refusal counts per input and reason and the JSON file a node leaves them in at exit."""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from ..core.errors import MeasurementError
from ..core.step_clock import StepClock
from ..interfaces import codec
from ..interfaces.codec import READY_KEY, fmt, is_ready_status
from ..interfaces.rclpy_adapter import RCLPY, sequence_number  # (sequence_number: of every node's MessageInfo)

__all__ = ["diagnostic", "status", "fatal", "wall", "READY_KEY", "is_ready_status", "fmt", "sequence_number",
           "Refusals", "StepRefused", "offer_step", "write_json", "LogThrottle", "while_up"]

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def wall() -> float:
    """Monotonic wall time [s] (timeouts, latency)."""
    return time.monotonic()


def while_up(node: Any, work: Callable[[], None]) -> None:
    """A timer's ``work``, skipped once ``node``'s context is shut down (SIGINT at the end of a run) and quiet if it
    shuts down meanwhile: a publish then raises RCLError on the invalid context, which the EventsExecutor logs as
    "[FATAL] Exception in 'timers' callback" and rclpy.spin leaves with (issue 25). While rclpy runs, an error
    still raises."""
    if not node.context.ok():
        return
    try:
        work()
    except Exception:
        if node.context.ok():
            raise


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


class Refusals:
    """What a node refused, per input (``clock``, ``truth:F1``, ...) and reason code: for /diagnostics and its
    final report (the launcher lists every refusal of every node from these reports)."""

    def __init__(self) -> None:
        self.by_input: dict[str, dict[str, int]] = {}

    def count(self, what: str, reason: str) -> int:
        """Count one refusal; returns the total so far (for the log line)."""
        per = self.by_input.setdefault(what, {})
        per[reason] = per.get(reason, 0) + 1
        return self.total

    @property
    def total(self) -> int:
        return sum(sum(per.values()) for per in self.by_input.values())

    def as_dict(self) -> dict[str, dict[str, int]]:
        return {k: dict(sorted(v.items())) for k, v in sorted(self.by_input.items())}

    def diagnostic_values(self) -> dict[str, int]:
        """``refused_<input>_<reason>`` keys (':' as '_'), one per nonzero count."""
        return {f"refused_{what.replace(':', '_')}_{why}": n for what, per in sorted(self.by_input.items())
                for why, n in sorted(per.items())}


def offer_step(clock: StepClock, k: int, seq: int | None) -> None:
    """``clock.offer(k, seq)``; a message it does not believe raises ``StepRefused`` (the StepClock's sentence,
    and the code the node counts it under: ``went_back``, ``not_the_source`` or ``unconfirmed_jump``)."""
    before = (clock.stats.refused_back, clock.stats.refused_source, clock.stats.refused_jump)
    try:
        clock.offer(k, seq)
    except MeasurementError as exc:
        after = (clock.stats.refused_back, clock.stats.refused_source, clock.stats.refused_jump)
        reason = next((r for r, b, a in zip(("went_back", "not_the_source", "unconfirmed_jump"), before, after)
                       if a > b), "refused")
        raise StepRefused(reason, str(exc)) from exc


class StepRefused(MeasurementError):
    """A step stamp the StepClock did not believe; ``reason`` is the code the node counts."""

    def __init__(self, reason: str, text: str) -> None:
        super().__init__(text)
        self.reason = reason


def write_json(path: str | Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` as JSON to ``path`` atomically (a reader never sees half a file)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(data), encoding="utf-8")
    tmp.replace(p)


class LogThrottle:
    """At most one log line per key per ``period_s`` of wall time, decided before anything is formatted.

    rclpy's ``throttle_duration_sec`` costs about 0.4 ms a call on this machine even when it prints nothing (it
    looks up the caller's frame every time): with one such call per refused message, a flood of 1000 messages a
    second took 40 % of a core per topic in logging alone (issue 10 item 4)."""

    def __init__(self, period_s: float = 5.0) -> None:
        self.period_s = period_s
        self._next: dict[str, float] = {}

    def due(self, key: str) -> bool:
        now = time.monotonic()
        if now < self._next.get(key, -math.inf):
            return False
        self._next[key] = now + self.period_s
        return True


class StatusRate:
    """When a per-step /diagnostics status is due: every ``period_steps`` steps, at once when what it says (level,
    message, mode) changed since the last one, and at the last step. A status of every step was 8 % of a
    follower's CPU and most of the launcher's in lockstep (py-spy, docs/ros.md "Where a lockstep step goes")."""

    def __init__(self, period_steps: int, last_step: int) -> None:
        self.period_steps = max(int(period_steps), 1)
        self.last_step = last_step
        self._sent_k: int | None = None
        self._said: tuple[object, ...] | None = None

    def due(self, k: int, said: tuple[object, ...]) -> bool:
        """Whether to publish the status of step k saying ``said``; if so it counts as sent."""
        if (self._sent_k is not None and said == self._said and k != self.last_step
                and k - self._sent_k < self.period_steps):
            return False
        self._sent_k, self._said = k, said
        return True
