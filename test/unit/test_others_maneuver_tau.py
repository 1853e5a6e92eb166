"""``estimator.others_maneuver_tau_s``: how fast the other vehicles' estimated accelerations (not the leader's) fade
over the horizon in the collision terms (issue 27: the NMPC's collision term calibrated to what is likely)."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import yaml

from nmpc_formation.campaign.flight import fly
from nmpc_formation.campaign.spec import Run, load_campaign
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import NmpcSolver, Problem
from support.paths import PAPER, ROOT


def _doc(**estimator: object) -> dict:
    d = yaml.safe_load(PAPER.read_text())
    d["estimator"] = dict(d.get("estimator") or {}, **estimator)
    return d


def test_absent_it_is_the_leaders_tau_and_the_flight_is_bit_for_bit() -> None:
    base = yaml.safe_load(PAPER.read_text())
    base["sensors"] = dict(base.get("sensors") or {}, range_noise_m=2.0, los_noise_deg=1.0, dropout_probability=0.2,
                           rates="estimated")
    assert parse_scenario(base, "x").estimator.others_maneuver_tau is None
    same = copy.deepcopy(base)
    same["estimator"] = dict(same.get("estimator") or {}, others_maneuver_tau_s=10.0)  # the leader's (default)
    a, b = (run_scenario(dataclasses.replace(parse_scenario(d, "x"), duration=60.0), "nmpcf-m", seed=3)
            for d in (base, same))
    assert a.states.tobytes() == b.states.tobytes() and a.commands.tobytes() == b.commands.tobytes()


@pytest.mark.parametrize(("value", "expected"), [
    (0, "key 'estimator.others_maneuver_tau_s' = 0: must be a number > 0 (s), .inf to hold, or null"),
    (-1.5, "key 'estimator.others_maneuver_tau_s' = -1.5"),
    ("fast", "key 'estimator.others_maneuver_tau_s' = 'fast'"),
])
def test_bad_values_are_refused_in_one_line(value: object, expected: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_doc(others_maneuver_tau_s=value), "x.yaml")
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_the_leaders_estimate_keeps_its_tau_and_the_others_fade_with_theirs(monkeypatch: pytest.MonkeyPatch) -> None:
    """What the solver is given: the leader's row decays with maneuver_tau_s, a teammate's with the new key."""
    sc = parse_scenario(_doc(maneuver_tau_s=10.0, others_maneuver_tau_s=1.0), "x")
    seen: list[Problem] = []
    solve = NmpcSolver.solve
    monkeypatch.setattr(NmpcSolver, "solve", lambda self, p: seen.append(p) or solve(self, p))
    sc = dataclasses.replace(sc, duration=8.0)
    run_scenario(sc, "nmpcf-m")
    acc = seen[-1].accel  # (N, M + extra, 2): the leader, then the other follower (then its straight-on row)
    i = np.arange(acc.shape[0])
    for j, tau in ((0, 10.0), (1, 1.0)):
        a0 = acc[0, j]
        assert np.abs(a0).max() > 1e-3, f"row {j}: no estimate to fade"
        np.testing.assert_allclose(acc[:, j], a0[None] * np.exp(-i * sc.controller.dt / tau)[:, None], rtol=1e-12)


def _issue_flight(tau: float | None) -> tuple[float, float]:
    """Issue 27's case (paper, 20 m / 5 deg perturbed starts, 2x noise, 20 % dropout, auto@20, seed 5, the filter
    off), flown by the campaign's own ``fly``: the largest terminal range error of any mission [m] and the closest
    approach to a follower [m]."""
    camp = load_campaign(ROOT / "config" / "campaigns" / "safety_false_alarms.yaml")
    run = next(r for r in camp.runs if r.config["seed"] == 5 and r.config["variant"]["name"] == "filter off")
    config = copy.deepcopy(run.config)
    if tau is not None:
        config["scenario"].setdefault("estimator", {})["others_maneuver_tau_s"] = tau
    row = fly(Run(run.key, config))
    assert row["status"] == "ok", row["error"]
    return max(row["terminal_range_m"]), row["follower_min_separation_m"]


def test_the_issues_excursion_is_gone_when_the_teammates_braking_fades_in_a_second(margins) -> None:
    """F2 predicted F1's noisy braking estimate (-2.5 m/s^2) held over 5 s, a conflict 4 s ahead that was never
    likely; it braked and turned at 2 g and ended mission II 166 m off. Faded in 1 s, the conflict is not there."""
    shipped, _ = _issue_flight(None)  # the case still is what the issue saw (165.4-166.4 m on four CPU paths)
    margins.above("worst terminal range error as shipped (others' tau = the leader's 10 s)", shipped, 50.0)
    worst, near = _issue_flight(1.0)
    margins.below("worst terminal range error, others' tau 1 s", worst, 5.0)
    margins.above("closest approach to a follower, others' tau 1 s", near, 45.0)
