"""The paper's missions flown with a peer as every follower's solver (bench-only wrapper, no core change).

``fly_with`` replaces ``NmpcSolver.solve`` for one ``run_scenario`` call, as ``solver_bench`` does for its
capture: each follower step hands the same ``Problem``, kernel parameters, per-vehicle radii and shifted
warm start to the peer, projects its inputs onto |u| <= u_max, and returns a ``SolveResult`` whose
predicted states are our kernels' rollout of those inputs (what the follower uses for its estimator).
With 'SQP_RTI' a follower step is one Gauss-Newton QP from the shifted previous solution: real-time
iteration as embedded NMPC flies it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nmpc_formation.core import kernels as K
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import Scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import NmpcSolver, Problem, SolveResult

PeerSolve = Callable[[Problem, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                     tuple[NDArray[np.float64], int, str, float]]
"""(problem, kernel params, radii, warm start) -> (inputs (N, 2), iterations, status, solve seconds)."""


@dataclass
class FlightResult:
    """One closed-loop flight: Table 4's metrics per mission, the solve times and the smallest separation."""

    solver: str
    mode: str
    missions: list[dict[str, Any]]
    solve_s: NDArray[np.float64]
    """(K, F) solve time of every follower step [s]."""
    statuses: dict[str, int]
    min_separation_m: float
    max_abs_u: float


def fly_with(sc: Scenario, mode: str, label: str, peer: PeerSolve | None) -> FlightResult:
    """run_scenario(sc, mode) with ``peer`` as the followers' solver (None: ours, unchanged)."""
    original = NmpcSolver.solve
    statuses: dict[str, int] = {}

    def solve(self: NmpcSolver, problem: Problem, u0: NDArray[np.float64] | None = None) -> SolveResult:
        assert peer is not None
        s = self.settings
        start = self.warm_start() if u0 is None else np.array(u0, dtype=np.float64)
        params = self.params_for(problem)
        rc = problem.radii(s)
        u, iters, status, seconds = peer(problem, params, rc, start)
        u = np.ascontiguousarray(np.clip(u, -s.u_max, s.u_max))
        if not np.all(np.isfinite(u)):  # a failed peer solve flies the warm start, as a real system would
            u, status = np.ascontiguousarray(np.clip(start, -s.u_max, s.u_max)), status + " (non-finite)"
        n, m = u.shape[0], problem.others.shape[0]
        own_tr, oth_tr = np.empty((n + 1, 2)), np.empty((n + 1, m, 6))
        K.rollout(np.ascontiguousarray(problem.own, dtype=np.float64),
                  np.ascontiguousarray(problem.others, dtype=np.float64),
                  np.ascontiguousarray(problem.accel, dtype=np.float64), u, params, own_tr, oth_tr)
        j = float(K.total_cost(u, own_tr, oth_tr, params, rc))
        statuses[status] = statuses.get(status, 0) + 1
        self._warm = u.copy()
        return SolveResult(cost=j, inputs=u, own_states=own_tr, other_states=oth_tr, iterations=iters,
                           status=status, solve_time_s=seconds, params=params)

    if peer is not None:
        NmpcSolver.solve = solve  # type: ignore[method-assign]
    try:
        series = run_scenario(sc, mode)
    finally:
        NmpcSolver.solve = original  # type: ignore[method-assign]
    if peer is None:
        statuses = {"ours": int(series.solve_time.size)}
    xy = series.states[:, :, :2]
    v = xy.shape[1]
    sep = min(float(np.hypot(*(xy[:, a] - xy[:, b]).T).min()) for a in range(v) for b in range(a + 1, v))
    return FlightResult(solver=label, mode=mode, missions=mission_metrics(sc, series.states, series.commands),
                        solve_s=np.asarray(series.solve_time), statuses=statuses, min_separation_m=sep,
                        max_abs_u=float(np.abs(series.commands[:, 1:]).max()))


def _cell(by: dict[str, dict[str, Any]], mission: str, follower: str, key: str) -> str:
    return f"{by[mission]['followers'][follower][key]:.2f}" if mission in by else "-"


def table4(sc: Scenario, flights: list[FlightResult]) -> list[str]:
    """Markdown rows: |rho - rho_d| at each mission's end and min distance, per solver and follower, paper beside."""
    names = [m.name for m in sc.missions]
    head = ("| mode | solver | follower | " + " | ".join(f"abs(rho-rho_d) {x} (m)" for x in names) + " | "
            + " | ".join(f"paper {x}" for x in names) + " | " + " | ".join(f"min dist {x} (m)" for x in names)
            + " | " + " | ".join(f"paper {x}" for x in names) + " | solve median / p99 / max (ms) | statuses |")
    lines = [head, "|" + "---|" * (4 * len(names) + 5)]
    for fl in flights:
        ref = sc.reference.get(fl.mode, {})
        by = {m["name"]: m for m in fl.missions}
        for i, f in enumerate(sc.followers):
            ours = [_cell(by, x, f.name, key) for key in ("terminal_range_error_m",) for x in names]
            dist = [_cell(by, x, f.name, "min_distance_m") for x in names]
            paper = [f"{ref[x][f.name][key]:.2f}" if x in ref else "-" for key in ("terminal_distance_m",)
                     for x in names]
            paper_d = [f"{ref[x][f.name]['min_distance_m']:.2f}" if x in ref else "-" for x in names]
            st = 1e3 * fl.solve_s[:, i]
            times = f"{np.median(st):.3f} / {np.percentile(st, 99):.3f} / {st.max():.3f}"
            stat = ", ".join(f"{k}: {c}" for k, c in sorted(fl.statuses.items())) if i == 0 else ""
            lines.append(f"| {fl.mode} | {fl.solver} | {f.name} | " + " | ".join(ours + paper + dist + paper_d)
                         + f" | {times} | {stat} |")
    return lines


def summary_row(fl: FlightResult) -> str:
    """One line per flight: smallest separation, largest |u|, worst terminal range error."""
    worst = max((e["terminal_range_error_m"] for m in fl.missions for e in m["followers"].values()),
                default=math.nan)
    return (f"| {fl.mode} | {fl.solver} | {fl.min_separation_m:.2f} | {fl.max_abs_u:.2f} | {worst:.2f} "
            f"| {1e3 * float(np.median(fl.solve_s)):.3f} | {1e3 * float(np.percentile(fl.solve_s, 99)):.3f} |")
