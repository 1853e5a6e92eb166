"""Table 4 flown by J3Cubs (JSBSim) beside the point mass, in-process: what the model mismatch costs.

    .venv/bin/python -m bench.jsbsim_table [--modes nmpcf nmpcf-m]

Flies, per mode, config/scenarios/paper_jsbsim.yaml (J3Cubs; the leader's a_T amplitude 0.5 m/s^2; the Cub's
envelope in the controller: a_T in [-0.5, 0.7], abs(a_N) <= 9.81 m/s^2), the same without the envelope (u_max = 2 g
on each axis, as before issue 26's item 3), both with the point-mass truth, then paper.yaml (the paper's Eq. 37,
a_T amplitude 3 m/s^2, no envelope: its leader's a_T is outside the Cub's) with each truth. Prints per flight:
terminal abs(rho - rho_d) per mission and follower, the team's smallest distance, the followers' RMS commanded
a_T, the range of a_T they commanded, the share of FDM steps the followers' throttle sat at a limit, and the wall
time of the flight (in-process, this machine as loaded as it is: compare rows of one run only).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.scenario.model import TruthModel
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "config" / "scenarios"


def _row(label: str, sc: Scenario, mode: str) -> str:
    s = run_scenario(sc, mode)
    ms = mission_metrics(sc, s.states, s.commands)
    cells = [" / ".join(f"{m['followers'][f.name]['terminal_range_error_m']:.2f}" for f in sc.followers) for m in ms]
    team_min = min(m["team_min_distance_m"] for m in ms)
    a_t_rms = np.sqrt(np.mean(s.commands[:, 1:, 0] ** 2, axis=0))
    a_t_range = f"[{s.commands[:, 1:, 0].min():.2f}, {s.commands[:, 1:, 0].max():.2f}]"
    truth = s.meta["truth"]
    if truth["model"] == "jsbsim":
        thr = [100.0 * truth["vehicles"][n]["saturated_share"]["throttle"] for n in sc.names[1:]]
        sat = " / ".join(f"{x:.0f} %" for x in thr)
    else:
        sat = "-"
    return (f"| {mode} | {label} | " + " | ".join(cells) + f" | {team_min:.1f} | "
            + " / ".join(f"{x:.1f}" for x in a_t_rms) + f" | {a_t_range} | {sat} | {s.meta['wall_time_s']:.2f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="jsbsim_table", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modes", nargs="+", default=["nmpcf", "nmpcf-m"])
    ap.add_argument("--cubs-only", action="store_true", help="only paper_jsbsim's flights (with and without the "
                    "envelope, each truth): the rows the CPU-path comparison needs")
    args = ap.parse_args(argv)
    cubs = load_scenario(SCENARIOS / "paper_jsbsim.yaml")
    paper = load_scenario(SCENARIOS / "paper.yaml")
    point_mass = TruthModel(model="point_mass")
    no_envelope = dataclasses.replace(cubs, controller=dataclasses.replace(cubs.controller, a_t_min=None,
                                                                           a_t_max=None, a_n_max=None))
    flights = [("J3Cubs, paper_jsbsim, Cub's envelope", cubs),
               ("J3Cubs, paper_jsbsim, no envelope (2 g)", no_envelope),
               ("point mass, paper_jsbsim, Cub's envelope", dataclasses.replace(cubs, truth=point_mass)),
               ("point mass, paper_jsbsim, no envelope (2 g)", dataclasses.replace(no_envelope, truth=point_mass)),
               ("J3Cubs, paper.yaml (a_T amplitude 3)", dataclasses.replace(paper, truth=cubs.truth)),
               ("point mass, paper.yaml (Table 4)", paper)]
    print("| mode | truth, scenario | terminal abs(rho - rho_d) I (m), F1 / F2 | II | III | smallest distance (m) "
          "| RMS a_T commanded (m/s^2), F1 / F2 | a_T commanded (m/s^2) | throttle at a limit, F1 / F2 | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    if args.cubs_only:
        flights = flights[:4]
    for mode in args.modes:
        for label, sc in flights:
            print(_row(label, sc, mode), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
