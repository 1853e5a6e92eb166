"""``controller.safety_teammate_accel_max_mps2``: the safety filter's bound on the vehicles that fly the formation
(the leader, the other followers) from the end of the commanded step on; intruders keep ``safety_other_accel_max``
(docs/safety_filter.md, "Teammates")."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
import yaml

from nmpc_formation.campaign.flight import fly
from nmpc_formation.campaign.spec import Run, load_campaign
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.safety_filter import SafetyFilter, SafetySettings
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.simulator import make_followers, run_scenario
from support.paths import ROOT

G = 9.81
A_DEF = 2 * G
TEAM = 9.81


def _filter(**kw: float | None) -> SafetyFilter:
    base = {"collision_radius": 30.0, "u_max": 2 * G, "speed_min": 15.0, "speed_max": 60.0, "dt": 0.1}
    return SafetyFilter(SafetySettings(**{**base, **kw}))  # type: ignore[arg-type]


def _pass(f: SafetyFilter, pos: np.ndarray, vel: np.ndarray, cov: np.ndarray, vcov: np.ndarray,
          acc: np.ndarray | None) -> tuple[bool, float]:
    """Whether the command 0 (straight on at 30 m/s) passes these vehicles unchanged, and the barrier h of what
    is flown [m] (h of the command 0 when it passes)."""
    _, st = f.filter(np.zeros(2), np.array([30.0, 0.0]), pos, vel, cov, acc, vcov)
    return not st.active, float(st.barrier)


def test_a_teammates_disc_lies_between_its_bound_and_2_g_and_keeps_2_g_over_the_commanded_step() -> None:
    rng = np.random.default_rng(7)
    team, pure, wide = _filter(teammate_accel_max=TEAM), _filter(other_accel_max=TEAM), _filter()
    compared = tighter = 0
    for _ in range(400):
        m = int(rng.integers(1, 4))
        pos = rng.normal(0.0, 60.0, (m, 2))
        vel = rng.normal(0.0, 15.0, (m, 2))
        cov = np.eye(2)[None] * rng.uniform(0.0, 9.0, (m, 1, 1))
        vcov = np.eye(2)[None] * rng.uniform(0.0, 4.0, (m, 1, 1))
        (ok_w, h_w), (ok_t, h_t), (ok_p, h_p) = (_pass(wide, pos, vel, cov, vcov, None),
                                                 _pass(team, pos, vel, cov, vcov, np.full(m, TEAM)),
                                                 _pass(pure, pos, vel, cov, vcov, None))
        assert (not ok_w or ok_t) and (not ok_t or ok_p), (pos, vel)  # a smaller disc never refuses what passed
        if ok_w and ok_t and ok_p and not math.isinf(h_w):  # h of the same command 0 in all three
            compared += 1
            assert h_w <= h_t + 1e-9 and h_t <= h_p + 1e-9, (pos, vel, h_w, h_t, h_p)
        tighter += ok_t and not ok_w  # refused against 2 g teammates, passed against 1 g ones
    assert compared > 50 and tighter > 20, (compared, tighter)
    # a vehicle behind receding at 50 m/s: its disc is closest at the step's end, where it may still fly 2 g:
    # 0.5 (2 g - 1 g) dt^2 = 0.05 m more radius than a disc of 1 g alone (and a wider dip allowance)
    pos, vel, zero = np.array([[-31.0, 0.0]]), np.array([[-50.0, 0.0]]), np.zeros((1, 2, 2))
    (ok_t, h_t), (ok_p, h_p) = _pass(team, pos, vel, zero, zero, np.array([TEAM])), _pass(pure, pos, vel, zero, zero,
                                                                                         None)
    assert ok_t and ok_p and h_p - h_t > 0.05, (h_t, h_p)


def test_the_teammate_bound_is_refused_above_the_others_and_validated_in_one_line() -> None:
    with pytest.raises(ValueError, match="teammate_accel_max"):
        _filter(teammate_accel_max=25.0)
    d = yaml.safe_load((ROOT / "config" / "scenarios" / "paper.yaml").read_text())
    for value, expected in ((25.0, "key 'controller.safety_teammate_accel_max_mps2' = 25.0: must be at most "
                                    "controller.safety_other_accel_max_mps2 (19.62 m/s^2)"),
                            (-1.0, "key 'controller.safety_teammate_accel_max_mps2' = -1.0: must be a number in [0, "
                                   "safety_other_accel_max_mps2]"),
                            ("1 g", "key 'controller.safety_teammate_accel_max_mps2' = '1 g'")):
        bad = copy.deepcopy(d)
        bad["controller"]["safety_teammate_accel_max_mps2"] = value
        with pytest.raises(ScenarioError) as err:
            parse_scenario(bad, "x.yaml")
        assert expected in str(err.value) and "\n" not in str(err.value)


def _with(name: str, **controller: object) -> dict:
    d = yaml.safe_load((ROOT / "config" / "scenarios" / name).read_text())
    d["controller"] = dict(d.get("controller") or {}, **controller)
    return d


def test_teammates_get_their_bound_and_intruders_keep_2_g() -> None:
    sc = parse_scenario(_with("intruder_head_on.yaml", safety_filter=True, safety_teammate_accel_max_mps2=TEAM),
                        str(ROOT / "config" / "scenarios" / "intruder_head_on.yaml"))
    nf, ni = len(sc.followers), len(sc.intruders)
    assert ni >= 1
    for ctl in make_followers(sc, "nmpcf-m"):
        assert ctl.safety_bounds is not None
        assert ctl.safety_bounds.tolist() == [TEAM] * nf + [A_DEF] * ni, ctl.config.others


def test_a_teammate_bound_equal_to_the_others_flies_bit_for_bit_as_none() -> None:
    path = ROOT / "config" / "scenarios" / "intruder_head_on.yaml"
    flights = []
    for team in (None, A_DEF):  # mu = 0: the filter alone keeps X1 out (it acts)
        sc = parse_scenario(_with("intruder_head_on.yaml", safety_filter=True, safety_teammate_accel_max_mps2=team,
                                  mu=0.0), str(path))
        flights.append(run_scenario(dataclasses.replace(sc, duration=40.0), "nmpcf-m"))
    a, b = flights
    assert a.meta["safety"]["F1"]["safety_interventions"] > 0  # the filter acts in this flight
    assert a.states.tobytes() == b.states.tobytes() and a.commands.tobytes() == b.commands.tobytes()
    assert load_scenario(path).controller.safety_teammate_accel_max is None


def test_the_issues_case_with_the_filter_on_ends_within_5_m_when_teammates_are_bounded_at_1_g(margins) -> None:
    """Seed 22 of config/campaigns/no_false_alarms.yaml (2x noise, perturbed starts, auto@20, the others' estimates
    fading in 1 s): with every other vehicle bounded at 2 g the filter turned a follower away from teammates 55-70 m
    off and it ended a mission 10.1 m off its slot range; with teammates at 1 g it hardly acts."""
    camp = load_campaign(ROOT / "config" / "campaigns" / "no_false_alarms.yaml")
    run = next(r for r in camp.runs
               if r.config["seed"] == 22 and r.config["variant"]["name"] == "others tau 1 s + filter")
    out = {}
    for team in (None, TEAM):  # flown by the campaign's own ``fly``
        config = copy.deepcopy(run.config)
        config["scenario"]["controller"]["safety_teammate_accel_max_mps2"] = team
        row = fly(Run(run.key, config))
        assert row["status"] == "ok", row["error"]
        out[team] = (max(row["terminal_range_m"]), row["follower_min_separation_m"], row["safety_interventions"])
    margins.above("worst terminal range error, teammates at 2 g", out[None][0], 7.0)
    margins.below("worst terminal range error, teammates at 1 g", out[TEAM][0], 5.0)
    margins.above("closest approach to a follower, teammates at 1 g", out[TEAM][1], 45.0)
    assert out[TEAM][2] < out[None][2] / 10, out
