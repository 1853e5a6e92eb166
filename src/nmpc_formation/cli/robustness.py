"""``python -m nmpc_formation.cli.robustness``: Monte Carlo robustness of the controller on noisy sensors.

Every cell (scenario x sensor noise x mode) is flown in-process over ``--seeds`` noise seeds; each
flight appends one JSON line to ``--runs`` (a rerun skips the flights already there), and the table
of ROBUSTNESS.md is written from that file. Noise "1x" is range 1 m, LOS 0.5 deg (1 sigma), 10 %
dropout, rates estimated onboard; "2x" doubles range and LOS noise. Modes: ``nmpcf`` (intents over
the radio), ``nmpcf-m`` (no radio at all), ``auto@20`` (radio lost at t = 20 s).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from ..core.metrics import mission_metrics
from ..core.scenario import Scenario, SensorModel, load_scenario
from ..core.simulator import run_scenario

__all__ = ["main", "fly", "summarise"]

SCENARIOS = ("paper", "four_followers", "crossing")
NOISE = {"1x": (1.0, 0.5, 0.1), "2x": (2.0, 1.0, 0.1)}
"""Level -> (range sigma [m], LOS sigma [deg], dropout probability)."""
MODES = {"nmpcf": ("nmpcf", None), "nmpcf-m": ("nmpcf-m", None), "auto@20": ("auto", 20.0)}
"""Label -> (follower mode, radio failure time [s])."""


def noisy(sc: Scenario, level: str) -> Scenario:
    """The scenario with only its sensors changed to noise ``level``."""
    r, los, drop = NOISE[level]
    sensors = SensorModel(range_noise=r, los_noise=math.radians(los), dropout=drop, rates="estimated",
                          max_range=sc.sensors.max_range)
    return dataclasses.replace(sc, sensors=sensors)


def fly(job: tuple[str, str, str, str, int]) -> dict[str, Any]:
    """One flight: (scenario dir, scenario, noise, mode label, seed) -> its result row."""
    folder, name, level, label, seed = job
    mode, fail = MODES[label]
    sc = dataclasses.replace(noisy(load_scenario(Path(folder) / f"{name}.yaml"), level), comm_failure_at=fail)
    t0 = time.perf_counter()
    s = run_scenario(sc, mode, seed=seed)
    wall = time.perf_counter() - t0
    mm = mission_metrics(sc, s.states, s.commands)
    return {"scenario": name, "noise": level, "mode": label, "seed": seed,
            "terminal_m": [e["terminal_range_error_m"] for m in mm for e in m["followers"].values()],
            "min_sep_m": float(min(m["team_min_distance_m"] for m in mm)),
            "collision_radius_m": sc.controller.collision_radius,
            "at_cap": int((s.iterations >= sc.controller.max_iter).sum()), "solves": int(s.iterations.size),
            "solve_ms_mean": float(s.solve_time.mean() * 1e3), "wall_s": wall,
            "max_abs_u": float(np.abs(s.commands[:, 1:]).max()), "u_max": sc.controller.u_max}


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary per cell, in the order scenario, noise, mode."""
    out = []
    for name in SCENARIOS:
        for level in NOISE:
            for label in MODES:
                cell = [r for r in rows if (r["scenario"], r["noise"], r["mode"]) == (name, level, label)]
                if not cell:
                    continue
                term = np.concatenate([r["terminal_m"] for r in cell])
                out.append({
                    "scenario": name, "noise": level, "mode": label, "runs": len(cell),
                    "p50": float(np.median(term)), "p90": float(np.percentile(term, 90)), "max": float(term.max()),
                    "min_sep": min(r["min_sep_m"] for r in cell),
                    "below_rc": sum(r["min_sep_m"] < r["collision_radius_m"] for r in cell),
                    "cap_share": sum(r["at_cap"] for r in cell) / sum(r["solves"] for r in cell),
                    "solve_ms": float(np.mean([r["solve_ms_mean"] for r in cell])),
                    "wall_s": float(np.mean([r["wall_s"] for r in cell])),
                    "u_ok": all(r["max_abs_u"] <= r["u_max"] + 1e-9 for r in cell)})
    return out


def table(summary: list[dict[str, Any]]) -> str:
    head = ("| scenario | noise | mode | runs | terminal p50 (m) | p90 | max | min separation (m) | runs below R_c "
            "| solves at cap | mean solve (ms) | mean flight (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for c in summary:
        lines.append(f"| {c['scenario']} | {c['noise']} | {c['mode']} | {c['runs']} | {c['p50']:.2f} | {c['p90']:.2f} "
                     f"| {c['max']:.2f} | {c['min_sep']:.1f} | {c['below_rc']} | {100 * c['cap_share']:.2f} % "
                     f"| {c['solve_ms']:.2f} | {c['wall_s']:.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=100, help="noise seeds per cell (default 100)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated, from config/scenarios")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--runs", default="robustness_runs.jsonl", help="one JSON line per flight; reruns resume")
    ap.add_argument("--scenario-dir", default="config/scenarios")
    args = ap.parse_args(argv)
    names = [n for n in args.scenarios.split(",") if n]
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown or not 1 <= args.seeds <= 100000 or not 1 <= args.workers <= 64:
        print(f"robustness: --scenarios must be among {', '.join(SCENARIOS)}, --seeds in [1, 100000], "
              f"--workers in [1, 64] (got {args.scenarios!r}, {args.seeds}, {args.workers})", file=sys.stderr)
        return 2
    path = Path(args.runs)
    done: set[tuple[str, str, str, int]] = set()
    rows: list[dict[str, Any]] = []
    if path.exists():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            rows.append(r)
            done.add((r["scenario"], r["noise"], r["mode"], r["seed"]))
    # seed outermost: a campaign cut short still has every cell at (nearly) the same number of seeds
    jobs = [(args.scenario_dir, n, lv, lb, s) for s in range(args.seeds) for n in names for lv in NOISE for lb in MODES
            if (n, lv, lb, s) not in done]
    print(f"robustness: {len(jobs)} flights to fly, {len(done)} already in {path}", file=sys.stderr)
    t0 = time.perf_counter()
    with path.open("a") as fh, ProcessPoolExecutor(args.workers) as pool:
        for i, row in enumerate(pool.map(fly, jobs, chunksize=4), start=1):
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            rows.append(row)
            if i % 50 == 0 or i == len(jobs):
                print(f"robustness: {i}/{len(jobs)} flights, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    print(table(summarise(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
