"""One campaign flight, in-process: a run's configuration in, one flat result row out (never raises)."""

from __future__ import annotations

import time
import traceback
from typing import Any

import numpy as np

from ..core.metrics import min_pair_distance, mission_metrics
from ..core.scenario import parse_scenario
from ..core.simulator import run_scenario
from .spec import Run, apply_axes

__all__ = ["fly", "row_axes", "TIMING_COLUMNS"]

TIMING_COLUMNS = ("wall_s", "solve_ms_p50", "solve_ms_p99")
"""Columns that depend on the machine and its load; every other column is a function of the run alone."""


def row_axes(run: Run) -> dict[str, Any]:
    """The run's identity and cell as flat columns (no scenario document)."""
    c = run.config
    nz, p = c["noise"], c["initial_perturbation"]
    return {"run_key": run.key, "campaign": c["campaign"], "scenario": str(c["scenario"].get("name", "?")),
            "variant": c["variant"]["name"] if "variant" in c else None, "mode": c["mode"], "seed": int(c["seed"]),
            "noise": nz["name"], "range_noise_m": nz["range_noise_m"],
            "los_noise_deg": nz["los_noise_deg"], "dropout_probability": nz["dropout_probability"],
            "rates": nz["rates"], "comm_failure_at_s": c["comm_failure_at_s"],
            "collision_radius_m_axis": c["collision_radius_m"], "followers_axis": c["followers"],
            "position_sigma_m": p["position_sigma_m"], "heading_sigma_deg": p["heading_sigma_deg"],
            "duration_s": c["duration_s"]}


def _safety(sc: Any, s: Any) -> dict[str, Any]:
    """The safety filter's steps changed, infeasible and with a teammate raised to 2 g, all followers (None: the
    filter off), the leader's (``leader.safety_filter``; None: off), the closest any vehicle came to a follower and to
    the leader [m] (``min_separation_m`` also counts the pairs of the leader and an intruder)."""
    saf = s.meta.get("safety") or {}
    on = bool(sc.controller.safety_filter)
    nf = len(sc.followers)
    nearest = min_pair_distance(s.states)
    near = nearest[:, 1:nf + 1]
    lead = s.meta.get("leader_safety")
    return {"safety_interventions": sum(int(v["safety_interventions"]) for v in saf.values()) if on else None,
            "safety_infeasible": sum(int(v["safety_infeasible"]) for v in saf.values()) if on else None,
            "safety_raised": sum(int(v.get("safety_raised", 0)) for v in saf.values()) if on else None,
            "follower_min_separation_m": float(near.min()) if near.size else None,
            "leader_safety_interventions": None if lead is None else int(lead["safety_interventions"]),
            "leader_safety_infeasible": None if lead is None else int(lead["safety_infeasible"]),
            "leader_min_separation_m": float(nearest[:, 0].min()) if nearest.shape[1] > 1 else None}


def fly(run: Run) -> dict[str, Any]:
    """Fly ``run``; the row holds its axes, status ('ok' / 'failed'), error (one line) and the metrics of
    ``formation-sim --json``: per mission and follower terminal range and slot error, the smallest separation,
    the largest |u_i|, solver iterations and solve-time percentiles, the number of intent/estimate switches, the
    safety filter's counts and the closest approach to a follower."""
    row = row_axes(run)
    t0 = time.perf_counter()
    try:
        # the loader refuses a start inside R_c (a perturbed one, a larger R_c): core.scenario.physics
        sc = parse_scenario(apply_axes(run.config), f"campaign {row['campaign']} run {run.key}")
        s = run_scenario(sc, row["mode"], seed=row["seed"])
        mm = mission_metrics(sc, s.states, s.commands)
        keys, term, slot = [], [], []
        for m in mm:
            for f, e in m["followers"].items():
                keys.append(f"{m['name']}/{f}")
                term.append(float(e["terminal_range_error_m"]))
                slot.append(float(e["terminal_slot_error_m"]))
        st = s.solve_time * 1e3
        used = s.intent_used.astype(np.int8)
        row.update(status="ok", error="", collision_radius_m=float(sc.controller.collision_radius),
                   u_max_mps2=float(sc.controller.u_max), terminal_keys=keys, terminal_range_m=term,
                   terminal_slot_m=slot, min_separation_m=float(min(m["team_min_distance_m"] for m in mm)),
                   max_abs_u_mps2=float(np.abs(s.commands[:, 1:]).max()),
                   iterations_mean=float(s.iterations.mean()), iterations_max=int(s.iterations.max()),
                   at_cap=int((s.iterations >= sc.controller.max_iter).sum()), solves=int(s.iterations.size),
                   solve_ms_p50=float(np.median(st)), solve_ms_p99=float(np.percentile(st, 99)),
                   mode_switches=int(np.abs(np.diff(used, axis=0)).sum()))
        row.update(_safety(sc, s))
    except Exception as exc:  # noqa: BLE001 - a flight that raises is a failed row, the campaign goes on
        where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        at = f" ({where.filename.rsplit('/', 1)[-1]}:{where.lineno})" if where else ""
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}{at}".replace("\n", " ")[:500])
    row["wall_s"] = time.perf_counter() - t0
    return row
