"""Lost leader across processes: F1's leader measurements blanked for 3 s by a relay between the sensor
emulator and F1; the documented safe behaviour, then the rejoin. The whole team runs as in
run_formation.sh (lockstep); the run is compared bit for bit with the in-process run with the same blank."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import nmpc_formation.core.simulator as simulator
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.interfaces import topics
from nmpc_formation.launch import truncate_scenario
from support.faults.blanking import BlankingSensors, parse_blank
from support.faults.observer import Observer, run_watch
from support.faults.relay import raw_topic
from support.faults.system import Domain, FormationRun, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
BLANK = "F1:leader:15:18"
"""F1 measures no leader from t = 15 s to 18 s: 3 s, three times the lost timeout (1 s)."""



def in_process(sc_path: str, blank: str, monkeypatch: pytest.MonkeyPatch) -> simulator.Series:
    sc = load_scenario(sc_path)

    class Sensors(BlankingSensors):
        blanks = (parse_blank(blank, sc.controller.dt),)
        names = sc.names
        dt = sc.controller.dt

    with monkeypatch.context() as m:
        m.setattr(simulator, "SensorEmulator", Sensors)
        return simulator.run_scenario(sc, "auto")


def test_lost_leader_safe_behaviour_and_rejoin(tmp_path: Path, domain: Domain,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    sc_path = truncate_scenario(PAPER, 30.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    b = parse_blank(BLANK, dt)
    run = FormationRun(sc_path, tmp_path, domain.env,
                       extra_args={"sensor_emulator": ["-r", f"{topics.polar('F1')}:={raw_topic('F1')}"],
                                   # a status every step: the test reads which steps were flown leader-lost
                                   "follower F1": ["-p", "diagnostics_period_s:=0.0"],
                                   "follower F2": ["-p", "diagnostics_period_s:=0.0"]},
                       extra_procs=[("relay", python_module("support.faults.relay", "--scenario", sc_path,
                                                            "--blank", BLANK))],
                       wait_for=("/fault_observer",))  # it reads every step's status of F1
    obs = Observer(dt, watch=run_watch(sc))
    try:
        run.start()
        code = run.wait(180.0, poll=lambda: obs.spin(0.05))
        run.wait_reports()
        obs.spin_until(lambda: sc.steps - 1 in obs.values("/F1/follower"), 10.0, "F1's last status")
    finally:
        run.stop()
        obs.close()
    assert code == 0, run.logs()
    rep = run.report()
    ref = in_process(sc_path, BLANK, monkeypatch)

    # the same flight as the in-process run with the same blank, bit for bit
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)

    # safe behaviour exactly while the leader is unmeasured for more than lost_timeout = 1 s:
    # the last leader measurement is at k = from_k - 1, so steps from_k + 10 .. to_k - 1 are "lost"
    diag = obs.values("/F1/follower")
    lost_steps = sorted(k for k, v in diag.items() if v.get("leader_lost") == "true")
    assert lost_steps == list(range(b.from_k + 10, b.to_k))
    u_f1 = rep.commands[:, 1]
    assert np.abs(u_f1[b.from_k + 10:b.to_k]).max() < 1e-9  # no command: holds speed and heading
    v, gamma = rep.states[b.from_k + 10:b.to_k + 1, 1, 2], rep.states[b.from_k + 10:b.to_k + 1, 1, 3]
    assert np.ptp(v) < 1e-9 and np.ptp(gamma) < 1e-9
    # F2 saw the leader all along and is unaffected in its mode
    assert all(v.get("leader_lost") == "false" for k, v in obs.values("/F2/follower").items() if k >= 0)

    # rejoined: back to tracking, terminal range error within 0.1 m of the run without the fault
    assert max(k for k in diag if k >= 0) == sc.steps - 1
    clean = simulator.run_scenario(sc, "auto")
    m_fault = mission_metrics(sc, rep.states, rep.commands)[-1]
    m_clean = mission_metrics(sc, clean.states, clean.commands)[-1]
    e_fault = m_fault["followers"]["F1"]["terminal_range_error_m"]
    e_clean = m_clean["followers"]["F1"]["terminal_range_error_m"]
    assert abs(e_fault - e_clean) < 0.1
    assert m_fault["team_min_distance_m"] > sc.controller.collision_radius
