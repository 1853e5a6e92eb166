"""An observer in the simulator's wait set (ros.ready_beacon) hears the run from its first step: the simulator
starts only once the observer has heard every node, whatever DDS discovery took (docs/ros.md, Observers in the
wait set)."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.observer import Observer, run_watch
from support.faults.system import Domain, FormationRun
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")


def test_an_observer_in_the_wait_set_hears_every_follower_status_from_step_0(tmp_path: Path, domain: Domain) -> None:
    sc_path = truncate_scenario(PAPER, 5.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    every_step = ["-p", "diagnostics_period_s:=0.0"]  # a follower's status at every step, not at 10 Hz of wall
    obs = Observer(sc.controller.dt, watch=run_watch(sc))  # created before the nodes, as a test or user would
    run = FormationRun(sc_path, tmp_path, domain.env, extra_args={"follower F1": every_step, "follower F2": every_step},
                       wait_for=(obs.name,))
    try:
        run.start()
        code = run.wait(120.0, poll=obs.spin)
        run.wait_reports()
        obs.spin_until(lambda: all(sc.steps - 1 in obs.values(f"/{f}/follower") for f in ("F1", "F2")), 10.0,
                       "the last statuses")
    finally:
        obs.close()
        run.stop()
    assert code == 0, run.logs()
    sim_log = Path(run.proc("simulator").log_path).read_text()
    assert "'/fault_observer'" in sim_log.splitlines()[0]  # in its wait set
    for f in ("F1", "F2"):
        seen = sorted(k for k in obs.values(f"/{f}/follower") if k >= 0)
        assert seen == list(range(sc.steps)), (f, seen[:5])
