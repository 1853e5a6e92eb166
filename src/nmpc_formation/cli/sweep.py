"""``python -m nmpc_formation.cli.sweep``: the paper's results as sampling time, horizon, mu and method vary.

Every choice the paper leaves open is measured here: one row per variant, worst case over the
two followers, for NMPCF and NMPCF-M. Prints a Markdown table (README, "Choices and their effect").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from typing import Any

import numpy as np

from ..core.metrics import mission_metrics
from ..core.scenario import load_scenario
from ..core.simulator import run_scenario

VARIANTS: list[tuple[str, dict[str, Any]]] = [  # SolverSettings overrides
    ("reference: dt 0.1 s, N 50 (5 s), mu 1e4, lbfgs", {}),
    ("horizon 3 s (N 30)", {"horizon": 30}),
    ("horizon 8 s (N 80)", {"horizon": 80}),
    ("dt 0.05 s, horizon 5 s (N 100)", {"dt": 0.05, "horizon": 100}),
    ("dt 0.2 s, horizon 5 s (N 25)", {"dt": 0.2, "horizon": 25}),
    ("mu 1e3", {"mu": 1e3}),
    ("mu 1e5", {"mu": 1e5}),
    ("Barzilai-Borwein step (bb)", {"method": "bb"}),
    ("paper's gradient iteration", {"method": "gradient"}),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sweep", description=__doc__)
    ap.add_argument("--scenario", default="config/scenarios/paper.yaml")
    args = ap.parse_args(argv)
    base = load_scenario(args.scenario)
    print("| variant | mode | I: max abs(rho-rho_d) (m) | II | III | min separation (m) | mean iterations | median solve (ms) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, change in VARIANTS:
        sc = dataclasses.replace(base, controller=dataclasses.replace(base.controller, **change))
        for mode in ("nmpcf", "nmpcf-m"):
            t0 = time.perf_counter()
            s = run_scenario(sc, mode)
            wall = time.perf_counter() - t0
            ms = mission_metrics(sc, s.states, s.commands)
            errs = [max(e["terminal_range_error_m"] for e in m["followers"].values()) for m in ms]
            sep = min(m["team_min_distance_m"] for m in ms)
            print(f"| {label} | {mode} | {errs[0]:.2f} | {errs[1]:.2f} | {errs[2]:.2f} | {sep:.1f} | "
                  f"{s.iterations.mean():.1f} | {1e3 * np.median(s.solve_time):.3f} | {wall:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
