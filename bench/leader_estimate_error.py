"""How well an NMPCF-M follower knows the leader's acceleration, per mission (docs/jsbsim.md, "Mission I's join").

    .venv/bin/python bench/leader_estimate_error.py            # paper_jsbsim (J3Cubs) and paper (point mass), seed 0

Not a timing. The leader's flown acceleration is taken from its true ground track (dV/dt and V dgamma/dt, central
differences), the follower's estimate from ``Series.estimate``; ideal sensors and 1x noise (1 m, 0.5 deg, 10 %
dropout, estimated rates). Prints the RMS estimate error of a_T and a_N per follower and mission beside the RMS of
the leader's own a_N.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
NOISE = {"range_noise_m": 1.0, "los_noise_deg": 0.5, "dropout_probability": 0.1, "rates": "estimated"}


def errors(path: Path, noisy: bool, seed: int) -> list[tuple[str, str, float, float, float]]:
    """(mission, follower, RMS a_T error, RMS a_N error, RMS leader a_N) [m/s^2] of one NMPCF-M flight."""
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    if noisy:
        doc["sensors"].update(NOISE)
    sc = parse_scenario(doc, str(path))
    s = run_scenario(sc, "nmpcf-m", seed=seed)
    dt = sc.controller.dt
    v, gamma = s.states[:, 0, 2], np.unwrap(s.states[:, 0, 3])
    a_t, a_n = np.gradient(v, dt), v * np.gradient(gamma, dt)
    out = []
    for m in sc.missions:
        a, b = round(m.start / dt), round(m.end / dt)
        for i, f in enumerate(sc.followers):
            e = s.estimate[a:b, i, 0]  # (k, 2) follower i's estimate of the leader (others: leader first)
            out.append((m.name, f.name, float(np.sqrt(np.mean((e[:, 0] - a_t[a:b]) ** 2))),
                        float(np.sqrt(np.mean((e[:, 1] - a_n[a:b]) ** 2))), float(np.sqrt(np.mean(a_n[a:b] ** 2)))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print("| scenario | sensors | mission | follower | RMS error of the leader's a_T / a_N (m/s^2) | RMS of its a_N |")
    print("|---|---|---|---|---|---|")
    for name in ("paper_jsbsim", "paper"):
        for noisy in (False, True):
            for mission, f, et, en, an in errors(ROOT / "config" / "scenarios" / f"{name}.yaml", noisy, args.seed):
                sensors = "1x noise" if noisy else "ideal"
                print(f"| {name} | {sensors} | {mission} | {f} | {et:.2f} / {en:.2f} | {an:.2f} |")


if __name__ == "__main__":
    main()
