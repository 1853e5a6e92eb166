"""Where the flight-test cell's terminal error comes from (issue 28): the cell with one ingredient taken out at a time.

    .venv/bin/python bench/flight_test_budget.py [--seeds 0 30] [--tried] [--noise-scales 0.577 0.5]

The cell is ``config/campaigns/jsbsim_energy.yaml``'s "light, 0.1 s compensated" (J3Cubs trading height for speed,
light turbulence, 0.1 s of sensing latency compensated, 1x noise: 1 m, 0.5 deg, 10 % dropout, estimated rates),
NMPCF-M, flown in-process with the campaign's own scenario for each seed. Rows: as the cell; ideal sensors (no noise,
no dropout, the latency kept); still air; no latency; NMPCF (the leader's intent over the radio instead of the
estimate); with ``--tried``, ideas measured and not kept (``TRIED``); with ``--noise-scales``, the cell with its range
and LOS noise scaled (1 / sqrt(k): what averaging k independent measurements a control step would give, a camera at
k times the control rate, which ``sensors.rate_hz`` cannot fly). Per row: terminal range error abs(rho - rho_d)
over the three missions and two followers (p50, p90, max) and the RMS of the range error over each mission's last
10 s (median, p90): the terminal snapshot and the wander around it. Not a timing; every figure is a function of
the code.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.campaign.spec import apply_axes, load_campaign
from nmpc_formation.core.follower import FollowerController
from nmpc_formation.core.offset_free import achieved_accel
from nmpc_formation.core.scenario import Scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario

CAMPAIGN = Path(__file__).resolve().parents[1] / "config" / "campaigns" / "jsbsim_energy.yaml"
CELL = "light, 0.1 s compensated"


def _ideal(sc: Scenario) -> Scenario:
    return dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, range_noise=0.0, los_noise=0.0,
                                                                dropout=0.0))


ROWS: tuple[tuple[str, Any, str], ...] = (
    ("the cell (NMPCF-M)", lambda sc: sc, "nmpcf-m"),
    ("ideal sensors (latency kept)", _ideal, "nmpcf-m"),
    ("still air", lambda sc: dataclasses.replace(sc, wind=None), "nmpcf-m"),
    ("no latency", lambda sc: dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, latency_s=0.0)),
     "nmpcf-m"),
    ("NMPCF (the intent over the radio)", lambda sc: sc, "nmpcf"),
)


def _scaled(factor: float) -> Any:
    def change(sc: Scenario) -> Scenario:
        m = sc.sensors
        return dataclasses.replace(sc, sensors=dataclasses.replace(m, range_noise=m.range_noise * factor,
                                                                    los_noise=m.los_noise * factor))
    return change


def _achieved_track(self, meas):  # type: ignore[no-untyped-def]
    """``FollowerController._track`` as with ``offset_free``'s first part alone: the tracker predicts over the last
    step with the acceleration the follower flew (its measured V and gamma), not the one it asked for."""
    last = self._history.last()
    if last is not None and meas.t > last[0] + 1e-9:
        t0, v0, g0, u0 = last
        self._history.replace_last_input(achieved_accel(v0, g0, float(meas.own[0]), float(meas.own[1]),
                                                        meas.t - t0, u0))
    return self.tracks.update(meas)


TRIED: tuple[tuple[str, Any], ...] = (
    ("the tracker on the achieved own acceleration (patched)", _achieved_track),
)
"""(name, ``FollowerController._track`` in its place): the cell flown with the follower patched (not a key)."""


def _errors(sc: Scenario, mode: str, seed: int) -> tuple[list[float], list[float]]:
    """(terminal abs(rho - rho_d), RMS of rho - rho_d over the last 10 s) per mission and follower [m]."""
    s = run_scenario(sc, mode, seed=seed)
    dt = sc.controller.dt
    term, rms = [], []
    for m in sc.missions:
        ke = int(round(m.end / dt))
        ks = max(0, ke - int(round(10.0 / dt)))
        for i, f in enumerate(sc.followers, start=1):
            e = np.hypot(*(s.states[ks:ke + 1, 0, :2] - s.states[ks:ke + 1, i, :2]).T) - m.slots[f.name][0]
            term.append(abs(float(e[-1])))
            rms.append(float(np.sqrt(np.mean(e ** 2))))
    return term, rms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 30), metavar=("START", "STOP"))
    ap.add_argument("--tried", action="store_true", help="also the ideas measured and not kept (TRIED)")
    ap.add_argument("--noise-scales", type=float, nargs="*", default=(), metavar="F",
                    help="also the cell with its range and LOS noise times F (0 < F)")
    args = ap.parse_args()
    if any(not f > 0.0 for f in args.noise_scales):
        ap.error(f"--noise-scales {args.noise_scales}: every factor must be > 0")
    seeds = range(*args.seeds)
    runs = [r for r in load_campaign(CAMPAIGN).runs
            if r.config["variant"]["name"] == CELL and r.config["mode"] == "nmpcf-m" and r.config["seed"] in seeds]
    print(f"| {len(runs)} seeds ({args.seeds[0]}-{args.seeds[1] - 1}) | terminal p50 / p90 / max (m) "
          "| last 10 s RMS median / p90 (m) |")
    print("|---|---|---|")
    rows = [(name, change, mode, None) for name, change, mode in ROWS]
    rows += [(name, lambda sc: sc, "nmpcf-m", track) for name, track in TRIED] if args.tried else []
    rows += [(f"noise x {f:g} (range and LOS)", _scaled(f), "nmpcf-m", None) for f in args.noise_scales]
    inner = FollowerController._track
    for name, change, mode, track in rows:
        term, rms = [], []
        FollowerController._track = track or inner  # type: ignore[method-assign]
        try:
            for r in runs:
                sc = change(parse_scenario(apply_axes(r.config), f"flight_test_budget seed {r.config['seed']}"))
                t, q = _errors(sc, mode, int(r.config["seed"]))
                term += t
                rms += q
        finally:
            FollowerController._track = inner  # type: ignore[method-assign]
        a, b = np.array(term), np.array(rms)
        print(f"| {name} | {np.median(a):.2f} / {np.percentile(a, 90):.2f} / {a.max():.2f} | "
              f"{np.median(b):.2f} / {np.percentile(b, 90):.2f} |", flush=True)


if __name__ == "__main__":
    main()
