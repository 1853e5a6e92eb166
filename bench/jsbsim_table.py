"""Table 4 flown by J3Cubs (JSBSim) beside the point mass, in-process: what the model mismatch costs.

    .venv/bin/python -m bench.jsbsim_table [--modes nmpcf nmpcf-m]

Flies, per mode, config/scenarios/paper_jsbsim.yaml (J3Cubs; the leader's a_T amplitude 0.5 m/s^2) and the same
scenario with the point-mass truth, then paper.yaml (the paper's Eq. 37, a_T amplitude 3 m/s^2) with each truth.
Prints per flight: terminal abs(rho - rho_d) per mission and follower, the team's smallest distance, the
followers' RMS commanded a_T, the share of FDM steps the followers' throttle sat at a limit, and the wall time
of the flight (in-process, this machine as loaded as it is: compare rows of one run only).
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
    truth = s.meta["truth"]
    if truth["model"] == "jsbsim":
        thr = [100.0 * truth["vehicles"][n]["saturated_share"]["throttle"] for n in sc.names[1:]]
        sat = " / ".join(f"{x:.0f} %" for x in thr)
    else:
        sat = "-"
    return (f"| {mode} | {label} | " + " | ".join(cells) + f" | {team_min:.1f} | "
            + " / ".join(f"{x:.1f}" for x in a_t_rms) + f" | {sat} | {s.meta['wall_time_s']:.2f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="jsbsim_table", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modes", nargs="+", default=["nmpcf", "nmpcf-m"])
    args = ap.parse_args(argv)
    cubs = load_scenario(SCENARIOS / "paper_jsbsim.yaml")
    paper = load_scenario(SCENARIOS / "paper.yaml")
    point_mass = TruthModel(model="point_mass")
    flights = [("J3Cubs, paper_jsbsim (a_T amplitude 0.5)", cubs),
               ("point mass, paper_jsbsim's profile", dataclasses.replace(cubs, truth=point_mass)),
               ("J3Cubs, paper.yaml (a_T amplitude 3)", dataclasses.replace(paper, truth=cubs.truth)),
               ("point mass, paper.yaml (Table 4)", paper)]
    print("| mode | truth, scenario | terminal abs(rho - rho_d) I (m), F1 / F2 | II | III | smallest distance (m) "
          "| RMS a_T commanded (m/s^2), F1 / F2 | throttle at a limit, F1 / F2 | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for mode in args.modes:
        for label, sc in flights:
            print(_row(label, sc, mode), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
