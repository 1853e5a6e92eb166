"""Noisy and lossy sensors (config/scenarios/paper_noisy.yaml): range noise 1 m, LOS noise 0.5 deg, 10 % of
the measurements lost, rates from the onboard Kalman filter. In-process over several noise seeds (the
numbers of RELIABILITY.md), and once across processes, where lockstep must equal the in-process run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.system import Domain, FormationRun
from support.paths import ROOT

NOISY = ROOT / "config" / "scenarios" / "paper_noisy.yaml"
PAPER = ROOT / "config" / "scenarios" / "paper.yaml"
SEEDS = (0, 1, 2)


def _terminal(sc, series) -> dict[tuple[str, str], float]:  # type: ignore[no-untyped-def]
    mm = mission_metrics(sc, series.states, series.commands)
    return {(m["name"], f): v["terminal_range_error_m"] for m in mm for f, v in m["followers"].items()}


def _min_sep(sc, series) -> float:  # type: ignore[no-untyped-def]
    return min(m["team_min_distance_m"] for m in mission_metrics(sc, series.states, series.commands))


def test_noisy_scenario_is_the_paper_with_noisy_sensors() -> None:
    noisy, paper = load_scenario(NOISY), load_scenario(PAPER)
    assert noisy.sensors.range_noise == 1.0
    assert noisy.sensors.los_noise == pytest.approx(np.radians(0.5))
    assert noisy.sensors.dropout == 0.1
    assert noisy.sensors.rates == "estimated"
    assert (noisy.missions, noisy.controller, noisy.leader_profile) == (paper.missions, paper.controller,
                                                                       paper.leader_profile)


@pytest.mark.parametrize("seed", SEEDS)
def test_noisy_sensors_keep_separation_and_terminal_errors_near_ideal(seed: int, margins) -> None:
    noisy, paper = load_scenario(NOISY), load_scenario(PAPER)
    ideal = run_scenario(paper, "auto")
    run = run_scenario(noisy, "auto", seed=seed)
    margins.above("team min distance", _min_sep(noisy, run), 50.0)  # R_c = 30 m
    t_ideal, t_noisy = _terminal(paper, ideal), _terminal(noisy, run)
    # ideal: 0.0-1.6 m; the paper's (ideal sensors) up to 2.42 m
    margins.below("worst terminal range error", max(t_noisy.values()), 3.0, (t_noisy, t_ideal))
    assert np.abs(run.commands[:, 1:]).max() <= noisy.controller.u_max


@pytest.mark.ros
def test_noisy_sensors_across_processes_equal_in_process(tmp_path: Path) -> None:
    """The whole 150 s of paper_noisy flown by run_formation.sh's processes in lockstep: the sensor
    emulator draws the same noise and dropouts, the followers' Kalman filters see the same floats.
    Before the emulator wrapped its noisy LOS into (-pi, pi], 10 polar messages of this run held a LOS
    beyond pi: the followers refused them, waited 5 s for the simulator, and the runs parted by 38 m."""
    d = Domain()
    try:
        sc_path = str(NOISY)
        sc = load_scenario(sc_path)
        run = FormationRun(sc_path, tmp_path, d.env)
        try:
            run.start()
            code = run.wait(900.0)
            run.wait_reports()
        finally:
            run.stop()
        assert code == 0, run.logs()
        rep = run.report()
    finally:
        d.close()
    ref = run_scenario(sc, "auto")
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)
    assert _min_sep(sc, ref) > sc.controller.collision_radius
    assert all(f["rejected_inputs"] == 0 for f in rep.followers.values())
    assert all(f["refused_rows_by_reason"] == {} and f["sensor_dropout_steps"] == 0 for f in rep.followers.values())
    assert all(f["steps_solved"] == sc.steps for f in rep.followers.values())
    gated = ref.meta["gate_refusals"]  # the tracking filters' chi-square gates: the same counts in both runs
    assert set(gated) == {f.name for f in sc.followers}
    for name, per_vehicle in gated.items():
        assert {k: rep.followers[name][f"gated_{k}"] for k in per_vehicle} == per_vehicle
    assert (rep.source == 0).all()  # every command fresh: the simulator never held one


def test_nmpcf_m_without_radio_flies_the_paper_within_1_5_m_under_noise(margins) -> None:
    """No radio at all, seeds 0-4 of paper_noisy.yaml (a copy of paper.yaml with only its sensors changed,
    nothing tuned): the tracking filter carries it. Terminal |rho - rho_d| pooled over missions and followers
    p90 <= 1.5 m (measured 0.79 m; the paper's own, ideal sensors: 2.1-2.4 m; Eq. 30 as printed: 33.5 m),
    separation >= R_c + 1 m, |u| <= u_max on each axis, and at most 2 % of the solves at the cap."""
    sc = load_scenario(NOISY)
    term, at_cap, solves = [], 0, 0
    for seed in range(5):
        s = run_scenario(sc, "nmpcf-m", seed=seed)
        mm = mission_metrics(sc, s.states, s.commands)
        term += [f["terminal_range_error_m"] for m in mm for f in m["followers"].values()]
        margins.above(f"seed {seed} team min distance", min(m["team_min_distance_m"] for m in mm),
                      sc.controller.collision_radius + 1.0)
        assert np.abs(s.commands[:, 1:]).max() <= sc.controller.u_max
        at_cap += int((s.iterations >= sc.controller.max_iter).sum())
        solves += s.iterations.size
    margins.below("terminal range error p90", float(np.percentile(term, 90)), 1.5, sorted(term))
    margins.below("worst terminal range error", max(term), 3.0, sorted(term))
    margins.below("share of solves at the iteration cap", at_cap / solves, 0.02)


def test_the_papers_estimator_stays_selectable(margins) -> None:
    """estimator: {type: paper} flies Eq. 29-31 as printed (for the reproduction); on the same noise it is
    the one that fails: its prediction error divided by dt turns 1 m of noise into metres per second squared."""
    sc = load_scenario(NOISY)
    paper = dataclasses.replace(sc, estimator=dataclasses.replace(sc.estimator, kind="paper"))
    runs = {}
    for name, scen in (("ekf", sc), ("paper", paper)):
        s = run_scenario(dataclasses.replace(scen, duration=40.0), "nmpcf-m", seed=0)
        runs[name] = max(f["terminal_range_error_m"] for f in mission_metrics(scen, s.states, s.commands)[0]["followers"].values())
    margins.below("worst mission-I terminal error, filter", runs["ekf"], 3.0)
    margins.above("paper's estimator against the filter (ratio)", runs["paper"] / runs["ekf"], 3.0)
