"""core.leader_guard (``leader.safety_filter``): the leader sees and avoids a failed follower; the key changes nothing
where the filter does not act, and the leader's own sensor draws leave the followers' as they were."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
import yaml

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.follower import Measurement
from nmpc_formation.core.leader_guard import LeaderGuard
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.scenario.model import SensorModel
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import LeaderGuidance, SensorEmulator, leader_sensors

R_C = 30.0


def _leader_to_f1(states: np.ndarray) -> np.ndarray:
    return np.hypot(*(states[:, 0, :2] - states[:, 1, :2]).T)


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_the_leader_avoids_a_failed_follower_in_its_path(root, mode: str, margins) -> None:
    """failed_follower_leader.yaml: F1 fails abeam the leader, which turns into its path. Without the key the leader
    flies its profile into F1 (7.7 m in NMPCF, 15.6 m in NMPCF-M here); with it the leader's filter keeps R_c, never
    infeasible, its command finite and within 2 g."""
    sc = load_scenario(root / "config" / "scenarios" / "failed_follower_leader.yaml")
    assert sc.leader_safety_filter
    blind = run_scenario(dataclasses.replace(sc, leader_safety_filter=False), mode)
    margins.below(f"{mode}, the leader blind: closest leader - F1 (m)", float(_leader_to_f1(blind.states).min()), 20.0)
    assert "leader_safety" not in blind.meta
    s = run_scenario(sc, mode)
    margins.above(f"{mode}, the leader avoids: closest leader - F1 (m)", float(_leader_to_f1(s.states).min()), R_C)
    lead = s.meta["leader_safety"]
    assert lead["safety_infeasible"] == 0 and lead["infeasible_steps"] == []
    assert 5 <= lead["safety_interventions"] <= 100  # it acts, and only around the encounter
    assert np.isfinite(s.commands[:, 0]).all() and np.abs(s.commands[:, 0]).max() <= sc.controller.u_max + 1e-12
    profile = np.array([sc.leader_profile.at(t) for t in s.t[:-1]])
    changed = np.flatnonzero(np.abs(s.commands[:, 0] - profile).max(axis=1) > 0.0)
    assert changed.size == lead["safety_interventions"]
    assert changed.min() * sc.controller.dt > 3.0  # not before F1 has failed and the turn brings it near
    assert np.array_equal(s.commands[:changed.min(), 0], profile[:changed.min()])  # the profile bit for bit till then


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_a_cub_leader_avoids_a_failed_cub_in_its_path_within_the_envelope(root, mode: str, margins) -> None:
    """failed_follower_leader_jsbsim.yaml (J3Cubs, JSBSim truth): blind, the leader passes F1 at 7.4 m (NMPCF) /
    16.0 m (NMPCF-M); avoiding, its filter on the Cub's envelope and lag keeps R_c (measured 50.8 / 48.9 m), never
    infeasible, every command it flies within the Cub's box (a_T in [-0.5, 0.7], abs(a_N) <= 9.81 m/s^2)."""
    sc = load_scenario(root / "config" / "scenarios" / "failed_follower_leader_jsbsim.yaml")
    assert sc.leader_safety_filter and sc.truth.model == "jsbsim"
    blind = run_scenario(dataclasses.replace(sc, leader_safety_filter=False), mode)
    margins.below(f"Cubs, {mode}, blind: closest leader - F1 (m)", float(_leader_to_f1(blind.states).min()), 20.0)
    s = run_scenario(sc, mode)
    margins.above(f"Cubs, {mode}, avoiding: closest leader - F1 (m)", float(_leader_to_f1(s.states).min()), R_C)
    lead = s.meta["leader_safety"]
    assert lead["safety_infeasible"] == 0 and lead["safety_interventions"] > 0
    c = sc.controller
    u = s.commands[:, 0]
    assert np.isfinite(u).all()
    assert u[:, 0].min() >= c.a_t_min - 1e-12 and u[:, 0].max() <= c.a_t_max + 1e-12
    assert np.abs(u[:, 1]).max() <= c.a_n_max + 1e-12


def test_the_papers_scenario_is_the_same_bit_for_bit_with_the_leader_guard(paper) -> None:
    """Table 4 (ideal sensors, the followers 55-70 m from the leader): the leader's filter never acts, and every
    state and command is the flight without it."""
    for mode in ("nmpcf", "nmpcf-m"):
        a = run_scenario(paper, mode)
        b = run_scenario(dataclasses.replace(paper, leader_safety_filter=True), mode)
        assert b.meta["leader_safety"]["safety_interventions"] == 0
        assert np.array_equal(a.states, b.states) and np.array_equal(a.commands, b.commands)


def test_the_leaders_sensor_draws_leave_the_followers_draws_as_they_were(paper) -> None:
    """The leader's sensor is an emulator of its own ([seed, 1]): the followers' measurements of a noisy step are
    the same numbers whether or not the leader measures too, and the leader's differ from theirs."""
    noisy = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, rates="estimated")
    sc = dataclasses.replace(paper, sensors=noisy)
    states = np.array([[0.0, 0.0, 30.0, 0.0], [-50.0, -50.0, 30.0, 0.0], [-50.0, 50.0, 30.0, 0.0]])
    alone = SensorEmulator(noisy, 7, 2, sc.controller.dt).measure_all(0.0, states)
    team = SensorEmulator(noisy, 7, 2, sc.controller.dt)
    eyes = leader_sensors(sc, 7)
    (lm,) = eyes.measure_all(0.0, states)
    both = team.measure_all(0.0, states)
    for a, b in zip(alone, both):
        assert np.array_equal(a.polar, b.polar, equal_nan=True) and np.array_equal(a.valid, b.valid)
    assert lm.polar.shape == (2, 4) and np.array_equal(lm.own, states[0, 2:4])
    rho = np.hypot(50.0, 50.0)
    assert np.all(np.abs(lm.polar[lm.valid, 0] - rho) < 5.0)  # the leader measures F1 and F2 (noise 1 m)


def test_the_leaders_sensor_limits_its_followers_to_follower_range(paper) -> None:
    """For the leader, rows 0 .. F-1 are the followers (``follower_range``), the intruders after them to
    ``max_range``."""
    model = SensorModel(follower_range=100.0, max_range=1000.0)
    states = np.array([[0.0, 0.0, 30.0, 0.0], [-50.0, 0.0, 30.0, 0.0], [-500.0, 0.0, 30.0, 0.0],
                       [0.0, 500.0, 30.0, 0.0]])  # F1 at 50 m, F2 at 500 m, intruder X1 at 500 m
    (lm,) = SensorEmulator(model, 0, 2, paper.controller.dt, observers=(0,)).measure_all(0.0, states)
    assert lm.valid.tolist() == [True, False, True]
    assert lm.polar[0, 0] == pytest.approx(50.0) and lm.polar[2, 0] == pytest.approx(500.0)


def test_the_leaders_intent_carries_what_it_flies_now_then_its_profile(paper) -> None:
    g = LeaderGuidance(paper.leader_profile, 0.1, 5)
    plain = g.intent(3.0)
    flown = g.intent(3.0, np.array([-4.0, 9.0]))
    assert flown.accel[0].tolist() == [-4.0, 9.0]
    assert np.array_equal(flown.accel[1:], plain.accel[1:]) and not np.array_equal(flown.accel[0], plain.accel[0])
    assert np.array_equal(g.intent(3.0).accel, plain.accel)  # the profile's own array is not written


def test_a_non_finite_own_state_gives_the_profile_in_the_box_flagged_infeasible(paper) -> None:
    guard = LeaderGuard.from_scenario(dataclasses.replace(paper, leader_safety_filter=True))
    polar = np.array([[60.0, 0.5, 0.0, 0.0], [60.0, -0.5, 0.0, 0.0]])
    ok = Measurement(t=0.0, own=np.array([30.0, 0.0]), polar=polar, valid=np.ones(2, dtype=bool))
    cmd, status = guard.step(ok, np.array([0.5, 1.0]))
    assert cmd.tolist() == [0.5, 1.0] and not status.active
    bad = Measurement(t=0.1, own=np.array([np.nan, 0.0]), polar=polar, valid=np.ones(2, dtype=bool))
    cmd, status = guard.step(bad, np.array([50.0, -1.0]))
    assert status.infeasible and np.isfinite(cmd).all() and abs(cmd[0]) <= paper.controller.u_max
    assert guard.infeasible == 1


def _raw(root) -> dict:
    return yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))


@pytest.mark.parametrize("value", ["yes", 1, None, [True]])
def test_a_bad_leader_safety_filter_is_refused_in_one_line(root, value) -> None:
    raw = copy.deepcopy(_raw(root))
    raw["leader"]["safety_filter"] = value
    with pytest.raises(ScenarioError) as err:
        parse_scenario(raw, "x.yaml")
    assert "\n" not in str(err.value) and "leader.safety_filter" in str(err.value)
    assert "true or false" in str(err.value)


def test_absent_the_leader_flies_blind_as_before(root) -> None:
    assert not parse_scenario(_raw(root), "x.yaml").leader_safety_filter
    raw = _raw(root)
    raw["leader"]["safety_filter"] = True
    assert parse_scenario(raw, "x.yaml").leader_safety_filter
