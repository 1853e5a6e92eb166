"""``formation-sim``: fly a scenario in-process and print the per-mission table beside the paper's."""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from ..core.errors import FormationError, TruthError
from ..core.follower import MODES
from ..core.metrics import approach_line, format_table
from ..core.results import results_json, unwritable
from ..core.scenario import load_scenario
from ..core.simulator import Series, run_scenario
from ..core.slot_changes import parse_slot_change

__all__ = ["main", "results_json", "write_csv", "unwritable"]


def write_csv(path: Path, series: Series) -> None:
    """One row per step: time, each vehicle's X, Y, V, gamma and command a_T, a_N."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        head = ["t_s"]
        for n in series.names:
            head += [f"{n}_x_m", f"{n}_y_m", f"{n}_v_mps", f"{n}_gamma_rad", f"{n}_aT_mps2", f"{n}_aN_mps2"]
        w.writerow(head)
        k_max = series.commands.shape[0]
        for k, t in enumerate(series.t):
            row: list[float] = [float(t)]
            for v in range(len(series.names)):
                cmd = series.commands[min(k, k_max - 1), v] if k < k_max else (np.nan, np.nan)
                row += [*series.states[k, v].tolist(), float(cmd[0]), float(cmd[1])]
            w.writerow(row)


class _Progress:
    """Progress on stderr, when it is a terminal, for runs that take more than a couple of seconds (in a log or a
    pipe a carriage-return meter is noise, and it would put a second line before a one-line error)."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.shown = False
        self.enabled = sys.stderr.isatty()

    def __call__(self, k: int, n: int) -> None:
        now = time.perf_counter() - self.t0
        if self.enabled and now > 2.0 and (now - self.last > 1.0 or k == n):
            self.last = now
            self.shown = True
            sys.stderr.write(f"\r  step {k}/{n} ({100 * k / n:.0f} %), {now:.1f} s")
            if k == n:
                sys.stderr.write("\n")
            sys.stderr.flush()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="formation-sim", description=__doc__)
    ap.add_argument("--scenario", default="config/scenarios/paper.yaml", help="scenario YAML file")
    ap.add_argument("--mode", default="nmpcf-m", choices=MODES, help="information mode of every follower")
    ap.add_argument("--seed", type=int, default=None, help="sensor noise seed in [0, 2^32 - 1] (default: the scenario's)")
    ap.add_argument("--json", type=Path, default=None, help="write the metrics as JSON here")
    ap.add_argument("--csv", type=Path, default=None, help="write the time series as CSV here")
    ap.add_argument("--quiet", action="store_true", help="print no table")
    ap.add_argument("--slot-change", action="append", default=[], metavar="T:MISSION",
                    help="a ground station asks for the slots of the scenario's MISSION from T s (repeatable; the "
                         "rule of the nodes, docs/ros.md; the table still scores the scenario's missions)")
    args = ap.parse_args(argv)
    if args.seed is not None and not 0 <= args.seed < 2**32:
        ap.error(f"--seed {args.seed}: must be an integer in [0, 2^32 - 1]")
    for opt, path in (("--json", args.json), ("--csv", args.csv)):
        why = None if path is None else unwritable(path)
        if why is not None:  # before the run, not after it: the results would be lost
            print(f"formation-sim: {opt} {path}: {why}: must be a writable file path", file=sys.stderr)
            return 2
    progress = _Progress()
    try:
        sc = load_scenario(args.scenario)
        requests = [(t, slots) for t, _, slots in (parse_slot_change(sc, text) for text in args.slot_change)]
        series = run_scenario(sc, args.mode, seed=args.seed, progress=progress, slot_requests=requests)
    except TruthError as exc:  # the flight itself failed (an aircraft stalled, hit the ground, ...): no results
        print(("\n" if progress.shown else "") + f"formation-sim: {exc}", file=sys.stderr)
        return 1
    except (FormationError, ValueError) as exc:
        print(f"formation-sim: {exc}", file=sys.stderr)
        return 2
    doc = results_json(sc, series, args.mode)
    if not args.quiet:
        print(format_table(sc, doc["missions"], args.mode))
        s = doc["solver"]
        print(f"solver: {s['iterations_mean']:.1f} iterations mean, median {s['solve_time_median_ms']:.3f} ms, "
              f"p99 {s['solve_time_p99_ms']:.3f} ms per follower step; wall {doc['wall_time_s']:.2f} s")
        for x, a in doc.get("intruders", {}).items():
            print(approach_line(x, a, sc.controller.dt))
        if "leader_safety" in doc:
            ls = doc["leader_safety"]
            print(f"leader's safety filter: {ls['safety_interventions']} commands changed, "
                  f"{ls['safety_infeasible']} steps infeasible, {ls['safety_raised']} with a teammate at 2 g")
    try:
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(doc, indent=2))
        if args.csv is not None:
            args.csv.parent.mkdir(parents=True, exist_ok=True)
            write_csv(args.csv, series)
    except OSError as exc:
        print(f"formation-sim: cannot write output: {exc}", file=sys.stderr)
        return 2
    team_min = min(m["team_min_distance_m"] for m in doc["missions"])
    return 1 if team_min < sc.controller.collision_radius else 0


if __name__ == "__main__":
    sys.exit(main())
