"""What the JSBSim truth costs in-process: the 150 s paper flight on J3Cubs against the point mass, and the share
of a control step taken by the FDM, the autopilot and the property reads (issue 26, item 6).

    .venv/bin/python -m bench.jsbsim_cost [--runs 5] [--mode nmpcf-m]

1. Flights: config/scenarios/paper_jsbsim.yaml with its J3Cubs and with the point-mass truth (the same envelope,
   controller and missions), alternating Cub, point mass, Cub, ... ``--runs`` times each in this process (one
   warm-up flight each first, numba kernels from the cache); median wall time of each and the ratio.
2. The truth alone: the commands of the last Cub flight flown again into a fresh ``JsbsimTruth`` (no controller),
   with a timer around each of the three calls of an FDM step (``JsbsimFdm.airframe``: the ten property reads;
   ``Autopilot.step``; ``JsbsimFdm.run``: four property writes and JSBSim's own step), per control step
   (3 aircraft x 12 FDM steps). The timers cost about 0.1 us each, counted in the loop's rest.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import time

import numpy as np

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.model import TruthModel
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.truth import make_truth
from nmpc_formation.core.truth.jsbsim_truth import JsbsimTruth

from .jsbsim_table import SCENARIOS


def _flight(sc, mode: str) -> tuple[float, np.ndarray]:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    s = run_scenario(sc, mode)
    return time.perf_counter() - t0, s.commands


def _truth_alone(sc, commands: np.ndarray) -> dict[str, float]:  # type: ignore[no-untyped-def]
    truth = make_truth(sc)
    assert isinstance(truth, JsbsimTruth)
    clock = time.perf_counter
    spent = {"reads": 0.0, "autopilot": 0.0, "fdm": 0.0}
    t_all = clock()
    for cmd in commands[:-1]:
        for i, (fdm, ap) in enumerate(zip(truth.fdms, truth.autopilots)):
            a_t, a_n = float(cmd[i, 0]), float(cmd[i, 1])
            for _ in range(truth.substeps):
                t0 = clock()
                s = fdm.airframe()
                t1 = clock()
                out = ap.step(a_t, a_n, s, truth.fdm_dt)
                t2 = clock()
                fdm.run(out)
                t3 = clock()
                spent["reads"] += t1 - t0
                spent["autopilot"] += t2 - t1
                spent["fdm"] += t3 - t2
    total = clock() - t_all
    steps = len(commands) - 1
    out = {k: 1e6 * v / steps for k, v in spent.items()}
    out["rest"] = 1e6 * total / steps - sum(out.values())
    out["total"] = 1e6 * total / steps
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="jsbsim_cost", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--mode", default="nmpcf-m")
    args = ap.parse_args(argv)
    cubs = load_scenario(SCENARIOS / "paper_jsbsim.yaml")
    point = dataclasses.replace(cubs, truth=TruthModel(model="point_mass"))
    _flight(cubs, args.mode), _flight(point, args.mode)  # warm-up: kernels, JSBSim's files
    walls: dict[str, list[float]] = {"J3Cub": [], "point_mass": []}
    commands = np.zeros(0)
    for _ in range(args.runs):
        w, commands = _flight(cubs, args.mode)
        walls["J3Cub"].append(w)
        walls["point_mass"].append(_flight(point, args.mode)[0])
    cub, pm = statistics.median(walls["J3Cub"]), statistics.median(walls["point_mass"])
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}; "
          f"mode {args.mode}, {args.runs} flights each, 150 s, dt 0.1 s")
    print("| truth | wall median (s) | min / max (s) | ratio to the point mass |")
    print("|---|---|---|---|")
    for name, ws in walls.items():
        print(f"| {name} | {statistics.median(ws):.3f} | {min(ws):.3f} / {max(ws):.3f} | "
              f"{statistics.median(ws) / pm:.2f} |")
    shares = _truth_alone(cubs, commands)
    per = shares["total"]
    print(f"\nThe J3Cub truth alone, per control step (3 aircraft x 12 FDM steps), the last Cub flight's commands; "
          f"whole flight {per * 1e-6 * (len(commands) - 1):.3f} s of the median {cub:.3f} s")
    print("| part | us per control step | share of the truth | share of the Cub flight |")
    print("|---|---|---|---|")
    for k in ("fdm", "autopilot", "reads", "rest", "total"):
        print(f"| {k} | {shares[k]:.0f} | {100 * shares[k] / per:.0f} % | "
              f"{100 * shares[k] * 1e-6 * (len(commands) - 1) / cub:.0f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
