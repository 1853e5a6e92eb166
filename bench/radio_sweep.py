"""NMPCF against NMPCF-M (and auto) as the radio degrades, in-process (issue 28): ROBUSTNESS.md's radio table.

    .venv/bin/python -m bench.radio_sweep --seeds 20 --json /tmp/radio_sweep.json

Per scenario (the paper's, ideal sensors; paper_noisy) and radio setting (latency alone with the default age
bound intent_max_age_s = 1 s, and 2 s with a 3 s bound; independent loss alone; one Gilbert-Elliott burst
setting), each mode over the seeds (the seed of the sensors' noise and of the radio's losses). NMPCF-M does not
listen to the radio: flown once per seed. A setting without loss on ideal sensors is the same flight for every
seed: flown once. Columns: mean and p90 over runs of the terminal |rho - rho_d| of every mission and follower
(Table 4's terminal distance), the RMS distance to the slot over the whole flight, the closest approach of any
two vehicles over all runs, the share of steps flown with the leader's intent, and (auto) the largest change of
a follower's command between two steps within 1 s of a switch intent <-> estimate (not in the first 2 s nor
within 1 s of a slot change, where every mode's command jumps), beside NMPCF-M's at the same steps.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.metrics import mission_metrics, slot_errors
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.scenario.model import Burst, RadioModel
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("paper", "paper_noisy")
LATENCIES = (0.0, 0.1, 0.3, 0.5, 1.0, 2.0)
LOSSES = (0.1, 0.3, 0.5, 0.8)
BURST = Burst(p_good_to_bad=0.02, p_bad_to_good=0.1, loss_bad=1.0)
"""Mean loss 1/6, spells of 10 intents (1 s) on average: as long as the age bound."""


def settings() -> list[tuple[str, RadioModel]]:
    """(label, radio) of every radio setting."""
    out = [(f"latency {v:g} s", RadioModel(latency_s=v)) for v in LATENCIES]
    out.append(("latency 2 s, age bound 3 s", RadioModel(latency_s=2.0, intent_max_age_s=3.0)))
    out += [(f"loss {p:g}", RadioModel(loss_probability=p)) for p in LOSSES]
    out.append(("burst 0.02/0.1 (17 %, 1 s)", RadioModel(burst=BURST)))
    return out


def fly(sc: Scenario, mode: str, seed: int) -> dict[str, Any]:
    """One flight's numbers: terminal errors (missions x followers), closest approach, intent share, switch jump."""
    s = run_scenario(sc, mode, seed=seed)
    ms = mission_metrics(sc, s.states, s.commands)
    terminal = [e["terminal_range_error_m"] for m in ms for e in m["followers"].values()]
    used = s.intent_used
    du = np.linalg.norm(np.diff(s.commands[:, 1:], axis=0), axis=2)  # (K-1, F) [m/s^2]
    switch = used[1:] != used[:-1]
    near = np.zeros_like(switch)  # steps within 1 s of a switch of that follower (the fade included)
    w = int(round(1.0 / sc.controller.dt))
    for k, f in zip(*np.nonzero(switch)):
        near[max(k - w, 0):k + w + 1, f] = True
    near[:2 * w] = False  # not the first 2 s (every mode's command jumps while the filters converge) ...
    for m in sc.missions[1:]:  # ... nor the steps of a slot change
        km = int(round(m.start / sc.controller.dt))
        near[max(km - w - 1, 0):km + w + 1] = False
    slot = slot_errors(sc, s.states)
    return {"terminal": terminal, "min_distance": min(m["team_min_distance_m"] for m in ms),
            "rms_slot": float(np.sqrt(np.nanmean(slot**2))),
            "intent_share": float(used[:, 0].mean()), "switches": int(switch.sum()),
            "switch_jump": float(du[near].max()) if near.any() else 0.0, "near": near, "du": du}


def jump_reference(runs: list[dict[str, Any]], ref: dict[int, dict[str, Any]], seeds: list[int]) -> float:
    """NMPCF-M's largest command change (same seed) at the steps near the switches of ``runs``: what the
    command changes anyway there."""
    vals = [float(ref[s]["du"][r["near"]].max()) for r, s in zip(runs, seeds) if r["near"].any()]
    return max(vals) if vals else 0.0


def cell(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Aggregate of one (scenario, setting, mode)."""
    term = np.array([x for r in runs for x in r["terminal"]])
    worst = np.array([max(r["terminal"]) for r in runs])
    return {"runs": len(runs), "terminal_mean_m": float(term.mean()), "terminal_p90_m": float(np.percentile(term, 90)),
            "worst_p90_m": float(np.percentile(worst, 90)),
            "rms_slot_m": float(np.mean([r["rms_slot"] for r in runs])),
            "min_distance_m": min(r["min_distance"] for r in runs),
            "intent_share": float(np.mean([r["intent_share"] for r in runs])),
            "switches": float(np.mean([r["switches"] for r in runs])),
            "switch_jump_mps2": max(r["switch_jump"] for r in runs)}



def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per cell (default 10)")
    ap.add_argument("--json", type=Path, default=None, help="write every cell here")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        ap.error(f"--seeds {args.seeds}: must be >= 1")
    cells: list[dict[str, Any]] = []
    for name in SCENARIOS:
        base = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml")
        ideal = base.sensors.range_noise == 0 and base.sensors.los_noise == 0 and base.sensors.dropout == 0
        seeds = list(range(args.seeds))
        ref_runs = {s: fly(base, "nmpcf-m", s) for s in ([0] if ideal else seeds)}
        ref = cell(list(ref_runs.values()))
        cells.append({"scenario": name, "setting": "any", "mode": "nmpcf-m", **ref})
        for label, radio in settings():
            sc = dataclasses.replace(base, radio=radio)
            flown = [0] if ideal and radio.loss_probability == 0 and radio.burst is None else seeds
            for mode in ("nmpcf", "auto"):
                runs = [fly(sc, mode, s) for s in flown]
                c = cell(runs)
                c["switch_jump_nmpcf_m_mps2"] = jump_reference(runs, ref_runs if not ideal else
                                                               dict.fromkeys(flown, ref_runs[0]), flown)
                cells.append({"scenario": name, "setting": label, "mode": mode, **c})
                print(f"{name:12s} {label:28s} {mode:8s} mean {c['terminal_mean_m']:6.2f} m  p90 "
                      f"{c['terminal_p90_m']:6.2f} m  rms slot {c['rms_slot_m']:6.2f} m  min dist "
                      f"{c['min_distance_m']:6.1f} m  intent "
                      f"{c['intent_share']:.2f}  jump {c['switch_jump_mps2']:.2f} "
                      f"(nmpcf-m {c['switch_jump_nmpcf_m_mps2']:.2f})", file=sys.stderr, flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(cells, indent=1) + "\n")
    print(table(cells))
    return 0


def table(cells: list[dict[str, Any]]) -> str:
    """The Markdown table: one row per (scenario, setting), NMPCF, auto and the NMPCF-M reference side by side."""
    head = ("| scenario | radio | runs | terminal mean / p90 (m): NMPCF | auto | NMPCF-M | RMS slot error (m): NMPCF "
            "| auto | NMPCF-M | min dist NMPCF / auto (m) | leader intent share NMPCF / auto | "
            "auto max step change near a switch; NMPCF-M's there (m/s^2) |")
    rows = [head, "|" + "---|" * 12]
    for name in SCENARIOS:
        ref = next(c for c in cells if c["scenario"] == name and c["mode"] == "nmpcf-m")
        for label, _ in settings():
            n, a = (next(c for c in cells if c["scenario"] == name and c["setting"] == label and c["mode"] == m)
                    for m in ("nmpcf", "auto"))
            rows.append(f"| {name} | {label} | {n['runs']} | "
                        + " | ".join(f"{c['terminal_mean_m']:.2f} / {c['terminal_p90_m']:.2f}" for c in (n, a, ref))
                        + " | " + " | ".join(f"{c['rms_slot_m']:.2f}" for c in (n, a, ref))
                        + f" | {n['min_distance_m']:.1f} / {a['min_distance_m']:.1f} | "
                        f"{n['intent_share']:.2f} / {a['intent_share']:.2f} | "
                        f"{a['switch_jump_mps2']:.2f}; {a['switch_jump_nmpcf_m_mps2']:.2f} |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
