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
