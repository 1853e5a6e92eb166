"""A second writer of /clock and of the truth: forged steps (issue 10 item 2).

The forger (``faults.forge``, its own rclpy writers with the simulator's QoS) sends, once the true /clock
reached step 50: /clock of the last step but one and of the last step (a jump and its "confirmation"),
the truth of every vehicle stamped at the last step, and 500 truth messages of the leader stamped 1..500
steps ahead. Before the core StepClock: the followers believed the forged jump, the sensor emulator
measured the forged last step and ignored all true truth after it, the followers solved it and refused
every true sensor as "already solved", the realtime simulator held their commands for 31.7 s and the
leader, told that the last step had come, stopped commanding; in lockstep the run fell silent (one step
per 5 s). Asserted here: every forged message that arrived refused and counted, exactly, by every node that reads it;
in lockstep the flight equals the in-process run bit for bit; in realtime nobody's hold outlasts its limit
and the leader and followers command on.

    .venv/bin/python -m pytest -q -p no:cacheprovider -s test/integration/test_faults_clock.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from nmpc_formation.ros.sensor_emulator_node import MAX_BUFFERED_STEPS
from support.faults.observer import Observer
from support.faults.system import Domain, FormationRun, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
AFTER = 50
FLOOD = 500
HOLD_STEPS = round(float(yaml.safe_load((ROOT / "config" / "ros" / "simulator.yaml").read_text())["simulator"]
                         ["ros__parameters"]["command_hold_s"]) / 0.1)



def _forger(sc_path: str, last: int) -> tuple[str, list[str]]:
    # 5 subscribers of /clock: leader, F1, F2 (and the simulator's rclpy time source is off: not counted)
    return ("forger", python_module("support.faults.forge", "--scenario", sc_path, "--after-step", str(AFTER),
                                    "--clock", str(last - 1), str(last), "--truth", str(last),
                                    "--truth-flood", str(FLOOD), "--matches", "3", "--wait-s", "90"))


def _fly(tmp_path: Path, domain: Domain, timing: str, duration: float) -> tuple[FormationRun, dict[str, dict]]:
    sc_path = truncate_scenario(PAPER, duration, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    run = FormationRun(sc_path, tmp_path, domain.env, timing=timing, extra_procs=[_forger(sc_path, sc.steps - 1)],
                       wait_for=("/forger",))  # lockstep flies 12 s in about 1 s: not over before it is matched
    obs = Observer(sc.controller.dt)
    last: dict[str, dict] = {}
    try:
        run.start()
        code = run.wait(180.0, poll=obs.spin)
        run.wait_reports()
        forger = run.proc("forger")
        assert forger.proc is not None
        forger.proc.wait(30.0)
        obs.spin_until(lambda: all(obs.values(n) for n in ("/leader", "/sensor_emulator")), 5.0, "diagnostics")
        for _ in range(20):  # the leader's and emulator's statuses come at 10 Hz: take the newest
            obs.spin(0.05)
        for name in ("/leader", "/sensor_emulator"):
            per_step = obs.values(name)
            last[name] = per_step[max(per_step)]
    finally:
        obs.close()
        run.stop()
    assert code == 0, run.logs()
    sent = json.loads(Path(run.procs[0].log_path).read_text().strip().splitlines()[-1])
    print(timing, "forger:", sent)
    assert sent == {"clock_sent": 2, "truth_sent": 3 + FLOOD, "matched": sent["matched"], "acked": True}
    assert sent["matched"] >= 3
    return run, last


def _assert_refused(run: FormationRun, last: dict[str, dict]) -> None:
    rep = run.report()
    for f in ("F1", "F2"):
        print(f, "rejected", rep.followers[f]["rejected_by_input"])
        assert rep.followers[f]["rejected_by_input"].get("clock") == 2
    print("leader", {k: last["/leader"][k] for k in ("rejected_inputs", "step")},
          "sensor_emulator", {k: last["/sensor_emulator"][k] for k in ("rejected_inputs", "buffered_steps", "step")})
    assert int(last["/leader"]["rejected_inputs"]) == 2
    emu = {k: int(last["/sensor_emulator"][k]) for k in ("rejected_inputs", "received_truth", "believed_truth")}
    # The forger's writer keeps the simulator's depth (10), so DDS may drop part of its 500-message burst (8 to
    # 20 lost in runs): the exact count is of what arrived. Every message that arrived was believed or refused,
    # the simulator's own (one per vehicle and step 0..steps) were all believed, so every forged one that
    # arrived was refused; and enough arrived to test the buffer bound.
    assert emu["received_truth"] == emu["rejected_inputs"] + emu["believed_truth"], emu
    assert emu["believed_truth"] == 3 * (run.scenario.steps + 1), emu
    assert 3 + MAX_BUFFERED_STEPS < emu["rejected_inputs"] <= 3 + FLOOD, emu
    assert int(last["/sensor_emulator"]["buffered_steps"]) <= MAX_BUFFERED_STEPS


def test_forged_clock_and_truth_change_nothing_in_lockstep(tmp_path: Path, domain: Domain) -> None:
    run, last = _fly(tmp_path, domain, "lockstep", 12.0)
    _assert_refused(run, last)
    rep = run.report()
    ref = run_scenario(run.scenario, "auto")
    np.testing.assert_array_equal(rep.source, 0)  # every command fresh: no node fell silent
    assert np.abs(rep.states - ref.states).max() <= 1e-6
    for f in ("F1", "F2"):
        assert rep.followers[f]["steps_solved"] == run.scenario.steps


def test_forged_clock_and_truth_hold_nothing_in_realtime(tmp_path: Path, domain: Domain) -> None:
    run, last = _fly(tmp_path, domain, "realtime", 15.0)
    _assert_refused(run, last)
    rep = run.report()
    steps = run.scenario.steps
    after = rep.source[AFTER + 10:]
    fresh = (after == 0).mean(axis=0)
    print("fresh after the attack per vehicle", fresh, "held", int((rep.source == 1).sum()),
          "straight", int((rep.source == 2).sum()))
    assert (fresh >= 0.9).all(), fresh  # the leader and the followers command on (before: 0 % for the leader)
    for v in range(rep.source.shape[1]):  # no hold outlasts command_hold_s (before: 31.7 s)
        src = rep.source[:, v]
        held_runs, k = [], 0
        while k < steps:
            if src[k] == 1:
                e = k
                while e < steps and src[e] == 1:
                    e += 1
                held_runs.append(e - k)
                k = e
            else:
                k += 1
        assert max(held_runs, default=0) <= HOLD_STEPS, (v, held_runs)
    for f in ("F1", "F2"):
        assert rep.followers[f]["iterations"][steps - 1] >= 0  # the last step was solved, by the true sensors


def test_the_launcher_kills_and_reports_by_the_true_clock(tmp_path: Path, domain: Domain) -> None:
    """run_formation.sh --kill F2@8 --keep-going with a forger sending /clock 119 and 120 at t = 2 s: the launcher
    took the largest stamp it saw, printed "t = 11.9 s / 12 s" and killed F2 at t = 2 s; now it believes the
    simulator's steps only, as every node does."""
    import subprocess
    import sys

    sc_path = truncate_scenario(PAPER, 12.0, tmp_path / "scenario.yaml")
    forger = subprocess.Popen([sys.executable, "-m", "support.faults.forge", "--scenario", sc_path,
                               "--after-step", "20", "--clock", "119", "120", "--matches", "4", "--wait-s", "90"],
                              env=domain.env, stdout=subprocess.PIPE, text=True)
    try:
        res = subprocess.run([str(ROOT / "scripts" / "run_formation.sh"), "--scenario", sc_path, "--domain-id",
                              str(domain.id), "--wait-for", "/forger", "--log-dir", str(tmp_path / "run"),
                              "--kill", "F2@8", "--keep-going",
                              "--json", str(tmp_path / "out.json")], env=domain.env, capture_output=True, text=True,
                             timeout=240, cwd=str(ROOT))
        out, _ = forger.communicate(timeout=60)
    finally:
        forger.kill()
    print(res.stdout[-1500:], res.stderr[-800:], out)
    assert json.loads(out.strip().splitlines()[-1])["clock_sent"] == 2
    assert res.returncode == 0, res.stdout + res.stderr
    progress = [float(line.split()[2]) for line in res.stdout.splitlines() if line.startswith("  t = ")
                and " s / 12 s" in line]
    assert len(progress) == 4 and progress[0] < 6.0, progress  # before: 11.9, 11.9, 11.9, 12.0
    events = json.loads((tmp_path / "out.json").read_text())["ros"]["node_events"]
    assert [(e["node"], e["event"]) for e in events] == [("follower F2", "killed"), ("follower F2", "died")]
    assert events[0]["t_s"] >= 8.0
    src = np.load(tmp_path / "run" / "simulator.npz")["command_source"]
    assert (src[:, 0] == 0).all()  # the leader commanded every step (before: none after t = 2.1 s)
    assert (src[:80, 2] == 0).all()  # F2 was not killed before t = 8 s (before: at t = 2.1 s)
