"""The follower node's bookkeeping that is not ROS: per-step solver figures, refusals, switches and their JSON
summary (the node's report). Latency is not measured here: the simulator does it (core ``step_latency``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["FollowerStats", "gate_counts", "solve_values", "safety_values"]


class FollowerStats:
    """Per-step bookkeeping of a follower run, and its JSON summary."""

    def __init__(self, steps: int) -> None:
        self.iterations = np.full(steps, -1, dtype=np.int64)
        self.solve_time = np.full(steps, np.nan)
        self.skipped_steps = 0
        self.solver_failures = 0
        self.rejected: dict[str, int] = {}
        self.received: dict[str, int] = {}
        self.refused_rows: dict[str, int] = {}
        self.refused_nav: dict[str, int] = {}
        self.sensor_dropouts = 0
        self.switches: list[dict[str, Any]] = []
        self.listening_changes = 0
        """Steps after which the set of intents listened to changed (followers out of or back in sight)."""
        self.safety_barrier_min = math.inf
        """The safety filter's worst barrier h [m] of any step so far (+inf: none checked, or the filter off)."""

    def record_safety(self, status: Any) -> None:
        """A step's core ``SafetyStatus`` (None: the filter off): the worst barrier so far."""
        if status is not None:
            self.safety_barrier_min = min(self.safety_barrier_min, float(status.barrier))

    def receive(self, kind: str) -> None:
        self.received[kind] = self.received.get(kind, 0) + 1

    def reject(self, kind: str) -> None:
        self.rejected[kind] = self.rejected.get(kind, 0) + 1

    def refuse_row(self, reason: str) -> None:
        self.refused_rows[reason] = self.refused_rows.get(reason, 0) + 1

    def refuse_nav(self, reason: str) -> None:
        self.refused_nav[reason] = self.refused_nav.get(reason, 0) + 1

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    def diag_values(self) -> dict[str, Any]:
        """The counters of the node's /diagnostics status: steps solved, rejected inputs, refused rows and nav states
        (in all and per input or reason), solver failures, dropout steps."""
        return {
            "steps_solved": int(np.count_nonzero(self.iterations >= 0)),
            "rejected_inputs": self.rejected_total, "solver_failures": self.solver_failures,
            **{f"rejected_{kind.replace(':', '_')}": n for kind, n in sorted(self.rejected.items())},
            "refused_rows": sum(self.refused_rows.values()),
            **{f"refused_rows_{reason}": n for reason, n in sorted(self.refused_rows.items())},
            "refused_nav": sum(self.refused_nav.values()),
            **{f"refused_nav_{reason}": n for reason, n in sorted(self.refused_nav.items())},
            "sensor_dropout_steps": self.sensor_dropouts,
        }

    def summary(self) -> dict[str, Any]:
        done = self.iterations >= 0
        st = self.solve_time[done] * 1e3
        out: dict[str, Any] = {
            "steps_solved": int(done.sum()),
            "iterations_mean": float(self.iterations[done].mean()) if done.any() else None,
            "iterations_max": int(self.iterations[done].max()) if done.any() else None,
            "solve_time_p50_ms": float(np.percentile(st, 50)) if st.size else None,
            "solve_time_p99_ms": float(np.percentile(st, 99)) if st.size else None,
            "skipped_steps": self.skipped_steps,
            "listening_changes": self.listening_changes,
            "solver_failures": self.solver_failures,
            "rejected_inputs": self.rejected_total,
            "rejected_by_input": dict(self.rejected),
            "received_by_input": dict(self.received),
            "refused_rows_by_reason": dict(self.refused_rows),
            "refused_nav_by_reason": dict(self.refused_nav),
            "sensor_dropout_steps": self.sensor_dropouts,
            "switches": list(self.switches),
            "iterations": self.iterations.tolist(),
            "solve_time_s": [None if math.isnan(x) else float(x) for x in self.solve_time],
        }
        return out


def solve_values(out: Any) -> dict[str, Any]:
    """The /diagnostics values of one solve (a core ``FollowerOutput``): effort, status, the leader's estimate."""
    vals: dict[str, Any] = {
        "solve_time_ms": out.result.solve_time_s * 1e3, "iterations": out.result.iterations,
        "solver_status": out.result.status, "leader_accel_source": out.sources[0],
        "est_leader_a_T_mps2": float(out.estimate[0, 0]), "est_leader_a_N_mps2": float(out.estimate[0, 1]),
        "leader_lost": out.leader_lost}
    if out.position_sigma is not None:  # the tracking filter: the leader's position uncertainty [m]
        vals["est_leader_sigma_m"] = float(out.position_sigma[0])
    return vals


def safety_values(out: Any, stats: FollowerStats) -> dict[str, Any]:
    """The safety filter's /diagnostics values after a step (a core ``FollowerOutput``; {} with the filter off):
    the counts of steps it changed, found infeasible and raised a teammate's bound at (``core.teammate_monitor``),
    whether it changed this one, this step's barrier and the worst so far [m] (+inf: nothing near)."""
    if out is None or out.safety is None:
        return {}
    return {"safety_interventions": out.safety_interventions, "safety_infeasible": out.safety_infeasible,
            "safety_raised": out.safety_raised,
            "safety_active": bool(out.safety.active), "safety_infeasible_now": bool(out.safety.infeasible),
            "safety_barrier_m": float(out.safety.barrier), "safety_barrier_min_m": stats.safety_barrier_min}


def gate_counts(tracker: Any, names: tuple[str, ...]) -> dict[str, int]:
    """Measurements the tracking filter's chi-square gate refused, and tracks it restarted, per vehicle ({} without
    a tracker)."""
    if tracker is None:
        return {}
    return {**{f"gated_{n}": int(c) for n, c in zip(names, tracker.refused)},
            **{f"track_restarts_{n}": int(c) for n, c in zip(names, tracker.restarts)}}
