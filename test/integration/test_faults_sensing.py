"""Sensing as a sensor does it, across processes (issue 9, item 4): a vehicle beyond the sensor's range is
not measured and the follower flies on the others; an implausible row is refused alone; a lost or refused
sensor message is that step's dropout, flown at once after a bounded grace (never the simulator's 5 s wait).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core import simulator
from nmpc_formation.core.measurement_check import check_polar
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import SensorEmulator
from nmpc_formation.launch import truncate_scenario
from support.faults.harness import FollowerHarness
from support.faults.system import Domain, FormationRun
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"



def test_a_vehicle_beyond_sensor_range_leaves_the_follower_flying_on_the_others(tmp_path: Path,
                                                                                domain: Domain) -> None:
    """F2 starts 12 km north: beyond the 10 km sensor range of everybody. Before, the sensor emulator
    measured it anyway and F1's node refused every polar message (range beyond max_range_m): F1 never
    solved and the launcher crashed on its report. Now F2 is not measured: F1 flies on the leader, F2
    (seeing nobody) holds speed and heading, and lockstep equals the in-process run bit for bit."""
    raw = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    raw["followers"]["F2"]["initial"] = [30.0, 0.0, 50.0, 12000.0]
    raw.pop("reference", None)
    full = tmp_path / "far.yaml"
    full.write_text(yaml.safe_dump(raw), encoding="utf-8")
    sc_path = truncate_scenario(str(full), 8.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    assert sc.sensors.max_range == 10000.0
    run = FormationRun(sc_path, tmp_path / "run", domain.env)
    try:
        run.start()
        code = run.wait(180.0)
        run.wait_reports()
    finally:
        run.stop()
    assert code == 0, run.logs()
    rep = run.report()
    ref = run_scenario(sc, "auto")
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)
    for f in ("F1", "F2"):
        assert rep.followers[f]["steps_solved"] == sc.steps, rep.followers[f]
        assert rep.followers[f]["rejected_inputs"] == 0, rep.followers[f]
    assert (rep.source == 0).all()
    # F1 closed in on its slot behind the leader (212 m away at t = 0, rho_d = 70 m); F2 did not move off
    d0 = np.hypot(*(rep.states[0, 1, :2] - rep.states[0, 0, :2]))
    d1 = np.hypot(*(rep.states[-1, 1, :2] - rep.states[-1, 0, :2]))
    assert d1 < d0 - 30.0, (d0, d1)
    assert np.abs(rep.commands[:, 2]).max() < 1e-6  # F2: leader lost, no one near: straight on


def _as_received(edits: dict[int, np.ndarray | None], dt: float) -> type[SensorEmulator]:
    """A SensorEmulator whose measurement for F1 at step k is what F1's node makes of the message of
    ``edits[k]``: None (lost) is a dropout of every row; an array keeps the rows check_polar finds plausible."""

    class AsReceived(SensorEmulator):
        def measure_all(self, t, states):  # type: ignore[no-untyped-def]
            out = super().measure_all(t, states)
            k = int(round(t / dt))
            if k in edits:
                m = out[0]
                sent = edits[k]
                keep = np.zeros_like(m.valid) if sent is None else m.valid & check_polar(sent, 10000.0).valid
                m.valid = keep
                m.polar = np.where(keep[:, None], m.polar, np.nan)
            return out

    return AsReceived


def test_lost_and_partly_refused_sensor_messages_are_dropouts_flown_at_once(tmp_path: Path, domain: Domain,
                                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """F1 as a real process (one-follower harness). Its polar messages of steps 10 and 11 are lost; at step
    20 the leader's row holds a LOS of 4 rad, at step 30 F2's row a range of 20 km: those rows are refused,
    the other row is used. Before, a refused message was the whole step lost and the node waited for the
    simulator's 5 s timeout. Now each such step is flown within sensor_grace_s (1 s) and, up to the lost
    nav of step 50 (flown on the predicted own speed and heading), equals in-process with those rows missing."""
    sc_path = truncate_scenario(str(PAPER), 6.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt

    def edit(k: int, polar: np.ndarray) -> np.ndarray | None:
        if k in (10, 11):
            return None
        if k == 20:
            polar[0, 1] = 4.0
        if k == 30:
            polar[1, 0] = 20000.0
        return polar

    edits: dict[int, np.ndarray | None] = {}
    with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
        def record(k: int, polar: np.ndarray) -> np.ndarray | None:
            edits[k] = out = edit(k, polar)
            return out

        # each step within 3 s of wall, below the simulator's 5 s command timeout
        res = h.run(edit_polar=record, send_nav=lambda k: k != 50, step_timeout=3.0)
    edits = {k: v for k, v in edits.items() if k in (10, 11, 20, 30)}
    plain = run_scenario(sc, "auto")
    monkeypatch.setattr(simulator, "SensorEmulator", _as_received(edits, dt))
    ref = run_scenario(sc, "auto")
    rep = res.report
    assert rep["steps_solved"] == sc.steps
    assert rep["sensor_dropout_steps"] == 3  # polar of 10, 11; nav of 50
    assert rep["refused_rows_by_reason"] == {"los_beyond_pi": 1, "range_beyond_max": 1}
    assert rep["rejected_by_input"] == {"polar": 2}
    assert rep["skipped_steps"] == 0 and rep["solver_failures"] == 0
    last = res.diag[sc.steps - 1]
    assert last["refused_rows_los_beyond_pi"] == "1" and last["refused_rows_range_beyond_max"] == "1"
    assert last["sensor_dropout_steps"] == "3"
    np.testing.assert_array_equal(res.commands[:50], ref.commands[:50])
    assert not np.array_equal(ref.commands[:50], plain.commands[:50])  # the lost rows did change the flight
    u = res.commands[50:, 1]
    assert np.all(np.isfinite(u)) and np.abs(u).max() <= sc.controller.u_max
