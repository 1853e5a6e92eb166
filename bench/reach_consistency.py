"""Does a teammate stay in the team's envelope box (issue 27; core.reach, ``controller.safety_teammate_envelope``)?

    .venv/bin/python bench/reach_consistency.py [--seeds 0 3]

The filter's envelope box assumes that a teammate flies inside the controller's box (a_T in [a_t_min, a_t_max],
abs(a_N) <= a_n_max): then its deviation from the straight line along its velocity stays in ``core.reach``'s box.
Truth is not the point mass: a J3Cub behind its autopilot rolls, overshoots, trades height for speed and is pushed by
gusts. Here every vehicle of a flight (leader and followers) is checked against the box on its true path: from
every step k, at every backup sample t = 0.1 .. 3.1 s, the true position against p_k + V_k t along gamma_k and the
box at the true V_k (no estimate, no sigma: the assumption alone). Printed per case: the share of (k, t) outside,
the excess beyond the box (p99 of those outside, max) [m], the largest excess at t <= 1 s, and the residual
acceleration r that would contain every path (max of 2 excess / t^2 [m/s^2]: the box grown by r t^2 / 2 on every
side, ``controller.safety_teammate_residual_mps2``). Flights: NMPCF-M, 1x
noise (the sensing noise moves the followers' commands, not the check), paper_jsbsim.yaml in still air, light and
moderate turbulence, and paper_jsbsim_energy.yaml (a_T envelope +-1.0 m/s^2, the energy trade) in light turbulence.
A function of the code; not a timing.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from nmpc_formation.core.reach import envelope_box
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.simulator import run_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"
TIMES = 0.1 + 0.1 * np.arange(31)  # the filter's samples with dt = 0.1 s and 3 s backups [s]
CASES = (("paper_jsbsim, still air", "paper_jsbsim.yaml", "none"),
         ("paper_jsbsim, light", "paper_jsbsim.yaml", "light"),
         ("paper_jsbsim, moderate", "paper_jsbsim.yaml", "moderate"),
         ("paper_jsbsim_energy, light", "paper_jsbsim_energy.yaml", "light"))


def excess(states: np.ndarray, dt: float, box: tuple[float, float, float], stride: int = 2) -> np.ndarray:
    """(starts, J) how far [m] (0: inside) each vehicle's true path is outside its box at each of TIMES, from
    every ``stride``-th step; ``states`` (K, N, 4) [X, Y, V, gamma]."""
    lags = np.rint(TIMES / dt).astype(int)
    out = []
    for i in range(states.shape[1]):
        for k in range(0, states.shape[0] - lags[-1], stride):
            x0, y0, v0, g0 = states[k, i]
            ext = envelope_box(v0, TIMES, box)
            d = states[k + lags, i, :2] - (np.array([x0, y0]) + v0 * TIMES[:, None] * np.array([np.cos(g0),
                                                                                                 np.sin(g0)]))
            along = d[:, 0] * np.cos(g0) + d[:, 1] * np.sin(g0)
            across = d[:, 1] * np.cos(g0) - d[:, 0] * np.sin(g0)
            out.append(np.maximum.reduce([ext[:, 0] - along, along - ext[:, 1], np.abs(across) - ext[:, 2],
                                          np.zeros(TIMES.size)]))
    return np.array(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 3), metavar=("START", "STOP"))
    args = ap.parse_args(argv)
    print(f"| seeds {args.seeds[0]}-{args.seeds[1] - 1}, every vehicle | box (a_T min, a_T max, a_N max) "
          "| (k, t) outside | excess p99 / max (m) | max at t <= 1 s (m) | residual to contain all (m/s^2) |")
    print("|---|---|---|---|---|---|")
    for label, name, turbulence in CASES:
        base = load_scenario(SCENARIOS / name)
        rows = []
        for seed in range(*args.seeds):
            sc = dataclasses.replace(base, sensors=dataclasses.replace(
                base.sensors, range_noise=1.0, los_noise=0.5, dropout=0.1, rates="estimated"),
                wind=None if turbulence == "none" else WindModel(0.0, 0.0, turbulence))
            s = run_scenario(sc, "nmpcf-m", seed=seed)
            c = sc.controller
            box = (c.a_t_min if c.a_t_min is not None else -c.u_max, c.a_t_max if c.a_t_max is not None else c.u_max,
                   c.a_n_max if c.a_n_max is not None else c.u_max)
            rows.append(excess(s.states, c.dt, box))
        e = np.concatenate(rows)
        out = e[e > 0.0]
        early = e[:, TIMES <= 1.0 + 1e-9]
        print(f"| {label} | {box[0]:g}, {box[1]:g}, {box[2]:g} | {out.size / e.size:.2%} | "
              f"{(np.percentile(out, 99) if out.size else 0.0):.2f} / {(out.max() if out.size else 0.0):.2f} | "
              f"{early.max():.2f} | {(2.0 * e / TIMES ** 2).max():.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
