"""The paper's missions in wind and turbulence, point mass and J3Cubs, in-process: what the air costs the formation.

    .venv/bin/python -m bench.wind_table [--seeds 0 1 2 3 4] [--modes nmpcf nmpcf-m] [--truths point_mass jsbsim]

Flies config/scenarios/paper.yaml (point mass) and config/scenarios/paper_jsbsim.yaml (J3Cubs, the Cub's envelope)
per mode in four airs: calm (no ``wind`` key), a steady 5 m/s from the north (``wind.north_mps: -5``), light and
moderate turbulence (MIL-F-8785C, in still air), each over the given seeds (ideal sensors: the seed draws the
gusts only). Prints per (truth, mode, air): the terminal abs(rho - rho_d) over every mission and follower, p50 and
p90 over the seeds' runs, and the worst; the team's smallest distance (the lowest over the seeds); for the Cubs the
share of FDM steps a follower's throttle sat at a limit, its largest bank, the share of control steps its bank
command sat at the autopilot's 50 deg, the share of FDM steps its aileron sat at a limit (means over followers and
seeds), the lowest true airspeed; flights that ended in a TruthError (stall, upset, ground) are counted, not averaged.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.errors import TruthError
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "config" / "scenarios"
AIRS: dict[str, WindModel | None] = {"calm": None, "5 m/s from N": WindModel(north=-5.0),
                                     "light": WindModel(turbulence="light"),
                                     "moderate": WindModel(turbulence="moderate"),
                                     "severe": WindModel(turbulence="severe")}


def fly(sc: Scenario, mode: str, seed: int) -> dict[str, Any]:
    """One flight's figures: terminal range errors (every mission and follower), smallest distance, the share of
    measurements the followers' trackers refused, Eq. 1's one-step residual of the followers' motion over the air
    mass and over the ground, and for the Cubs the followers' shares at a throttle and aileron limit, their largest
    bank and lowest airspeed."""
    s = run_scenario(sc, mode, seed=seed)
    ms = mission_metrics(sc, s.states, s.commands)
    out_terminal = [m["followers"][f.name]["terminal_range_error_m"] for m in ms for f in sc.followers]
    out: dict[str, Any] = {"team_min": min(m["team_min_distance_m"] for m in ms)}
    refused = sum(sum(v.values()) for v in s.meta["gate_refusals"].values())
    out["refused"] = refused / (s.commands.shape[0] * len(sc.followers) * len(sc.followers))
    w = np.zeros(2) if sc.wind is None else np.array([sc.wind.east, sc.wind.north])
    for frame, wind in (("air", w), ("ground", np.zeros(2))):
        out[f"res_{frame}"] = residual(s.states[:, 1:], s.commands[:, 1:], wind, sc.controller.dt)
    out["terminal"] = out_terminal
    truth = s.meta["truth"]
    if truth["model"] == "jsbsim":
        per = [truth["vehicles"][n] for n in sc.names[1:]]
        out["throttle"] = float(np.mean([v["saturated_share"]["throttle"] for v in per]))
        out["bank_max"] = max(v["bank_max_deg"] for v in per)
        out["aileron"] = float(np.mean([v["saturated_share"]["aileron"] for v in per]))
        out["airspeed_min"] = min(v["airspeed_min_mps"] for v in per)
        out["bank_limited"] = float(np.mean([v["bank_limited_share"] for v in per]))
    return out


def residual(states: np.ndarray, commands: np.ndarray, wind: np.ndarray, dt: float) -> tuple[float, float]:
    """RMS over the followers and steps of what Eq. 1 with the commanded (a_T, a_N) misses of the followers' motion
    in one step [m/s^2], tangential and normal, in the frame moving with ``wind`` (east, north; 0: the ground)."""
    v = states[:, :, 2:3] * np.stack([np.cos(states[:, :, 3]), np.sin(states[:, :, 3])], axis=-1) - wind
    speed, course = np.hypot(v[..., 0], v[..., 1]), np.arctan2(v[..., 1], v[..., 0])
    a_t = np.diff(speed, axis=0) / dt
    a_n = 0.5 * (speed[1:] + speed[:-1]) * np.angle(np.exp(1j * np.diff(course, axis=0))) / dt
    return (float(np.sqrt(np.mean((a_t - commands[..., 0]) ** 2))),
            float(np.sqrt(np.mean((a_n - commands[..., 1]) ** 2))))


def cell(sc: Scenario, mode: str, seeds: list[int]) -> str:
    runs, failed = [], []
    for seed in seeds:
        try:
            runs.append(fly(sc, mode, seed))
        except TruthError as exc:
            failed.append(f"seed {seed}: {exc}")
    note = "".join(f"\n  {f}" for f in failed)
    if not runs:
        return f"| {len(failed)} |" + " - |" * 9 + note
    terminal = np.concatenate([r["terminal"] for r in runs])
    p50, p90 = np.percentile(terminal, [50, 90])
    team_min = min(r["team_min"] for r in runs)
    refused = 100.0 * np.mean([r["refused"] for r in runs])
    res = {f: np.mean([r[f"res_{f}"] for r in runs], axis=0) for f in ("air", "ground")}
    if "throttle" in runs[0]:
        thr = f"{100.0 * np.mean([r['throttle'] for r in runs]):.0f} %"
        limited = 100.0 * np.mean([r["bank_limited"] for r in runs])
        aileron = 100.0 * np.mean([r["aileron"] for r in runs])
        bank = (f"{max(r['bank_max'] for r in runs):.0f} deg / {limited:.1f} % / {aileron:.1f} % / "
                f"{min(r['airspeed_min'] for r in runs):.1f}")
    else:
        thr = bank = "-"
    return (f"| {len(failed)} | {p50:.2f} | {p90:.2f} | {terminal.max():.2f} | {team_min:.1f} | {refused:.1f} % "
            f"| {res['air'][0]:.2f} / {res['air'][1]:.2f} | {res['ground'][0]:.2f} / {res['ground'][1]:.2f} "
            f"| {thr} | {bank} |" + note)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="wind_table", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    ap.add_argument("--modes", nargs="+", default=["nmpcf", "nmpcf-m"])
    ap.add_argument("--truths", nargs="+", default=["point_mass", "jsbsim"], choices=["point_mass", "jsbsim"])
    ap.add_argument("--airs", nargs="+", default=list(AIRS)[:4], choices=list(AIRS))
    args = ap.parse_args(argv)
    scenarios = {"point_mass": load_scenario(SCENARIOS / "paper.yaml"),
                 "jsbsim": load_scenario(SCENARIOS / "paper_jsbsim.yaml")}
    print(f"seeds {args.seeds}; terminal abs(rho - rho_d) over every mission and follower of every seed's run (m)")
    print("| truth, scenario | mode | air | TruthError | terminal p50 (m) | p90 (m) | worst (m) "
          "| smallest distance (m) | tracker refusals | Eq. 1 residual over the air mass, a_T / a_N (m/s^2) "
          "| over the ground | throttle at a limit | largest bank / bank command at 50 deg / aileron at a limit "
          "/ lowest airspeed (m/s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for truth in args.truths:
        base = scenarios[truth]
        label = "point mass, paper.yaml" if truth == "point_mass" else "J3Cubs, paper_jsbsim.yaml"
        for mode in args.modes:
            for air in args.airs:
                sc = dataclasses.replace(base, wind=AIRS[air])
                print(f"| {label} | {mode} | {air} " + cell(sc, mode, args.seeds), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
