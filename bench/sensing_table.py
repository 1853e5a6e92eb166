"""Sensing as it is, in-process (issue 28, item 2): late, slow and range-dependent measurements, docs/sensing.md.

    .venv/bin/python -m bench.sensing_table --seeds 10 --json /tmp/sensing_table.json

The paper's scenario with 1x noise (config/scenarios/paper_noisy.yaml: range 1 m, LOS 0.5 deg, dropout 0.1, rates
estimated onboard), flown in NMPCF-M and NMPCF over the seeds (the seed of the sensors' noise), per sensing setting:
latency 0 / 0.1 / 0.3 s with and without compensation, capture rate 10 / 5 / 2 Hz, range noise constant or growing
as (rho / 70 m)^2 beyond the slot distance of 70 m, and all three at once. Columns: p50 and p90 over runs of the
terminal |rho - rho_d| of every mission and follower (Table 4's terminal distance), the closest approach of any two
vehicles over all runs, the RMS distance to the slot over the last 15 s of every mission (held, not joined), and
the RMS error of F1's estimate of the leader's [a_T, a_N] against the leader's true acceleration after the first
5 s (NMPCF-M: what it flies on).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.metrics import mission_metrics, slot_errors
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
MODES = ("nmpcf-m", "nmpcf")
RANGE_REF_M = 70.0
"""Where the range noise starts to grow: the paper's slot distance (1 m there, 4 m at 140 m, 8.2 m at 200 m)."""
SETTINGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("as before (0 s, 10 Hz, constant)", {}),
    ("latency 0.1 s, compensated", {"latency_s": 0.1}),
    ("latency 0.1 s, not compensated", {"latency_s": 0.1, "latency_compensation": False}),
    ("latency 0.3 s, compensated", {"latency_s": 0.3}),
    ("latency 0.3 s, not compensated", {"latency_s": 0.3, "latency_compensation": False}),
    ("rate 5 Hz", {"rate_hz": 5.0}),
    ("rate 2 Hz", {"rate_hz": 2.0}),
    ("range noise (rho/70 m)^2", {"range_noise_ref": RANGE_REF_M}),
    ("0.1 s + 5 Hz + range noise, compensated", {"latency_s": 0.1, "rate_hz": 5.0, "range_noise_ref": RANGE_REF_M}),
    ("0.1 s + 5 Hz + range noise, not compensated",
     {"latency_s": 0.1, "rate_hz": 5.0, "range_noise_ref": RANGE_REF_M, "latency_compensation": False}),
)


def with_sensors(sc: Scenario, **sensors: Any) -> Scenario:
    """The scenario with these ``sensors.*`` fields (core names) changed."""
    return dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, **sensors))


def fly(sc: Scenario, mode: str, seed: int) -> dict[str, Any]:
    """One flight's numbers."""
    s = run_scenario(sc, mode, seed=seed)
    ms = mission_metrics(sc, s.states, s.commands)
    terminal = [e["terminal_range_error_m"] for m in ms for e in m["followers"].values()]
    slot = slot_errors(sc, s.states)
    t = np.arange(slot.shape[0]) * sc.controller.dt
    settled = np.zeros(slot.shape[0], dtype=bool)  # the last 15 s of each mission: the formation held, not joined
    for m in sc.missions:
        settled |= (t >= m.end - 15.0) & (t < m.end)
    slot = slot[settled]
    k0 = int(round(5.0 / sc.controller.dt))
    err = s.estimate[k0:, 0, 0, :] - s.commands[k0:, 0, :]  # F1's estimate of the leader against its truth
    return {"terminal": terminal, "min_distance": min(m["team_min_distance_m"] for m in ms),
            "rms_slot": float(np.sqrt(np.nanmean(slot**2))), "accel_rms": float(np.sqrt(np.mean(err**2)))}


def cell(runs: list[dict[str, Any]]) -> dict[str, Any]:
    term = np.concatenate([r["terminal"] for r in runs])
    return {"runs": len(runs), "terminal_p50_m": float(np.percentile(term, 50)),
            "terminal_p90_m": float(np.percentile(term, 90)),
            "min_distance_m": float(min(r["min_distance"] for r in runs)),
            "rms_slot_m": float(np.mean([r["rms_slot"] for r in runs])),
            "leader_accel_rms_mps2": float(np.mean([r["accel_rms"] for r in runs]))}


def table(rows: list[dict[str, Any]]) -> str:
    head = ("| mode | sensing | runs | terminal p50 (m) | p90 (m) | min separation (m) | RMS slot error, held (m) | "
            "F1's leader a_T/a_N error RMS (m/s^2) |")
    out = [head, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['mode']} | {r['setting']} | {r['runs']} | {r['terminal_p50_m']:.2f} | "
                   f"{r['terminal_p90_m']:.2f} | {r['min_distance_m']:.1f} | {r['rms_slot_m']:.2f} | "
                   f"{r['leader_accel_rms_mps2']:.2f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds per cell (0 .. seeds-1)")
    ap.add_argument("--scenario", default=str(ROOT / "config/scenarios/paper_noisy.yaml"))
    ap.add_argument("--json", default="", help="write the rows here")
    ap.add_argument("--modes", default=",".join(MODES), help="comma-separated modes")
    ap.add_argument("--settings", default="", help="comma-separated indices into SETTINGS (default: all)")
    ap.add_argument("--noise-1x", action="store_true",
                    help="fly the scenario with 1x noise (1 m, 0.5 deg, dropout 0.1, rates estimated)")
    a = ap.parse_args(argv)
    base = load_scenario(Path(a.scenario))
    if a.noise_1x:
        base = with_sensors(base, range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, rates="estimated")
    chosen = [SETTINGS[int(i)] for i in a.settings.split(",")] if a.settings else list(SETTINGS)
    rows = []
    t0 = time.perf_counter()
    for mode in a.modes.split(","):
        for label, kw in chosen:
            sc = with_sensors(base, **kw)
            runs = [fly(sc, mode, seed) for seed in range(a.seeds)]
            rows.append({"mode": mode, "setting": label, "sensors": kw, **cell(runs)})
            print(f"{mode:8s} {label:45s} p90 {rows[-1]['terminal_p90_m']:6.2f} m  "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    print(table(rows))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
