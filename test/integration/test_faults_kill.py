"""A follower process SIGKILLed in the middle of mission II and restarted, flown by the launcher itself.

    scripts/run_formation.sh --realtime --kill F1@17 --restart-after 0 --log-dir DIR

The whole team in realtime (a restart takes wall time; in lockstep the rest of the team would run ahead
without F1 as fast as it can). The launcher SIGKILLs F1's process at t = 17 s (mission II is 15-35 s
here), keeps the run going and restarts F1 at once with scripts/run_node.sh and the same parameters; the
simulator holds F1's last command for command_hold_s, then flies it straight, and counts both on
/diagnostics; F2 loses F1's intent and flies on its estimate; nobody comes within R_c; the new F1 joins
the running simulator and flies F1 back to its slot. Asserted: the exact hold/straight/fresh sequence of
F1's applied commands, what they were, the separation, the rejoin, F1's slot error at the end and what
the launcher reported of it; the times to rejoin go to RELIABILITY.md.
"""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from support.faults.observer import Observer
from support.faults.system import Domain, RunReport
from support.paths import ROOT

pytestmark = pytest.mark.ros

KILL_T = 17.0
"""F1 is killed once /clock reached t = 17 s (2 s into mission II)."""
HOLD_S = float(yaml.safe_load((ROOT / "config" / "ros" / "simulator.yaml").read_text())["simulator"]
               ["ros__parameters"]["command_hold_s"])


def _scenario(dst: Path) -> str:
    """paper.yaml with mission I shortened to 15 s and mission II 15-35 s (the end of the run)."""
    doc = yaml.safe_load((ROOT / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    doc["duration_s"] = 35.0
    doc["missions"] = [dict(doc["missions"][0], end_s=15.0), dict(doc["missions"][1], start_s=15.0, end_s=35.0)]
    doc.pop("reference", None)
    dst.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return str(dst)


def _runs(src: np.ndarray, value_not: int = 0) -> list[tuple[int, int]]:
    """(start, end) of every run of steps whose command source is not ``value_not``."""
    out, k = [], 0
    while k < len(src):
        if src[k] != value_not:
            e = k
            while e < len(src) and src[e] != value_not:
                e += 1
            out.append((k, e))
            k = e
        else:
            k += 1
    return out


def test_follower_killed_in_mission_two_is_held_then_straight_and_rejoins(tmp_path: Path) -> None:
    d = Domain()
    d.apply()
    sc_path = _scenario(tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    run_dir, out_json = tmp_path / "run", tmp_path / "metrics.json"
    obs = Observer(dt)
    try:
        proc = subprocess.Popen([str(ROOT / "scripts" / "run_formation.sh"), "--scenario", sc_path, "--realtime",
                                 "--kill", f"F1@{KILL_T:g}", "--restart-after", "0", "--domain-id", str(d.id),
                                 "--log-dir", str(run_dir), "--json", str(out_json)],
                                env=d.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
        end = time.monotonic() + 180.0
        while proc.poll() is None and time.monotonic() < end:
            obs.spin(0.05)
        if proc.poll() is None:
            proc.kill()
        out, err = proc.communicate(timeout=30)
    finally:
        obs.close()
        d.close()
    assert proc.returncode == 0, out + err
    assert "--kill: SIGKILL to 'follower F1' at t = 17." in err
    assert "node 'follower F1' died at t = 17." in err and "restarted 'follower F1'" in err
    rep = RunReport.load(run_dir, sc)
    f1 = sc.names.index("F1")
    src = rep.source[:, f1]

    # the outage is the one run of steps with no fresh F1 command that starts at the kill and has straight
    # flight in it; within it: held exactly HOLD_S, then straight; no straight flight anywhere else
    outages = [(a, b) for a, b in _runs(src) if 2 in src[a:b]]
    assert len(outages) == 1, _runs(src)
    k_dead, k_back = outages[0]
    kill_k = int(round(KILL_T / dt))
    assert kill_k - 1 <= k_dead <= kill_k + 30  # realtime: the kill lands a few steps after step 170
    hold = int(round(HOLD_S / dt))
    assert src[k_dead:k_dead + hold].tolist() == [1] * hold
    assert set(src[k_dead + hold:k_back].tolist()) == {2}
    np.testing.assert_array_equal(rep.commands[k_dead:k_dead + hold, f1],
                                  np.tile(rep.commands[k_dead - 1, f1], (hold, 1)))  # the last one, held
    np.testing.assert_array_equal(rep.commands[k_dead + hold:k_back, f1], 0.0)  # straight
    assert k_back < sc.steps  # rejoined
    assert (src[k_back:] == 0).mean() > 0.5  # fresh again (realtime: a late command is held for its step)

    # the run reported it: the simulator's status counted the straight flight (and the held commands),
    # the launcher's JSON has the kill, the death, the restart and this outage
    sim = obs.values("/simulator")
    last = sim[max(sim)]
    assert int(last["straight_commands"]) == int((rep.source == 2).sum()) >= k_back - k_dead - hold
    assert int(last["held_commands"]) == int((rep.source == 1).sum())
    ros = json.loads(out_json.read_text())["ros"]
    assert [(e["node"], e["event"]) for e in ros["node_events"]] == [
        ("follower F1", "killed"), ("follower F1", "died"), ("follower F1", "restarted")]
    spell = next(o for o in ros["outages"] if o["vehicle"] == "F1" and o["straight_s"] > 0)
    assert spell["start_s"] == pytest.approx(k_dead * dt) and spell["end_s"] == pytest.approx(k_back * dt)
    assert spell["held_s"] == pytest.approx(HOLD_S) and spell["back_in_slot_s"] is not None
    assert f"F1: no fresh command from t = {k_dead * dt:.1f} s, back at t = {k_back * dt:.1f} s" in out

    # the others kept their separation, F1 is back in its slot at the end of mission II
    mm = mission_metrics(sc, rep.states, rep.commands)
    sep = min(m["team_min_distance_m"] for m in mm)
    assert sep > sc.controller.collision_radius
    err_m = mm[-1]["followers"]["F1"]["terminal_range_error_m"]
    assert err_m < 3.0
    assert rep.followers["F1"]["steps_solved"] >= 0.5 * (sc.steps - k_back)
    print(f"kill at step {k_dead} (t = {k_dead * dt:.1f} s), fresh again at step {k_back} (t = {k_back * dt:.1f} s): "
          f"{(k_back - k_dead) * dt:.1f} s without guidance; within 5 m of its slot at t = "
          f"{spell['back_in_slot_s']:.1f} s; F1 terminal range error {err_m:.2f} m; min separation {sep:.2f} m; "
          f"straight steps of every vehicle {(rep.source == 2).sum(0)}, held {(rep.source == 1).sum(0)}")
