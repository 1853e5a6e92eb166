"""``python -m nmpc_formation.cli.sweep_estimator``: the estimator's choices measured against each other.

NMPCF-M (no radio) on ``paper_noisy.yaml`` over ``--seeds`` noise seeds per variant: the filter's jerk
density, the horizon model of the estimated acceleration (held as Eq. 32, or fading with tau), and
the paper's estimator. Then the head-on swap of ``four_followers.yaml`` (cut to 110 s) for the safety
margin: the collision buffer and the sigma margin on and off. Prints Markdown tables (README).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from ..core.metrics import mission_metrics
from ..core.scenario import Scenario, load_scenario
from ..core.simulator import run_scenario

__all__ = ["main"]

ESTIMATOR_VARIANTS: list[tuple[str, dict[str, object]]] = [
    ("default: ekf, jerk density 1, fading tau 10 s", {}),
    ("held over the horizon (Eq. 32)", {"maneuver_tau": math.inf}),
    ("fading tau 5 s", {"maneuver_tau": 5.0}),
    ("fading tau 20 s", {"maneuver_tau": 20.0}),
    ("jerk density 0.25", {"jerk_psd": 0.25}),
    ("jerk density 4", {"jerk_psd": 4.0}),
    ("the paper's Eq. 29-31 (estimator: paper)", {"kind": "paper"}),
]
MARGIN_VARIANTS: list[tuple[str, float, float]] = [
    ("buffer 5 m, 3 sigma (default)", 5.0, 3.0),
    ("buffer 5 m, no sigma margin", 5.0, 0.0),
    ("buffer 3 m, 3 sigma", 3.0, 3.0),
    ("no buffer, 3 sigma", 0.0, 3.0),
    ("no buffer, no sigma margin", 0.0, 0.0),
]


def _estimator(sc: Scenario, change: dict[str, object]) -> Scenario:
    return dataclasses.replace(sc, estimator=dataclasses.replace(sc.estimator, **change))  # type: ignore[arg-type]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sweep_estimator", description=__doc__)
    ap.add_argument("--seeds", type=int, default=20, help="noise seeds per variant (default 20)")
    ap.add_argument("--scenario-dir", default="config/scenarios")
    ap.add_argument("--part", choices=("all", "estimator", "margin"), default="all", help="which table (default both)")
    ap.add_argument("--rows", default="", help="comma-separated row numbers of the estimator table to fly (default all)")
    args = ap.parse_args(argv)
    if not 1 <= args.seeds <= 10000:
        print(f"sweep_estimator: --seeds {args.seeds}: must be in [1, 10000]", file=sys.stderr)
        return 2
    folder = Path(args.scenario_dir)
    noisy = load_scenario(folder / "paper_noisy.yaml")
    try:
        rows = [int(r) for r in args.rows.split(",") if r] or list(range(len(ESTIMATOR_VARIANTS)))
    except ValueError:
        rows = [-1]
    if any(not 0 <= r < len(ESTIMATOR_VARIANTS) for r in rows):
        print(f"sweep_estimator: --rows {args.rows!r}: must be numbers in 0..{len(ESTIMATOR_VARIANTS) - 1}",
              file=sys.stderr)
        return 2
    if args.part in ("all", "estimator"):
        _estimator_table(noisy, args.seeds, rows)
    if args.part in ("all", "margin"):
        _margin_table(load_scenario(folder / "four_followers.yaml"), noisy, args.seeds)
    return 0


def _estimator_table(noisy: Scenario, seeds: int, rows: list[int]) -> None:
    print(f"paper_noisy.yaml, nmpcf-m, seeds 0-{seeds - 1}; terminal |rho - rho_d| pooled over missions and followers\n")
    print("| variant | p50 (m) | p90 (m) | max (m) | min separation (m) | solves at cap |")
    print("|---|---|---|---|---|---|")
    for label, change in (ESTIMATOR_VARIANTS[r] for r in rows):
        sc = _estimator(noisy, change)
        term: list[float] = []
        seps, cap, solves = [], 0, 0
        for seed in range(seeds):
            s = run_scenario(sc, "nmpcf-m", seed=seed)
            mm = mission_metrics(sc, s.states, s.commands)
            term += [e["terminal_range_error_m"] for m in mm for e in m["followers"].values()]
            seps.append(min(m["team_min_distance_m"] for m in mm))
            cap += int((s.iterations >= sc.controller.max_iter).sum())
            solves += s.iterations.size
        print(f"| {label} | {np.median(term):.2f} | {np.percentile(term, 90):.2f} | {max(term):.2f} | "
              f"{min(seps):.1f} | {100 * cap / solves:.2f} % |", flush=True)


def _margin_table(four: Scenario, noisy: Scenario, seeds: int) -> None:
    four = dataclasses.replace(four, duration=110.0)  # the head-on swap is at 100-110 s
    print("\nfour_followers.yaml to 110 s (the head-on swap), min separation (m), R_c = 30 m; noisy: "
          f"paper_noisy's sensors, worst of seeds 0-{min(seeds, 5) - 1}\n")
    print("| variant | nmpcf, ideal | nmpcf-m, ideal | nmpcf-m, noisy |")
    print("|---|---|---|---|")
    for label, buffer, sigmas in MARGIN_VARIANTS:
        sc = dataclasses.replace(four, controller=dataclasses.replace(four.controller, collision_buffer=buffer))
        sc = _estimator(sc, {"margin_sigmas": sigmas})
        cells = []
        for mode, sensors, seed_list in (("nmpcf", None, [0]), ("nmpcf-m", None, [0]),
                                         ("nmpcf-m", noisy.sensors, list(range(min(seeds, 5))))):
            run = sc if sensors is None else dataclasses.replace(sc, sensors=sensors)
            sep = min(min(m["team_min_distance_m"] for m in mission_metrics(run, s.states, s.commands))
                      for s in (run_scenario(run, mode, seed=k) for k in seed_list))
            cells.append(f"{sep:.1f}")
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
