"""The safety filter's cost per step against the solve's, in whole in-process flights (issue 27, item 4).

    .venv/bin/python bench/safety_cost.py [--noise-seed 0] [--teammates]

Flies each case with ``run_scenario`` (NMPCF-M) and times every call of ``FollowerController._safe`` (the whole
filter step: the relative tracks from the tracker, the screen, the barrier and, where it acts, the grid and the
segment) with ``time.perf_counter``, beside the solve time the follower reports for the same step. Prints, per case,
the calls that passed the command on and those that changed it: count, median and p99 [ms], and the median pass
against the median solve. Wall times: they depend on the machine and its load (say which when you quote them).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time

import numpy as np

from nmpc_formation.core.follower import FollowerController
from nmpc_formation.core.scenario import SensorModel, load_scenario
from nmpc_formation.core.simulator import run_scenario

CASES = (("paper.yaml", "ideal sensors", {}), ("paper.yaml", "noise 1x", {"noise": True}),
         ("four_followers_swap.yaml", "ideal sensors", {}),
         ("four_followers_swap.yaml", "ideal sensors, mu = 0", {"mu": 0.0}),
         ("intruder_head_on.yaml", "ideal sensors, mu = 0", {"mu": 0.0}))
TEAMMATES = {"safety_teammate_envelope_residual": 1.25, "safety_teammate_horizon": 1.5}
"""``--teammates``: the teammates' box (core.reach) and their short horizon, on the same cases."""


def _case(name: str, opts: dict[str, object], seed: int) -> tuple[list[tuple[float, bool]], np.ndarray]:
    sc = load_scenario(os.path.join("config", "scenarios", name))
    ctrl = dataclasses.replace(sc.controller, safety_filter=True,
                               **({"mu": opts["mu"]} if "mu" in opts else {}),
                               **(TEAMMATES if opts.get("teammates") else {}))
    sc = dataclasses.replace(sc, controller=ctrl)
    if opts.get("noise"):
        sc = dataclasses.replace(sc, sensors=SensorModel(range_noise=1.0, los_noise=np.radians(0.5), dropout=0.1,
                                                         rates="estimated"))
    calls: list[tuple[float, bool]] = []
    inner = FollowerController._safe

    def timed(self, *args):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        out = inner(self, *args)
        calls.append((time.perf_counter() - t, bool(out[1].active)))
        return out

    FollowerController._safe = timed  # type: ignore[method-assign]
    try:
        s = run_scenario(sc, "nmpcf-m", seed=seed)
    finally:
        FollowerController._safe = inner  # type: ignore[method-assign]
    return calls, s.solve_time[s.iterations > 0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--noise-seed", type=int, default=0)
    ap.add_argument("--teammates", action="store_true",
                    help="also fly every case with the teammates' box (r = 1.25 m/s^2) and 1.5 s horizon")
    args = ap.parse_args()
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    _case("paper.yaml", {}, 0)  # compile / load every kernel first
    print("| scenario | sensors | passed: calls | median (ms) | p99 (ms) | changed: calls | median (ms) | p99 (ms) "
          "| median solve (ms) | median pass / median solve |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    cases = [c for case in CASES for c in ([case] + ([(case[0], f"{case[1]}, teammates: box, 1.5 s",
                                                        {**case[2], "teammates": True})] if args.teammates else []))]
    for name, label, opts in cases:
        calls, solves = _case(name, opts, args.noise_seed)
        cells = []
        for acted in (False, True):
            t = np.array([c[0] for c in calls if c[1] == acted]) * 1e3
            cells += [str(t.size), f"{np.median(t):.3f}" if t.size else "-",
                      f"{np.percentile(t, 99):.3f}" if t.size else "-"]
        passed = np.array([c[0] for c in calls if not c[1]]) * 1e3
        solve = float(np.median(solves)) * 1e3
        print(f"| {name} | {label} | " + " | ".join(cells) + f" | {solve:.3f} | {np.median(passed) / solve:.1%} |",
              flush=True)


if __name__ == "__main__":
    main()
