"""The launcher's report of a finished run: the per-mission table from the simulator's and the followers' reports,
the followers' solver figures, every refusal, node events and outages, the verdict, and the JSON of ``--json``."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.metrics import approach_line, format_table, intruder_approach, outages
from ..core.results import results_json
from ..core.scenario import Scenario
from ..core.simulator import Series
from .commands import NODE_REPORTS
from .log_faults import log_fault_lines, log_faults

__all__ = ["EXIT_OK", "EXIT_NODE", "EXIT_USAGE", "EXIT_COLLISION", "SLOT_TOL_M", "report", "series_from_reports",
           "refusals_of", "refusal_lines", "report_lacks", "paper_mode", "latency_of", "latency_text"]

EXIT_OK, EXIT_NODE, EXIT_USAGE, EXIT_COLLISION = 0, 1, 2, 3
SLOT_TOL_M = 5.0
"""A follower back from an outage is "in its slot" once within this distance [m] of it."""
SAFETY_COUNTS = ("safety_interventions", "safety_infeasible", "safety_raised")
"""The safety filter's counts a follower's report carries with the filter on (the JSON's ``safety.<F>``)."""


def series_from_reports(sc: Scenario, run_dir: Path, mode: str) -> tuple[Series, NDArray[np.int8], dict[str, Any]]:
    """The core Series of the run (truth and applied commands from the simulator, solver stats from
    each follower's report), the simulator's command source per step and vehicle ((K, V): 0 fresh, 1 held,
    2 straight) and the followers' summaries."""
    rep = np.load(run_dir / "simulator.npz")
    states, commands = rep["states"], rep["commands"]
    steps, nf = commands.shape[0], len(sc.followers)
    iters = np.zeros((steps, nf), dtype=np.int64)
    solve = np.zeros((steps, nf))
    summaries: dict[str, Any] = {}
    for i, f in enumerate(sc.followers):
        path = run_dir / f"follower_{f.name}.json"
        if not path.exists():
            summaries[f.name] = {"missing": True}
            continue
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            it = np.array(doc.pop("iterations"), dtype=np.int64)
            st = np.array([np.nan if x is None else x for x in doc.pop("solve_time_s")], dtype=np.float64)
            iters[: min(steps, it.size), i] = np.where(it >= 0, it, 0)[:steps]
            solve[: min(steps, st.size), i] = np.nan_to_num(st, nan=0.0)[:steps]
        except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
            summaries[f.name] = {"unreadable": f"{type(exc).__name__}: {exc}"}
            continue
        summaries[f.name] = doc
    # as run_scenario's meta: the filter's counts per follower (from its report), each intruder's closest approach
    safety = {f: {key: s[key] for key in SAFETY_COUNTS} for f, s in summaries.items()
              if all(key in s for key in SAFETY_COUNTS)}
    lead = _leader_safety(run_dir) if sc.leader_safety_filter else None
    v = len(sc.all_names)
    series = Series(names=sc.all_names, dt=sc.controller.dt, t=sc.controller.dt * np.arange(steps + 1), states=states,
                    commands=commands, iterations=iters, solve_time=solve, cost=np.zeros((steps, nf)),
                    estimate=np.zeros((steps, nf, v - 1, 2)), intent_used=np.zeros((steps, nf), dtype=bool),
                    meta={"mode": mode, "scenario": sc.name, "wall_time_s": float(rep["wall_time_s"]),
                          "safety": safety, **({} if lead is None else {"leader_safety": lead}),
                          "intruders": intruder_approach(states, nf, sc.all_names)})
    return series, np.asarray(rep["command_source"], dtype=np.int8), summaries


def _leader_safety(run_dir: Path) -> dict[str, Any] | None:
    """leader.safety_filter: the leader's filter counts and sensor dropouts from its report (None: none readable)."""
    try:
        doc = json.loads((run_dir / NODE_REPORTS["leader"]).read_text(encoding="utf-8"))
        return {key: int(doc[key]) for key in (*SAFETY_COUNTS, "sensor_dropouts", "guard_failures")}
    except (OSError, ValueError, TypeError, KeyError):
        return None


def latency_of(run_dir: Path) -> dict[str, Any] | None:
    """The simulator's latency record (core ``StepLatency.summary``: ``deadline_ms`` and per vehicle
    ``latency_p50_ms``, ``latency_p99_ms``, ``latency_max_ms``, ``missed_deadlines``, ``late_commands``,
    ``missing_commands``), None when its report has none."""
    try:
        rep = np.load(run_dir / "simulator.npz")
        doc: dict[str, Any] = json.loads(str(rep["latency"]))
    except (OSError, ValueError, KeyError):
        return None
    return doc


def latency_text(s: dict[str, Any]) -> str:
    """'latency p50 8.12 ms p99 15.30 ms max 20.01 ms, missed deadlines 3 (late 1, missing 2)'."""
    return (f"latency p50 {_ms(s.get('latency_p50_ms'))} ms p99 {_ms(s.get('latency_p99_ms'))} ms max "
            f"{_ms(s.get('latency_max_ms'))} ms, missed deadlines {s.get('missed_deadlines')} "
            f"(late {s.get('late_commands')}, missing {s.get('missing_commands')})")


def paper_mode(sc: Scenario, mode: str, intents: bool) -> str:
    """Which of the scenario's reference columns to print beside ``mode`` (auto flies NMPCF with intents)."""
    if mode == "auto":
        return "nmpcf" if intents else "nmpcf-m"
    return mode


def report(sc: Scenario, args: argparse.Namespace, run_dir: Path, r_c: float, fail: float | None,
           timing: str, wall_s: float, node_events: list[dict[str, Any]],
           node_refusals: dict[str, dict[str, str]] | None = None) -> int:
    """Print the report of the run in ``run_dir`` (write ``args.json``); the launcher's exit status: EXIT_OK,
    EXIT_NODE (a follower left no usable report) or EXIT_COLLISION (separation below ``r_c``).

    ``args``: the launcher's (mode, no_intent, json); ``node_events``: the supervisor's; ``node_refusals``: the
    monitor's last /diagnostics refusal counters per node (used only for a node that left no report file)."""
    series, src, summaries = series_from_reports(sc, run_dir, args.mode)
    doc = results_json(sc, series, args.mode)
    team_min = min(m["team_min_distance_m"] for m in doc["missions"])
    spells = outages(sc, series.states, src, SLOT_TOL_M)
    doc["ros"] = {"timing": timing, "intents": not args.no_intent, "comm_failure_at_s": fail,
                  "collision_radius_m": r_c, "team_min_distance_m": team_min, "collision": bool(team_min < r_c),
                  "held_commands": int((src == 1).sum()), "straight_commands": int((src == 2).sum()),
                  "run_wall_time_s": wall_s, "followers": summaries, "node_events": node_events,
                  "outages": spells}
    latency = latency_of(run_dir)
    doc["ros"]["latency"] = latency  # truth publication to command, per step, on the simulator's clock
    per_vehicle = latency["vehicles"] if latency else {}
    procs = run_dir / "processes.json"  # the launcher's /proc samples (launch.usage)
    doc["ros"]["processes"] = json.loads(procs.read_text(encoding="utf-8")) if procs.exists() else {}
    refusals = refusals_of(run_dir, summaries, node_refusals or {})
    doc["ros"]["refusals"] = refusals
    ref = paper_mode(sc, args.mode, not args.no_intent and fail is None)
    table = format_table(sc, doc["missions"], ref).splitlines()
    if ref != args.mode:
        table[0] = table[0].replace(f"mode {ref}", f"mode {args.mode} (paper column: {ref})", 1)
    print("\n".join(table))
    if timing == "realtime" and latency:
        print(f"  latency = truth of step k published -> command of step k in, on the simulator's clock; deadline "
              f"{latency['deadline_ms']:.0f} ms")
        for v in sc.names[:1]:
            if v in per_vehicle:
                print(f"  {v}: {latency_text(per_vehicle[v])}")
    broken = []
    for f, s in summaries.items():
        if s.get("missing"):
            print(f"  {f}: no report", flush=True)
            continue
        lacks = report_lacks(s)
        if lacks:
            broken.append(f"follower {f} {lacks} (its log: {run_dir / f'follower_{f}.log'})")
            continue
        line = (f"  {f}: {s['steps_solved']} steps, solve p50 {s['solve_time_p50_ms']:.2f} ms p99 "
                f"{s['solve_time_p99_ms']:.2f} ms, rejected inputs {s['rejected_inputs']}")
        if timing == "realtime" and f in per_vehicle:
            line += f", {latency_text(per_vehicle[f])}"
        if "safety_interventions" in s:
            worst = s.get("safety_barrier_min_m")
            line += (f", safety filter: {s['safety_interventions']} steps changed, {s['safety_infeasible']} infeasible"
                     + (f", {s['safety_raised']} with a teammate at 2 g" if s.get("safety_raised") else "")
                     + f", worst barrier {'-' if worst is None else f'{worst:.2f} m'}")
        print(line)
        # the follower's own record of its mode switches: complete, unlike the live /diagnostics lines
        # above, which the launcher's monitor can miss when its queue overflows on a busy machine
        for e in s.get("switches", []):
            if "mode_to" in e:
                print(f"    t = {e['t_s']:.1f} s (step {e['step']}): {f} {e['mode_from']} -> {e['mode_to']}")
    lead = doc.get("leader_safety")
    if lead is not None:  # leader.safety_filter: it sees and avoids (its own report's counts)
        print(f"  leader: safety filter: {lead['safety_interventions']} steps changed, {lead['safety_infeasible']} "
              f"infeasible" + (f", {lead['safety_raised']} with a teammate at 2 g" if lead.get("safety_raised") else "")
              + f", sensor dropouts {lead.get('sensor_dropouts', 0)}, filter failures {lead.get('guard_failures', 0)}")
    for line in refusal_lines(refusals):
        print(line)
    if doc["ros"]["processes"]:
        print(f"  {usage_text(doc['ros']['processes'])}")
    doc["ros"]["log_faults"] = log_faults(run_dir)  # the nodes are stopped: their shutdown is in the logs too
    for line in log_fault_lines(doc["ros"]["log_faults"], run_dir):
        print(line)
    for e in node_events:
        extra = f" (exit {e['exit']})" if "exit" in e else ""
        print(f"  t = {e['t_s']:.1f} s: node '{e['node']}' {e['event']}{extra}")
    for o in spells:
        back = "never" if o["end_s"] is None else f"at t = {o['end_s']:.1f} s"
        line = (f"  {o['vehicle']}: no fresh command from t = {o['start_s']:.1f} s, back {back} "
                f"(held {o['held_s']:.1f} s, straight {o['straight_s']:.1f} s)")
        if "back_in_slot_s" in o:
            slot = o["back_in_slot_s"]
            line += (f", not back within {SLOT_TOL_M:g} m of its slot" if slot is None else
                     f", within {SLOT_TOL_M:g} m of its slot at t = {slot:.1f} s")
        print(line)
    for x, a in doc.get("intruders", {}).items():  # their separations are in the table's and the verdict's too
        print(f"  {approach_line(x, a, sc.controller.dt)}")
    verdict = "COLLISION" if team_min < r_c else "no collision"
    print(f"minimum separation {team_min:.2f} m, collision radius R_c = {r_c:g} m: {verdict}; "
          f"wall time {wall_s:.1f} s (simulator {series.meta['wall_time_s']:.1f} s)", flush=True)
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    for b in broken:
        print(f"run_formation: {b}", file=sys.stderr, flush=True)
    if broken:
        return EXIT_NODE
    return EXIT_COLLISION if team_min < r_c or not math.isfinite(team_min) else EXIT_OK


def usage_text(procs: dict[str, dict[str, float]]) -> str:
    """One line: CPU seconds and peak memory of the simulator, emulator, leader, launcher and the followers'
    median and largest."""
    fol = sorted((d["cpu_s"], d["peak_rss_mib"]) for n, d in procs.items() if n.startswith("follower"))  # or groups
    parts = [f"{n} {d['cpu_s']:.1f} s {_mib(d['peak_rss_mib'])}" for n, d in procs.items()
             if not n.startswith("follower")]
    if fol:
        parts.append(f"followers median {fol[len(fol) // 2][0]:.1f} s, max {fol[-1][0]:.1f} s, "
                     f"{_mib(max(r for _, r in fol))} each at most")
    return "CPU and peak memory per process: " + "; ".join(parts)


def _mib(peak: float) -> str:
    """A peak RSS [MiB] as the report prints it; 0 means /proc never showed the process's memory (launch.usage)."""
    return f"{peak:.0f} MiB" if peak > 0 else "memory n/a (not sampled alive)"


def refusals_of(run_dir: Path, summaries: dict[str, Any], live: dict[str, dict[str, str]]) -> dict[str, Any]:
    """Every refusal of every node: the simulator's commands per vehicle and reason (its report), each
    follower's inputs, polar rows and nav states per reason (its report), the leader's and the sensor
    emulator's inputs per reason (the counts they write at exit, ``NODE_REPORTS``); only for a node that left
    no such file (killed) the counters of its last /diagnostics (``live``)."""
    live = dict(live)
    out: dict[str, Any] = {}
    try:
        rep = np.load(run_dir / "simulator.npz")
        if "refused_commands" in rep.files:
            cmds = json.loads(str(rep["refused_commands"]))
            if cmds:
                out["simulator"] = {"commands": cmds}
        elif int(rep["rejected"]):
            out["simulator"] = {"commands": {"?": {"rejected": int(rep["rejected"])}}}
    except (OSError, ValueError, KeyError):
        pass
    for f, s in summaries.items():
        mine = {k: s[k] for k in ("rejected_by_input", "refused_rows_by_reason", "refused_nav_by_reason")
                if isinstance(s.get(k), dict) and s[k]}
        if mine:
            out[f] = mine
    for node, file in NODE_REPORTS.items():
        try:
            doc = json.loads((run_dir / file).read_text(encoding="utf-8"))
            per = doc["refused_by_input"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if isinstance(per, dict):
            if per:
                out[node] = {"refused_by_input": per}
            live.pop(f"/{node}", None)  # its own final counts say it all
    for name, counts in sorted(live.items()):
        if name.endswith("/follower") or name.strip("/") == "simulator":
            continue  # their reports above are complete; /diagnostics is the latest status only
        out[name.strip("/")] = {"diagnostics": counts}
    return out


def refusal_lines(refusals: dict[str, Any]) -> list[str]:
    """The refusals, one line per node and kind: '  refused by simulator: commands of F1: future_step 40, ...'."""
    def counts(d: dict[str, Any]) -> str:
        return ", ".join(f"{k} {v}" for k, v in sorted(d.items()))

    lines = []
    for vehicle, per in sorted(refusals.get("simulator", {}).get("commands", {}).items()):
        lines.append(f"  refused by simulator: commands of {vehicle}: {counts(per)}")
    for name, kinds in sorted(refusals.items()):
        if name == "simulator":
            continue
        for kind, per in kinds.items():
            if kind == "refused_by_input":  # per input and reason: one line per input
                for what, why in sorted(per.items()):
                    lines.append(f"  refused by {name}: {what}: {counts(why)}")
                continue
            what = {"rejected_by_input": "inputs", "refused_rows_by_reason": "polar rows",
                    "refused_nav_by_reason": "nav states", "diagnostics": "counters"}.get(kind, kind)
            lines.append(f"  refused by {name}: {what}: {counts(per)}")
    if not lines:
        lines.append("  refused: nothing (no node refused an input)")
    return lines


def _ms(v: Any) -> str:
    return f"{v:.2f}" if isinstance(v, (int, float)) and not isinstance(v, bool) else "n/a"


_SUMMARY_NUMBERS = ("steps_solved", "solve_time_p50_ms", "solve_time_p99_ms", "rejected_inputs")


def report_lacks(s: dict[str, Any]) -> str:
    """'' when a follower's report has what the launcher prints, else what is wrong with it (a few words)."""
    if "unreadable" in s:
        return f"left an unreadable report ({s['unreadable']})"
    if isinstance(s.get("steps_solved"), int) and s["steps_solved"] == 0:
        return "never solved a step"
    gaps = [k for k in _SUMMARY_NUMBERS if not isinstance(s.get(k), (int, float)) or isinstance(s.get(k), bool)]
    if gaps:
        return f"left a report without {', '.join(gaps)}"
    return ""
