"""A follower process SIGKILLed in the middle of mission II and restarted with scripts/run_node.sh.

The whole team runs as run_formation.sh starts it, in realtime (a restart takes wall time; in lockstep
the rest of the team would run ahead without F1 as fast as it can). F1's process is killed at t = 17 s
(mission II is 15-35 s here); the simulator holds F1's last command for command_hold_s,
then flies it straight, and counts both on /diagnostics; F2 loses F1's intent and flies on its estimate;
nobody comes within R_c. A new F1 process (run_node.sh, the same parameters), started right after the
kill, joins the running simulator and flies F1 back to its slot. Asserted: the exact hold/straight/fresh sequence of F1's applied commands, what they were, the
separation, the rejoin and F1's slot error at the end; the times to rejoin go to RELIABILITY.md.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.faults.observer import Observer
from nmpc_formation.faults.system import ROOT, Domain, FormationRun
from nmpc_formation.ros.orchestrator import NodeProcess

pytestmark = pytest.mark.ros

REALTIME_FACTOR = 1.0
"""Realtime at real time (the leader's own timer runs at dt of wall time whatever the factor)."""
KILL_K = 170
"""F1 is killed once the simulator announced step 170 (t = 17 s, 2 s into mission II)."""
HOLD_S = 0.5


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
    run = FormationRun(sc_path, tmp_path, d.env, timing="realtime", extra_args={
        "simulator": ["-p", f"command_hold_s:={HOLD_S}", "-p", f"realtime_factor:={REALTIME_FACTOR}"]})
    f1_argv = next(argv for name, argv in run.commands() if name == "follower F1")
    restart = NodeProcess("follower F1 (restarted)",
                          [str(ROOT / "scripts" / "run_node.sh"), "follower", *f1_argv[f1_argv.index("--ros-args"):]],
                          tmp_path / "follower_F1_restarted.log")
    obs = Observer(dt)
    t_back = None
    try:
        run.start()
        obs.spin_until(lambda: obs.clock_k >= KILL_K, 120.0, f"step {KILL_K}")
        run.kill("follower F1")
        t_kill = time.monotonic()
        (tmp_path / "follower_F1.json").unlink(missing_ok=True)
        restart.start(d.env)
        run.procs.append(restart)

        def poll() -> None:
            nonlocal t_back
            obs.spin(0.05)
            if t_back is None and any(k > KILL_K for k in obs.values("/F1/follower")):
                t_back = time.monotonic()
        code = run.wait(120.0, poll=poll)
        run.wait_reports()
    finally:
        run.stop()
        obs.close()
        d.close()
    assert code == 0, run.logs()
    rep = run.report()
    f1 = sc.names.index("F1")
    src = rep.source[:, f1]

    # the outage is the one run of steps with no fresh F1 command that starts at the kill and has straight
    # flight in it; within it: held exactly HOLD_S, then straight; no straight flight anywhere else
    outages = [(a, b) for a, b in _runs(src) if 2 in src[a:b]]
    assert len(outages) == 1, _runs(src)
    k_dead, k_back = outages[0]
    assert KILL_K - 5 <= k_dead <= KILL_K + 30  # realtime: the kill lands a few steps after step KILL_K
    hold = int(round(HOLD_S / dt))
    assert src[k_dead:k_dead + hold].tolist() == [1] * hold
    assert set(src[k_dead + hold:k_back].tolist()) == {2}
    np.testing.assert_array_equal(rep.commands[k_dead:k_dead + hold, f1],
                                  np.tile(rep.commands[k_dead - 1, f1], (hold, 1)))  # the last one, held
    np.testing.assert_array_equal(rep.commands[k_dead + hold:k_back, f1], 0.0)  # straight
    assert k_back < sc.steps  # rejoined
    assert (src[k_back:] == 0).mean() > 0.5  # fresh again (realtime: a late command is held for its step)

    # the run reported it: the simulator's status counted the straight flight (and the held commands)
    sim = obs.values("/simulator")
    last = sim[max(sim)]
    assert int(last["straight_commands"]) == int((rep.source == 2).sum()) >= k_back - k_dead - hold
    assert int(last["held_commands"]) == int((rep.source == 1).sum())

    # the others kept their separation, F1 is back in its slot at the end of mission II
    mm = mission_metrics(sc, rep.states, rep.commands)
    sep = min(m["team_min_distance_m"] for m in mm)
    assert sep > sc.controller.collision_radius
    err = mm[-1]["followers"]["F1"]["terminal_range_error_m"]
    assert err < 3.0
    assert rep.followers["F1"]["steps_solved"] >= 0.5 * (sc.steps - k_back)
    print(f"kill at step {k_dead} (t = {k_dead * dt:.1f} s), fresh again at step {k_back} (t = {k_back * dt:.1f} s): "
          f"{(k_back - k_dead) * dt:.1f} s simulated = {(k_back - k_dead) * dt / REALTIME_FACTOR:.1f} s wall without "
          f"guidance; restart -> first status {(t_back or float('nan')) - t_kill:.2f} s wall; F1 terminal range "
          f"error {err:.2f} m; min separation {sep:.2f} m; straight steps of every vehicle {(rep.source == 2).sum(0)}, "
          f"held {(rep.source == 1).sum(0)}")
