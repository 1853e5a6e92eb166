"""Per-step command latency and missed deadlines, measured where both events are on one clock (no rclpy).

The simulator knows the wall time P(k) at which it published step k's truth and the wall time A(v, k) at which
vehicle v's command stamped k arrived, both on its own monotonic clock; the latency of step k for v is
A(v, k) - P(k). Every step has its own reference P(k): a simulator that published one step late does not make
later steps look late (the follower-side figure it replaces took the fastest /clock ever seen as reference).

A command of step k is, once step k has been applied (its truth advanced with whatever command was taken):

* **on time**: it arrived before step k was applied and at most ``deadline_s`` after P(k);
* **late**: it arrived before step k was applied, but more than ``deadline_s`` after P(k);
* **missing**: it had not arrived when step k was applied (it never came, or came after; a late arrival
  still has its latency recorded).

A missed deadline is a late or a missing command. Calls are made in the order the events happened (one
thread): an arrival reported after ``applied(k)`` came after step k was applied, whatever its time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ON_TIME", "LATE", "MISSING", "PENDING", "VehicleLatency", "StepLatency"]

ON_TIME, LATE, MISSING, PENDING = 0, 1, 2, -1
"""Status of a command of a step: on time, late, missing, or the step not applied (yet)."""


@dataclass(frozen=True)
class VehicleLatency:
    """One vehicle's figures over the steps applied."""

    steps: int
    """Steps applied (each had a command due)."""
    latencies_s: NDArray[np.float64]
    """A(v, k) - P(k) [s] of every command that arrived for an applied step, in step order."""
    on_time: int
    late: int
    """Arrived before the step was applied, more than the deadline after its truth."""
    missing: int
    """Not there when the step was applied."""

    @property
    def missed(self) -> int:
        """Missed deadlines: late + missing."""
        return self.late + self.missing

    def percentile_ms(self, q: float) -> float | None:
        """The q-th percentile of the latencies [ms]; None without any."""
        return float(np.percentile(self.latencies_s, q) * 1e3) if self.latencies_s.size else None

    def summary(self) -> dict[str, Any]:
        """JSON figures: latency_p50_ms, latency_p99_ms, latency_max_ms, missed_deadlines, late and missing."""
        lat = self.latencies_s
        return {"steps": self.steps, "commands_arrived": int(lat.size),
                "latency_p50_ms": self.percentile_ms(50), "latency_p99_ms": self.percentile_ms(99),
                "latency_max_ms": float(lat.max() * 1e3) if lat.size else None,
                "missed_deadlines": self.missed, "late_commands": self.late, "missing_commands": self.missing}


class StepLatency:
    """Publication, arrival and application times of every step (wall seconds, one monotonic clock)."""

    def __init__(self, names: Sequence[str], steps: int, deadline_s: float) -> None:
        if not (0.0 < deadline_s < math.inf):
            msg = f"deadline_s = {deadline_s}: must be a finite number of wall seconds > 0"
            raise ValueError(msg)
        if steps < 0:
            msg = f"steps = {steps}: must be >= 0"
            raise ValueError(msg)
        self.names = tuple(names)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.steps, self.deadline_s = int(steps), float(deadline_s)
        self.publish_s = np.full(steps + 1, np.nan)
        """P(k) [s]: wall time step k's truth was published (steps + 1 entries: the final state too)."""
        self.applied_s = np.full(steps, np.nan)
        """Wall time [s] step k was applied (its commands taken)."""
        self.arrival_s = np.full((steps, len(self.names)), np.nan)
        """A(v, k) [s]: first arrival of v's command stamped k; NaN: none."""
        self.before_apply = np.zeros((steps, len(self.names)), dtype=bool)
        """Whether that arrival came before step k was applied."""

    def published(self, k: int, t: float) -> None:
        """Step k's truth was published at wall time t [s] (the first publication counts)."""
        if 0 <= k <= self.steps and math.isnan(self.publish_s[k]):
            self.publish_s[k] = t

    def arrived(self, vehicle: str, k: int, t: float) -> bool:
        """``vehicle``'s command stamped k arrived at wall time t [s]. True when recorded: the first one of a
        published step k < steps; a second one, an unknown vehicle or a step not published are ignored."""
        i = self.index.get(vehicle)
        if i is None or not (0 <= k < self.steps) or math.isnan(self.publish_s[k]):
            return False
        if not math.isnan(self.arrival_s[k, i]):
            return False
        self.arrival_s[k, i] = t
        self.before_apply[k, i] = math.isnan(self.applied_s[k])
        return True

    def applied(self, k: int, t: float) -> None:
        """Step k was applied at wall time t [s]: arrivals from now on are too late for it."""
        if 0 <= k < self.steps and math.isnan(self.applied_s[k]):
            self.applied_s[k] = t

    def status(self) -> NDArray[np.int8]:
        """(steps, V): ON_TIME, LATE, MISSING or PENDING (step not applied) of every command."""
        lat = self.latencies_s()
        out = np.full(self.arrival_s.shape, MISSING, dtype=np.int8)
        there = self.before_apply & ~np.isnan(lat)
        out[there & (lat <= self.deadline_s)] = ON_TIME
        out[there & (lat > self.deadline_s)] = LATE
        out[np.isnan(self.applied_s)] = PENDING
        return out

    def latencies_s(self) -> NDArray[np.float64]:
        """(steps, V): A(v, k) - P(k) [s], NaN where no command of k arrived."""
        out: NDArray[np.float64] = self.arrival_s - self.publish_s[: self.steps, None]
        return out

    def vehicle(self, name: str) -> VehicleLatency:
        """The figures of ``name`` over the steps applied so far."""
        return self._vehicle(self.index[name], self.status(), self.latencies_s())

    def _vehicle(self, i: int, status: NDArray[np.int8], latencies: NDArray[np.float64]) -> VehicleLatency:
        done = ~np.isnan(self.applied_s)
        st, lat = status[done, i], latencies[done, i]
        return VehicleLatency(steps=int(done.sum()), latencies_s=lat[~np.isnan(lat)],
                              on_time=int((st == ON_TIME).sum()), late=int((st == LATE).sum()),
                              missing=int((st == MISSING).sum()))

    def summary(self, vehicles: Sequence[str] | None = None) -> dict[str, Any]:
        """JSON: the deadline [ms] and each vehicle's ``VehicleLatency.summary`` (default: every vehicle)."""
        names = self.names if vehicles is None else tuple(vehicles)
        st, lat = self.status(), self.latencies_s()
        return {"deadline_ms": self.deadline_s * 1e3, "clock": "simulator, monotonic",
                "vehicles": {n: self._vehicle(self.index[n], st, lat).summary() for n in names}}
