"""Closed-loop runs of the paper scenario: Table 4's thresholds, determinism, more followers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import Scenario, SensorModel, load_scenario
from nmpc_formation.core.simulator import run_scenario


@pytest.fixture(scope="module")
def paper_runs(paper: Scenario) -> dict:
    out = {}
    for mode in ("nmpcf", "nmpcf-m", "nmpcf-zero"):
        s = run_scenario(paper, mode)
        out[mode] = mission_metrics(paper, s.states, s.commands)
    s = run_scenario(paper, "nmpcf-m", maneuver_tau=math.inf)  # the paper's Eq. 32: the estimate held
    out["nmpcf-m-eq32"] = mission_metrics(paper, s.states, s.commands)
    return out


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m", "nmpcf-m-eq32"])
def test_paper_scenario_meets_table_4(paper_runs: dict, mode: str, margins) -> None:
    limits = {"I": 2.5, "II": 0.5, "III": 2.5}
    for m in paper_runs[mode]:
        for f, e in m["followers"].items():
            margins.above(f"min distance {m['name']} {f}", e["min_distance_m"], 30.0)
            margins.below(f"terminal range error {m['name']} {f}", e["terminal_range_error_m"], limits[m["name"]])
            assert e["max_abs_u_mps2"] <= 2 * 9.81 + 1e-12


def test_nmpcf_m_is_close_to_nmpcf_and_zero_assumption_is_worse(paper_runs: dict) -> None:
    """The paper's claims (Sec. 4.1-4.2) for its own method: NMPCF-M with Eq. 32 is as good as NMPCF."""
    for name in ("I", "III"):
        full = {f: e["terminal_range_error_m"] for f, e in _mission(paper_runs["nmpcf"], name).items()}
        mod = {f: e["terminal_range_error_m"] for f, e in _mission(paper_runs["nmpcf-m-eq32"], name).items()}
        zero = {f: e["terminal_range_error_m"] for f, e in _mission(paper_runs["nmpcf-zero"], name).items()}
        for f in full:
            assert abs(mod[f] - full[f]) < 0.5
            assert zero[f] > 2.0 * full[f] and zero[f] > full[f] + 2.0


def test_default_nmpcf_m_is_no_worse_than_the_papers_anywhere(paper_runs: dict) -> None:
    """Our default (the filter's estimate decaying over the horizon, tau 10 s) against Eq. 32's held
    estimate, ideal sensors: at most 0.2 m worse in any mission (II: +0.05, +0.14 m), better in I and III."""
    for m_ours, m_paper in zip(paper_runs["nmpcf-m"], paper_runs["nmpcf-m-eq32"]):
        for f, e in m_ours["followers"].items():
            assert e["terminal_range_error_m"] <= m_paper["followers"][f]["terminal_range_error_m"] + 0.2, (m_ours["name"], f)
    for name in ("I", "III"):
        assert max(e["terminal_range_error_m"] for e in _mission(paper_runs["nmpcf-m"], name).values()) < 0.8


def _mission(missions: list, name: str) -> dict:
    return next(m["followers"] for m in missions if m["name"] == name)


def test_runs_are_deterministic_even_with_noise(paper: Scenario) -> None:
    sc = dataclasses.replace(paper, duration=10.0,
                             sensors=SensorModel(range_noise=1.0, los_noise=np.radians(0.5), dropout=0.1,
                                                 rates="estimated"))
    a = run_scenario(sc, "nmpcf-m")
    b = run_scenario(sc, "nmpcf-m")
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.commands, b.commands)
    c = run_scenario(sc, "nmpcf-m", seed=99)
    assert not np.array_equal(a.states, c.states)  # the seed is what fixes the noise


def test_observe_sees_every_follower_step_as_flown_and_changes_nothing(paper: Scenario) -> None:
    """``run_scenario(observe=...)``: one call per follower and step, in order, with the output whose command the
    Series records; the flight is the one without it, bit for bit."""
    sc = dataclasses.replace(paper, duration=5.0,
                             sensors=SensorModel(range_noise=1.0, los_noise=np.radians(0.5), dropout=0.1,
                                                 rates="estimated"))
    calls: list[tuple[str, float, np.ndarray]] = []
    s = run_scenario(sc, "nmpcf-m", observe=lambda ctl, meas, out: calls.append(
        (ctl.config.name, meas.t, out.command.copy())))
    plain = run_scenario(sc, "nmpcf-m")
    np.testing.assert_array_equal(s.states, plain.states)
    assert len(calls) == sc.steps * len(sc.followers)
    assert [c[0] for c in calls[:4]] == ["F1", "F2", "F1", "F2"]
    flown = np.array([c[2] for c in calls]).reshape(sc.steps, len(sc.followers), 2)
    np.testing.assert_array_equal(flown, s.commands[:, 1:])
    assert calls[-1][1] == pytest.approx((sc.steps - 1) * sc.controller.dt)


def test_four_followers_fly_without_collision(root, margins) -> None:
    """Mission III swaps F3 and F4 head-on: the hard case for collision avoidance."""
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    assert len(sc.followers) == 4
    for mode in ("nmpcf", "nmpcf-m"):
        s = run_scenario(sc, mode)
        ms = mission_metrics(sc, s.states, s.commands)
        margins.above(f"{mode} team min distance", min(m["team_min_distance_m"] for m in ms), 31.0)  # R_c 30 m
        margins.below(f"{mode} worst terminal range error",
                      max(e["terminal_range_error_m"] for m in ms for e in m["followers"].values()), 3.0)
        margins.above(f"{mode} slowest speed", s.states[:, 1:, 2].min(), 15.0 - 1.0)  # a soft envelope: some slack


def test_the_head_on_swap_keeps_a_margin_over_r_c_with_and_without_robust_intents(root, margins) -> None:
    """The collision penalty acts at R_c + collision_buffer (5 m): the swap keeps >= 31 m whether the other
    followers are predicted on their intents alone or also on their estimates (measured 35.3 m; without
    the buffer it was 30.3-30.4 m on one CPU and 30.4-33.1 m on another: last-bit chaos)."""
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    sc = dataclasses.replace(sc, duration=110.0)  # the swap is at 100-110 s
    for robust in (False, True):
        s = run_scenario(sc, "nmpcf", robust_intents=robust)
        sep = min(m["team_min_distance_m"] for m in mission_metrics(sc, s.states, s.commands))
        margins.above(f"swap min distance, robust intents {robust}", sep, 31.0)


def test_the_closing_margin_keeps_noisy_swaps_clear_and_adds_room_over_seeds(root, margins) -> None:
    """four_followers on noisy sensors (range 1 m, LOS 0.5 deg, 10 % dropout, rates estimated), no radio, the
    mirrored-V swap at 100-110 s, noise seeds 0-11: with and without the radius grown by 0.3 s of closing speed (an
    option, off by default). A claim about a setting is a claim about many flights: one seed decided this test
    before, and on an AVX-512 CPU seed 18 flew 39.2 m without the margin and 35.5 m with it, where the CPU it was
    written on flew 33.7 and 37.1 m. Measured over these 12 seeds on four CPU code paths (scripts/test_cpu_paths.sh:
    AVX-512, AVX2, baseline numpy loops; baseline libm): the closest flight 34.1 m; medians 38.9-39.8 m without, 43.0-44.0
    m with, the margin's median gain 3.9-5.0 m."""
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    sensors = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, rates="estimated")
    sc = dataclasses.replace(sc, sensors=sensors, duration=110.0)  # the swap is at 100-110 s
    seps: dict[float, list[float]] = {0.0: [], 0.3: []}
    for seed in range(12):
        for closing, out in seps.items():
            flown = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, closing_margin=closing))
            s = run_scenario(flown, "nmpcf-m", seed=seed)
            out.append(min(m["team_min_distance_m"] for m in mission_metrics(flown, s.states, s.commands)))
    margins.above("closest of 24 flights", min(min(v) for v in seps.values()), 31.0, seps)  # R_c = 30 m
    margins.above("median gain of the margin", float(np.median(seps[0.3]) - np.median(seps[0.0])), 1.5, seps)


@pytest.mark.parametrize("r_c", [34.0, 40.0, 50.0])
def test_estimated_followers_keep_any_collision_radius_in_the_head_on_swap(root, r_c: float, margins) -> None:
    """NMPCF-M, four followers, R_c other than the paper's: these passed 0.7, 9.0 and 3.5 m apart while
    a vehicle predicted through the follower made the prediction overflow (J = inf, stale plan flown)."""
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    sc = dataclasses.replace(sc, duration=110.0,  # the swap is at 100-110 s
                             controller=dataclasses.replace(sc.controller, collision_radius=r_c))
    s = run_scenario(sc, "nmpcf-m")
    assert np.isfinite(s.cost).all()
    sep = min(m["team_min_distance_m"] for m in mission_metrics(sc, s.states, s.commands))
    margins.above("swap min distance", sep, r_c - 0.5)  # a soft penalty: a little inside R_c, not a near miss


def test_comm_failure_in_auto_switches_to_the_estimate(paper: Scenario, margins) -> None:
    sc = dataclasses.replace(paper, duration=30.0, comm_failure_at=20.0)
    s = run_scenario(sc, "auto")
    k_fail = 200
    assert s.intent_used[:k_fail].all() and not s.intent_used[k_fail:].any()
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), 30.0)


def test_collision_penalty_is_what_keeps_the_head_on_swap_apart(root, margins) -> None:
    """four_followers.yaml's mirrored V: without mu F3 and F4 fly into each other (1.0-1.1 m), with it
    they keep R_c. (crossing.yaml, used here first, keeps 43 m even without mu: its 5.1 m without mu
    was the prediction overflow bounded since, not the missing penalty.)"""
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    sc = dataclasses.replace(sc, duration=110.0)  # the swap is at 100-110 s
    for mode in ("nmpcf", "nmpcf-m"):
        seps = {}
        for mu in (0.0, 1e4):
            run = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, mu=mu))
            s = run_scenario(run, mode)
            seps[mu] = min(m["team_min_distance_m"] for m in mission_metrics(run, s.states, s.commands))
        margins.below(f"{mode} swap min distance without mu", seps[0.0], 10.0)
        margins.above(f"{mode} swap min distance with mu", seps[1e4], 31.0)
