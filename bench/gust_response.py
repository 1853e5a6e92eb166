"""How a J3Cub's ground track takes up MIL-F-8785C gusts, beside the point mass's: the figures behind GUST_RESPONSE_S.

    .venv/bin/python -m bench.gust_response [--level moderate] [--seconds 400] [--seed 3]

One aircraft trimmed at 30 m/s, 300 m, commanded (a_T, a_N) = 0, in the level's turbulence (JSBSim's ttMilspec):
per control step the total wind (the gust) and the ground velocity, east (along the track) and north (across).
Prints their standard deviations and, per axis, the gain and the remaining share of a first-order lag fitted from
the gust to the ground velocity for a few time constants; then the same standard deviations of the point mass
(``WindPointMassTruth``) in the same level.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from nmpc_formation.core.scenario.aircraft import find_aircraft
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.truth.jsbsim_fdm import P
from nmpc_formation.core.truth.jsbsim_truth import JsbsimTruth
from nmpc_formation.core.truth.point_mass import WindPointMassTruth

DT = 0.1


def _lagged(g: np.ndarray, tau: float) -> np.ndarray:
    a = np.exp(-DT / tau)
    y = np.zeros_like(g)
    for k in range(1, len(g)):
        y[k] = a * y[k - 1] + (1.0 - a) * g[k - 1]
    return y


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gust_response", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--level", default="moderate", choices=["light", "moderate", "severe"])
    ap.add_argument("--seconds", type=float, default=400.0)
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)
    wind = WindModel(turbulence=args.level)
    n, skip = int(round(args.seconds / DT)), 200
    aircraft = find_aircraft("J3Cub", None)
    if aircraft is None:
        print("gust_response: the jsbsim package ships no J3Cub (pip install -r requirements.txt)", file=sys.stderr)
        return 2
    cub = JsbsimTruth(("L",), aircraft, np.array([[0.0, 0.0, 30.0, 0.0]]), 300.0, DT, wind=wind, seed=args.seed)
    fdm = cub.fdms[0]
    gust, ground = np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        cub.step(np.zeros((1, 2)))
        gust[k] = [fdm._get(P.TOTAL_WIND_EAST), fdm._get(P.TOTAL_WIND_NORTH)]
        ground[k] = [fdm._get(P.V_EAST), fdm._get(P.V_NORTH)]
    gust, ground = gust[skip:], ground[skip:]
    print(f"J3Cub, {args.level}, {args.seconds:g} s: gust std east / north {gust.std(axis=0).round(2).tolist()} m/s, "
          f"ground velocity std {ground.std(axis=0).round(2).tolist()} m/s")
    for ax, name in ((0, "east (along the track)"), (1, "north (across)")):
        g, v = gust[:, ax] - gust[:, ax].mean(), ground[:, ax] - ground[:, ax].mean()
        fits = []
        for tau in (0.5, 1.0, 1.5, 2.0, 3.0, 5.0):
            y = _lagged(g, tau)
            gain = float(y @ v / (y @ y))
            fits.append(f"tau {tau:g} s: gain {gain:.2f}, rest {np.std(v - gain * y) / np.std(v):.2f}")
        print(f"  {name}: " + "; ".join(fits))
    pm = WindPointMassTruth(np.array([[0.0, 0.0, 30.0, 0.0]]), DT, wind, 300.0, args.seed)
    pm_gust, pm_ground = np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        pm.step(np.zeros((1, 2)))
        s = pm.states[0]
        pm_ground[k] = s[2] * np.array([np.cos(s[3]), np.sin(s[3])])
        pm_gust[k] = pm.gusts.gusts()[0] if pm.gusts is not None else 0.0
    pm_gust, pm_ground = pm_gust[skip:], pm_ground[skip:]
    print(f"point mass, {args.level}: gust std east / north {pm_gust.std(axis=0).round(2).tolist()} m/s, "
          f"ground velocity std {pm_ground.std(axis=0).round(2).tolist()} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
