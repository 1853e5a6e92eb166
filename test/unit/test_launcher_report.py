"""The launcher's report of a finished run (``launch.report.report``) when a follower's report is
not what a full run leaves: one line naming the follower and a non-zero exit, never a traceback."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from nmpc_formation.launch.report import EXIT_NODE, EXIT_OK, report
from support.paths import ROOT

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")


def _run_dir(tmp_path: Path, f1: dict | str | None) -> tuple[object, Path]:
    sc = load_scenario(truncate_scenario(PAPER, 1.0, tmp_path / "scenario.yaml"))
    s = run_scenario(sc, "auto")
    steps = sc.steps
    np.savez(tmp_path / "simulator.npz", names=np.array(sc.names), dt=sc.controller.dt, states=s.states,
             commands=s.commands, command_source=np.zeros((steps, len(sc.names)), dtype=np.int8), wall_time_s=1.0,
             timing="lockstep", scenario=sc.name, rejected=0)
    good = {"steps_solved": steps, "solve_time_p50_ms": 1.0, "solve_time_p99_ms": 2.0, "rejected_inputs": 0,
            "iterations": [3] * steps, "solve_time_s": [0.001] * steps, "switches": []}
    (tmp_path / "follower_F2.json").write_text(json.dumps(good), encoding="utf-8")
    if f1 is not None:
        (tmp_path / "follower_F1.json").write_text(f1 if isinstance(f1, str) else json.dumps(f1), encoding="utf-8")
    return sc, tmp_path


def _report(sc, run_dir: Path) -> int:  # type: ignore[no-untyped-def]
    args = argparse.Namespace(mode="auto", no_intent=False, json=None)
    return report(sc, args, run_dir, 30.0, None, "lockstep", 1.0, [])


NEVER_SOLVED = {"steps_solved": 0, "iterations_mean": None, "solve_time_p50_ms": None, "solve_time_p99_ms": None,
                "rejected_inputs": 10, "iterations": [-1] * 10, "solve_time_s": [None] * 10, "switches": []}


@pytest.mark.parametrize(("f1", "says"), [
    (NEVER_SOLVED, "follower F1 never solved a step"),
    ({**NEVER_SOLVED, "steps_solved": 3}, "follower F1 left a report without solve_time_p50_ms, solve_time_p99_ms"),
    ({"steps_solved": 10}, "follower F1 left an unreadable report (KeyError"),
    ("{not json", "follower F1 left an unreadable report (JSONDecodeError"),
])
def test_a_follower_without_solves_is_one_line_and_a_non_zero_exit(tmp_path: Path, capsys, f1, says: str) -> None:  # noqa: ANN001
    sc, run_dir = _run_dir(tmp_path, f1)
    code = _report(sc, run_dir)
    err = capsys.readouterr().err
    assert code == EXIT_NODE
    lines = [ln for ln in err.splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith(f"run_formation: {says}"), err
    assert "follower_F1.log" in lines[0] and "Traceback" not in err


def test_complete_reports_still_exit_ok(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    sc, run_dir = _run_dir(tmp_path, None)
    (run_dir / "follower_F1.json").write_text((run_dir / "follower_F2.json").read_text())
    assert _report(sc, run_dir) == EXIT_OK
    out = capsys.readouterr()
    assert "F1: 10 steps" in out.out and out.err == ""


def test_the_report_lists_every_refusal_of_every_node(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """Issue 10, item 3: the simulator's refused commands per vehicle and reason, each follower's refused
    inputs, rows and nav states per reason, and the other nodes' counters from /diagnostics."""
    sc, run_dir = _run_dir(tmp_path, None)
    f1 = {**json.loads((run_dir / "follower_F2.json").read_text()), "rejected_inputs": 7,
          "rejected_by_input": {"nav": 3, "polar": 4}, "refused_nav_by_reason": {"speed_below_min": 3},
          "refused_rows_by_reason": {"range_jump": 5, "rate_beyond_speeds": 1}}
    (run_dir / "follower_F1.json").write_text(json.dumps(f1))
    rep = dict(np.load(run_dir / "simulator.npz"))
    rep["refused_commands"] = json.dumps({"F1": {"future_step": 40, "beyond_u_max": 20}, "leader": {"malformed": 1}})
    np.savez(run_dir / "simulator.npz", **rep)
    args = argparse.Namespace(mode="auto", no_intent=False, json=str(run_dir / "out.json"))
    live = {"/sensor_emulator": {"rejected_inputs": "2"}, "/F1/follower": {"rejected_inputs": "6"}}
    assert report(sc, args, run_dir, 30.0, None, "lockstep", 1.0, [], live) == EXIT_OK
    out = capsys.readouterr().out.splitlines()
    lines = [ln for ln in out if ln.startswith("  refused")]
    assert lines == ["  refused by simulator: commands of F1: beyond_u_max 20, future_step 40",
                     "  refused by simulator: commands of leader: malformed 1",
                     "  refused by F1: inputs: nav 3, polar 4",
                     "  refused by F1: polar rows: range_jump 5, rate_beyond_speeds 1",
                     "  refused by F1: nav states: speed_below_min 3",
                     "  refused by sensor_emulator: counters: rejected_inputs 2"]
    doc = json.loads((run_dir / "out.json").read_text())
    assert doc["ros"]["refusals"]["simulator"] == {"commands": {"F1": {"future_step": 40, "beyond_u_max": 20},
                                                                "leader": {"malformed": 1}}}
    assert doc["ros"]["refusals"]["sensor_emulator"] == {"diagnostics": {"rejected_inputs": "2"}}


def test_a_run_without_refusals_says_so(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    sc, run_dir = _run_dir(tmp_path, None)
    (run_dir / "follower_F1.json").write_text((run_dir / "follower_F2.json").read_text())
    assert _report(sc, run_dir) == EXIT_OK
    assert "  refused: nothing (no node refused an input)" in capsys.readouterr().out.splitlines()


def test_realtime_prints_the_simulators_latency_per_vehicle_and_writes_it_to_the_json(tmp_path: Path,
                                                                                        capsys) -> None:  # noqa: ANN001
    from nmpc_formation.core.step_latency import StepLatency

    sc, run_dir = _run_dir(tmp_path, None)
    (run_dir / "follower_F1.json").write_text((run_dir / "follower_F2.json").read_text())
    lat = StepLatency(sc.names, sc.steps, 0.1)
    for k in range(sc.steps):
        lat.published(k, 0.1 * k)
        for i, n in enumerate(sc.names):
            if not (n == "F2" and k == 4):  # F2 misses step 4
                lat.arrived(n, k, 0.1 * k + 0.01 * (i + 1) + (0.1 if n == "F1" and k == 7 else 0.0))  # F1 late at 7
        lat.applied(k, 0.1 * k + 0.15)
    rep = dict(np.load(run_dir / "simulator.npz"))
    np.savez(run_dir / "simulator.npz", **rep, latency=json.dumps(lat.summary()))
    args = argparse.Namespace(mode="auto", no_intent=False, json=str(run_dir / "out.json"))
    assert report(sc, args, run_dir, 30.0, None, "realtime", 1.0, []) == EXIT_OK
    out = capsys.readouterr().out
    assert "on the simulator's clock; deadline 100 ms" in out
    assert "leader: latency p50 10.00 ms p99 10.00 ms max 10.00 ms, missed deadlines 0 (late 0, missing 0)" in out
    assert "latency p50 20.00 ms p99 111.00 ms max 120.00 ms, missed deadlines 1 (late 1, missing 0)" in out
    assert "latency p50 30.00 ms p99 30.00 ms max 30.00 ms, missed deadlines 1 (late 0, missing 1)" in out
    doc = json.loads((run_dir / "out.json").read_text())
    assert doc["ros"]["latency"]["vehicles"]["F2"]["missing_commands"] == 1
    assert doc["ros"]["latency"]["vehicles"]["F1"]["late_commands"] == 1


def test_the_report_counts_fatal_lines_and_tracebacks_in_every_node_log(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """Issue 25: "[FATAL] Exception in 'timers' callback" in a follower log at shutdown was not in the report."""
    sc, run_dir = _run_dir(tmp_path, None)
    (run_dir / "follower_F1.json").write_text((run_dir / "follower_F2.json").read_text())
    (run_dir / "follower_F1.log").write_text(
        "[INFO] [1.0] [F1.follower]: F1: mode auto\n"
        "[FATAL] [2.0] [F1.follower]: Exception in 'timers' callback: Failed to publish: publisher's context is "
        "invalid\n[WARN] [2.0] [F1.follower]: Error occurred at:\n", encoding="utf-8")
    (run_dir / "leader.log").write_text("Traceback (most recent call last):\n  File x\nValueError: y\n"
                                        "Traceback (most recent call last):\n", encoding="utf-8")
    (run_dir / "simulator.log").write_text("[INFO] fine\n", encoding="utf-8")
    args = argparse.Namespace(mode="auto", no_intent=False, json=str(run_dir / "run.json"))
    assert report(sc, args, run_dir, 30.0, None, "lockstep", 1.0, []) == EXIT_OK
    out = capsys.readouterr().out
    assert (f"  {run_dir / 'follower_F1.log'}: 1 [FATAL] line(s), 0 traceback(s); first: [FATAL] [2.0] [F1.follower]: "
            "Exception in 'timers' callback: Failed to publish: publisher's context is invalid") in out.splitlines()
    assert f"  {run_dir / 'leader.log'}: 0 [FATAL] line(s), 2 traceback(s); first: Traceback (most recent call last):" \
        in out.splitlines()
    assert "simulator.log" not in out
    faults = json.loads((run_dir / "run.json").read_text())["ros"]["log_faults"]
    assert {k: (v["fatal"], v["traceback"]) for k, v in faults.items()} == {"follower_F1.log": (1, 0),
                                                                           "leader.log": (0, 2)}
