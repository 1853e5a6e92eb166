"""The safety filter on the J3Cub's envelope (issue 27; docs/safety_filter.md, "On the airframe's envelope").

``--intruders``: paper_jsbsim.yaml's missions I-II to 60 s on the point-mass truth with the Cub's envelope and no lag
(the filter's model is the truth), mu = 0 (the filter alone), X1 straight through F1's position at 30 s (head-on and
across at 30 m/s, from behind at 45 m/s), for the filter's bound on the others (2 g, a Cub's 9.84 m/s^2, 2 m/s^2)
and backup horizon (1.5 s, 3 s). ``--swap``: JSBSim Cubs, mission II swapping F1 and F2 sides at 70 m, mu = 0.
``--crossing``: config/scenarios/intruder_crossing_jsbsim.yaml (a Cub X1 across F1's path on JSBSim truth) in auto
as shipped (mu = 1e4) and in NMPCF-M with mu = 0, without the filter and with it.
Prints per flight: closest approach to a follower, steps below R_c, the filter's steps changed and infeasible, the
first infeasible step and the first below R_c. Ideal sensors: one deterministic flight each (no timing claims).

    .venv/bin/python bench/safety_envelope.py --intruders
    .venv/bin/python bench/safety_envelope.py --swap
    .venv/bin/python bench/safety_envelope.py --crossing
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

CUB = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_jsbsim.yaml"
INTRUDERS = {  # straight on through F1's position at t = 30 s of paper_jsbsim on the point mass with mu = 0
    "head_on": [-9.53, -28.45, 1055.12, 1454.23],  # at 30 m/s
    "crossing": [-28.45, 9.53, 1622.52, 314.91],  # at 30 m/s, at right angles
    "overtaking": [14.3, 42.67, 340.22, -679.17],  # at 45 m/s from behind, along F1's heading
}
"""[Vx, Vy, X, Y] of each intruder (also test/unit/test_safety_envelope.py's)."""
R_C = 30.0


def cub_doc(truth: str, duration: float, **controller: Any) -> dict[str, Any]:
    """paper_jsbsim.yaml's document cut to ``duration`` s (missions I and II), on ``truth`` (point_mass or jsbsim),
    with ``controller`` keys set."""
    d = yaml.safe_load(CUB.read_text(encoding="utf-8"))
    d["controller"].update(controller)
    d["truth"] = {"model": "point_mass"} if truth == "point_mass" else {**d["truth"], "model": truth}
    d["duration_s"] = duration
    d["missions"] = d["missions"][:2]
    d["missions"][1]["end_s"] = duration
    return d


def _fly(doc: dict[str, Any], mode: str = "nmpcf-m", source: Path = CUB) -> str:
    sc = parse_scenario(doc, str(source))
    s = run_scenario(sc, mode)
    infeasible = s.infeasible_steps()
    d = min_pair_distance(s.states)[:, 1:len(sc.followers) + 1]
    below = np.flatnonzero((d < R_C).any(axis=1))
    changed = sum(v["safety_interventions"] for v in s.meta.get("safety", {}).values())
    first_inf = f"{infeasible[0] * sc.controller.dt:.1f} s" if infeasible else "-"
    first_below = f"{below[0] * sc.controller.dt:.1f} s" if below.size else "-"
    return (f"{float(d.min()):.2f} | {int((d < R_C).sum())} | {changed} | {len(infeasible)} | {first_inf} | "
            f"{first_below}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--intruders", action="store_true")
    ap.add_argument("--swap", action="store_true")
    ap.add_argument("--crossing", action="store_true")
    args = ap.parse_args(argv)
    head = "closest (m) | follower-steps below R_c | steps changed | infeasible steps | first infeasible | first below"
    if args.intruders:
        print(f"| X1 | filter: others' bound (m/s^2), T_b (s) | {head} |")
        lagless = {"mu": 0.0, "airframe_lag_t_s": 0.0, "airframe_lag_n_s": 0.0}
        for kind, initial in INTRUDERS.items():
            for label, keys in [("no filter", {"safety_filter": False})] + [
                    (f"{am:g}, {tb:g}", {"safety_filter": True, "safety_other_accel_max_mps2": am,
                                         "safety_horizon_s": tb}) for am in (19.62, 9.84, 2.0) for tb in (1.5, 3.0)]:
                doc = cub_doc("point_mass", 60.0, **lagless, **keys)
                doc["intruders"] = {"X1": {"initial": initial}}
                print(f"| {kind} | {label} | {_fly(doc)} |", flush=True)
    if args.swap:
        print(f"| JSBSim Cubs, mission II swap | filter | {head} |")
        slots = {"F1": {"rho_d_m": 70.0, "theta_d_deg": 45.0}, "F2": {"rho_d_m": 70.0, "theta_d_deg": -45.0}}
        for label, keys in (("no filter", {}), ("2 g, 1.5 s", {"safety_filter": True}),
                            ("9.84, 1.5 s", {"safety_filter": True, "safety_other_accel_max_mps2": 9.84}),
                            ("9.84, 3 s", {"safety_filter": True, "safety_other_accel_max_mps2": 9.84,
                                           "safety_horizon_s": 3.0})):
            doc = cub_doc("jsbsim", 80.0, mu=0.0, **keys)
            doc["missions"][1]["slots"] = slots
            print(f"| swap | {label} | {_fly(doc)} |", flush=True)
    if args.crossing:
        print(f"| intruder_crossing_jsbsim | filter | {head} |")
        path = CUB.parent / "intruder_crossing_jsbsim.yaml"
        for mode, mu in (("auto", 1.0e4), ("nmpcf-m", 0.0)):
            for label, keys in (("no filter", {}), ("2 g, 1.5 s", {"safety_filter": True}),
                                ("9.84, 3 s", {"safety_filter": True, "safety_other_accel_max_mps2": 9.84,
                                               "safety_horizon_s": 3.0})):
                doc = yaml.safe_load(path.read_text(encoding="utf-8"))
                doc["controller"].update(mu=mu, **keys)
                print(f"| {mode}, mu = {mu:g} | {label} | {_fly(doc, mode, path)} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
