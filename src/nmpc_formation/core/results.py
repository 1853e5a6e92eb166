"""The JSON document of a flight (formation-sim's and the launcher's alike), and the check that an output file can
be written before a flight rather than after it."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import mission_metrics
from .scenario import Scenario
from .simulator import Series

__all__ = ["results_json", "unwritable"]


def results_json(sc: Scenario, series: Series, mode: str) -> dict[str, Any]:
    """The JSON document of a run: scenario, mode, settings, per-mission metrics, solver statistics; with the safety
    filter on its counters per follower (``safety``), with the leader's (``leader.safety_filter``) its counters and
    infeasible steps (``leader_safety``), with intruders each one's closest approach to any follower
    (``intruders.<X>.min_distance_m``, ``.follower``, ``.t_index``) and to the leader (``.leader_distance_m``,
    ``.leader_t_index``)."""
    missions = mission_metrics(sc, series.states, series.commands, series.iterations, series.solve_time)
    st = series.solve_time * 1e3
    return {
        "scenario": sc.name, "mode": mode, "source": sc.source,
        "dt_s": sc.controller.dt, "horizon_steps": sc.controller.horizon, "method": sc.controller.method,
        "missions": missions,
        "solver": {"iterations_mean": float(series.iterations.mean()), "iterations_max": int(series.iterations.max()),
                   "solve_time_median_ms": float(np.median(st)), "solve_time_p99_ms": float(np.percentile(st, 99)),
                   "solve_time_max_ms": float(st.max())},
        "wall_time_s": series.meta.get("wall_time_s"),
        "truth": series.meta.get("truth"),
        # only when there is something to say (the filter on, intruders flown): other documents stay as they were
        **{key: series.meta[key] for key in ("safety", "leader_safety", "intruders") if series.meta.get(key)},
    }


def unwritable(path: Path) -> str | None:
    """Why a file cannot be written at ``path`` at the end of a run (so say it before the run), or None.

    Makes the missing folders, as the writer would."""
    if path.is_dir():
        return "is a folder"
    parent = path.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"its folder cannot be created ({exc.strerror or exc})"
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        return "is not writable"
    return None
