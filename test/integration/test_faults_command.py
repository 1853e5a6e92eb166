"""A second writer on a vehicle's cmd_accel (issue 10, item 3). The simulator stands in for the aircraft; it
used to take any command: one stamped one step ahead took F1 over (slot error 1207 m), 1e300 m/s^2 overflowed
F1's state and the run still ended "no collision", a burst pre-stamped for future steps was flown when those
steps came. Now core ``CommandInbox`` refuses each, the simulator counts them per vehicle and reason, and the
team flies exactly as without the rogue.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.system import Domain, FormationRun, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")



def test_rogue_commands_are_refused_counted_and_change_nothing(tmp_path: Path, domain: Domain) -> None:
    # 60 s: the whole attack must fall inside the flight, and lockstep now flies 20 s in about 1.3 s of wall time
    # (the rogue's last 73 commands came after the simulator had finished)
    sc_path = truncate_scenario(PAPER, 60.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    run = FormationRun(sc_path, tmp_path, domain.env, wait_for=("/rogue",))  # it starts sending at step 5
    rogue = None
    try:
        run.start()
        # 150 commands at 200 Hz from step 5 on: 50 stamped 50-79 steps ahead (a 2 g turn), 50 of 1e300 m/s^2,
        # 50 with a NaN, each for the step /clock announced
        rogue = subprocess.Popen(python_module("support.faults.rogue", "--scenario", sc_path, "--vehicle", "F1",
                                               "--mode", "command", "--count", "150", "--rate", "200",
                                               "--stamp-offset", "50", "--after-step", "5", "--wait-s", "60"),
                                 env=domain.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 cwd=str(ROOT))
        code = run.wait(120.0)
        out, err = rogue.communicate(timeout=60.0)
        run.wait_reports()
    finally:
        if rogue is not None and rogue.poll() is None:
            rogue.kill()
            rogue.wait()
        run.stop()
    assert code == 0, run.logs()
    got = json.loads(out.strip().splitlines()[-1])
    print("rogue", got)
    assert got["sent"] == 150 and got["acked"] is True, err
    assert got["sent_by_kind"] == {"future": 50, "huge": 50, "nan": 50}
    sim = np.load(tmp_path / "simulator.npz")
    refused = json.loads(str(sim["refused_commands"]))
    print("simulator refused", refused)
    assert refused == {"F1": {"future_step": 50, "beyond_u_max": 50, "malformed": 50}}
    rep = run.report()
    ref = run_scenario(sc, "auto")
    assert (rep.source == 0).all()  # every vehicle flew its own fresh command every step
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)
    assert np.abs(rep.commands).max() <= sc.controller.u_max


def _rogue(sc_path: str, env: dict[str, str], vehicle: str, name: str, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(python_module("support.faults.rogue", "--scenario", sc_path, "--vehicle", vehicle,
                                          "--mode", "command", "--plausible", "--node-name", name, "--wait-s", "60",
                                          *args), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=str(ROOT))


def test_a_rogue_writers_plausible_commands_are_never_flown_in_realtime(tmp_path: Path, domain: Domain) -> None:
    """Issue 25 (``cmd_rogue``, realtime): "73 rogue commands flown, the true ones refused as 'second for step', F1 at
    19.62 m/s^2, 46.7 m". Two rogues write plausible commands of the current step (PLAUSIBLE_COMMAND, within u_max)
    on a follower's cmd_accel from step 20: one on F1 at 50 Hz after 300 commands stamped far ahead (its count is
    beyond any vehicle's), one on F2 at 3 Hz (its count below F2's). Before (at 1f9a29c): the rogue's command was
    flown whenever it came first. Now (core CommandWriter): every rogue message is refused and counted, none is
    flown, and no command of the vehicles is refused as second_for_step."""
    from support.faults.rogue import PLAUSIBLE_COMMAND

    sc_path = truncate_scenario(PAPER, 25.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    run = FormationRun(sc_path, tmp_path, domain.env, timing="realtime")
    rogues: dict[str, subprocess.Popen[str]] = {}
    try:
        run.start()
        rogues["F1"] = _rogue(sc_path, domain.env, "F1", "rogue_f1", "--count", "250", "--rate", "50", "--lead",
                              "300", "--after-step", "20")
        rogues["F2"] = _rogue(sc_path, domain.env, "F2", "rogue_f2", "--count", "30", "--rate", "3", "--after-step",
                              "20")
        code = run.wait(120.0)
        outs = {v: p.communicate(timeout=60.0) for v, p in rogues.items()}
        run.wait_reports()
    finally:
        for p in rogues.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        run.stop()
    assert code == 0, run.logs()
    sim = np.load(tmp_path / "simulator.npz")
    refused = json.loads(str(sim["refused_commands"]))
    writers = json.loads(str(sim["command_writers"]))
    print("simulator refused", refused, "writers", writers)
    names = [str(n) for n in sim["names"]]
    for v, (out, err) in outs.items():
        got = json.loads(out.strip().splitlines()[-1])
        print("rogue", v, got)
        assert got["acked"] is True and got["sent"] == got["sent_by_kind"].get("lead", 0) + got["sent_by_kind"][
            "plausible"], err
        assert sum(refused.get(v, {}).values()) == got["sent"], (v, refused)  # every rogue message refused
        assert "second_for_step" not in refused.get(v, {})  # the vehicle's own commands are not
        flown = sim["commands"][:, names.index(v)]
        assert not np.all(flown == np.array(PLAUSIBLE_COMMAND), axis=1).any()  # before: flown when it came first
        assert writers[v] == 2
    assert np.abs(sim["commands"]).max() <= sc.controller.u_max
