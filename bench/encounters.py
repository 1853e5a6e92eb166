"""The safety filter's encounter figures of docs/safety_filter.md (issue 27), in-process, NMPCF-M, ideal sensors.

    .venv/bin/python bench/encounters.py            # the shipped encounters, mu in {0, 1e4} x filter off / on
    .venv/bin/python bench/encounters.py --pursuit  # the adversarial intruder of test_encounters.py, 16 cases
    .venv/bin/python bench/encounters.py --pursuit --target leader  # ... at the leader, blind and avoiding

Not a timing: every figure is a function of the code (the closest any vehicle came to a follower, follower-steps
below R_c, the filter's steps changed and infeasible; for the pursuit the first infeasible step and the first below
R_c).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import yaml

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("intruder_head_on", "intruder_crossing", "intruder_overtaking", "intruder_pursuit", "failed_follower",
             "four_followers_swap")


def _flown(sc, s) -> tuple[float, int, int, int]:  # type: ignore[no-untyped-def]
    d = min_pair_distance(s.states)[:, 1:len(sc.followers) + 1]
    saf = s.meta.get("safety", {})
    return (float(d.min()), int((d < sc.controller.collision_radius).sum()),
            sum(v["safety_interventions"] for v in saf.values()), sum(v["safety_infeasible"] for v in saf.values()))


def encounters() -> None:
    print("| scenario | mu | filter | closest to a follower (m) | follower-steps below R_c | changed | infeasible |")
    print("|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        base = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml")
        for mu, on in ((0.0, False), (0.0, True), (1e4, False), (1e4, True)):
            sc = dataclasses.replace(base, controller=dataclasses.replace(base.controller, mu=mu, safety_filter=on))
            closest, below, changed, infeasible = _flown(sc, run_scenario(sc, "nmpcf-m"))
            print(f"| {name} | {mu:g} | {'on' if on else 'off'} | {closest:.2f} | {below} | {changed} | {infeasible} |",
                  flush=True)


def pursuit(speed: float, side: str, mu: float, target: str = "followers",
            leader_avoids: bool = False) -> tuple[object, object, list[int]]:
    """paper.yaml to 60 s, the filter on, X1 pursuing ``target`` at 2 g (as test_encounters._pursued)."""
    raw = yaml.safe_load((ROOT / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"].update(mu=mu, safety_filter=True)
    raw["leader"]["safety_filter"] = leader_avoids
    raw.pop("reference")
    start = {"ahead": [-speed, 0.0, 900.0, 0.0], "abeam": [0.0, -speed, 400.0, 700.0],
             "behind": [speed, 0.0, -500.0, 0.0], "across": [0.0, speed, 500.0, -700.0]}[side]
    raw["intruders"] = {"X1": {"initial": start, "pursuit": {"accel_mps2": 19.62, "target": target}}}
    sc = dataclasses.replace(parse_scenario(raw, "paper.yaml"), duration=60.0)
    s = run_scenario(sc, "nmpcf-m")
    return sc, s, s.infeasible_steps()


def pursuits(mu: float) -> None:
    print(f"mu = {mu:g}")
    print("| X1 speed (m/s) | side | closest to a follower (m) | follower-steps below R_c | changed | infeasible "
          "| first infeasible (s) | first below R_c (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for speed in (30.0, 45.0, 55.0, 80.0):
        for side in ("ahead", "abeam", "behind", "across"):
            sc, s, inf = pursuit(speed, side, mu)
            closest, below, changed, infeasible = _flown(sc, s)
            d = min_pair_distance(s.states)[:, 1:3]  # type: ignore[attr-defined]
            first = np.flatnonzero((d < 30.0).any(axis=1))
            dt = sc.controller.dt  # type: ignore[attr-defined]
            print(f"| {speed:g} | {side} | {closest:.2f} | {below} | {changed} | {infeasible} | "
                  f"{inf[0] * dt:.1f} | " if inf else f"| {speed:g} | {side} | {closest:.2f} | {below} | {changed} | "
                  f"{infeasible} | - | ", end="")
            print(f"{first[0] * dt:.1f} |" if first.size else "- |", flush=True)


def leader_pursuits() -> None:
    """X1 pursuing the leader: blind (the followers' filters only) against ``leader.safety_filter``."""
    print("| X1 speed (m/s) | side | closest to the leader, blind (m) | avoiding (m) | leader: steps changed "
          "| infeasible | first infeasible (s) | first below R_c (s) | closest to a follower, avoiding (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for speed in (30.0, 45.0, 55.0, 80.0):
        for side in ("ahead", "abeam", "behind", "across"):
            blind = float(min_pair_distance(pursuit(speed, side, 1e4, "leader")[1].states)[:, 0].min())  # type: ignore[attr-defined]
            sc, s, _ = pursuit(speed, side, 1e4, "leader", leader_avoids=True)
            d = min_pair_distance(s.states)  # type: ignore[attr-defined]
            saf = s.meta["leader_safety"]  # type: ignore[attr-defined]
            inf = saf["infeasible_steps"]
            dt = sc.controller.dt  # type: ignore[attr-defined]
            first = np.flatnonzero(d[:, 0] < sc.controller.collision_radius)  # type: ignore[attr-defined]
            print(f"| {speed:g} | {side} | {blind:.2f} | {d[:, 0].min():.2f} | {saf['safety_interventions']} | "
                  f"{saf['safety_infeasible']} | {f'{inf[0] * dt:.1f}' if inf else '-'} | "
                  f"{f'{first[0] * dt:.1f}' if first.size else '-'} | {d[:, 1:len(sc.followers) + 1].min():.2f} |",
                  flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pursuit", action="store_true", help="the adversarial intruder's 16 cases instead")
    ap.add_argument("--mu", type=float, default=0.0, help="with --pursuit: the NMPC's collision weight (default 0)")
    ap.add_argument("--target", choices=("followers", "leader"), default="followers",
                    help="with --pursuit: whom X1 pursues (leader: blind against leader.safety_filter, mu = 1e4)")
    args = ap.parse_args()
    if args.pursuit and args.target == "leader":
        leader_pursuits()
    elif args.pursuit:
        pursuits(args.mu)
    else:
        encounters()


if __name__ == "__main__":
    main()
