"""NMPCF-M's acceleration estimator (Eq. 29-31, 34) and the onboard rate filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.dynamics import other_motion_from_polar, relative_polar, rk4_step
from nmpc_formation.core.estimator import RateEstimator
from nmpc_formation.core.follower import FollowerConfig, FollowerController, Measurement
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings


@pytest.mark.parametrize(("estimator", "tol"), [("paper", 1e-9), ("ekf", 1e-3)])
def test_constant_leader_acceleration_is_recovered_exactly_after_one_step(estimator: str, tol: float) -> None:
    """Eq. 34: a_hat_L(k) = a_L(k-1) when the truth moves as the prediction model does; the tracking
    filter, told the sensor is ideal, gives the same to 1e-3 m/s^2 (its rate rows are Eq. 8's Euler step)."""
    settings = SolverSettings(horizon=20)
    ctl = FollowerController(FollowerConfig("F1", ("leader", "F2"), mode="nmpcf-m", solver=settings,
                                            estimator=estimator, sigma_range=0.0, sigma_los=0.0))
    a_true = np.array([[1.7, -4.2], [0.0, 2.5]])  # leader and the other follower, constant
    own = np.array([30.0, 0.1])
    polar = np.array([[210.0, 1.2, -3.0, 0.02], [380.0, 1.5, -1.0, 0.01]])
    oth = np.concatenate([polar, other_motion_from_polar(own[0], own[1], polar)], axis=1)  # consistent (Eq. 7)
    out0 = ctl.step(Measurement(0.0, own, oth[:, :4], np.ones(2, bool)), 70.0, math.radians(-45))
    assert not out0.estimate.any()  # Eq. 31: zero at k = 0
    # truth: one Euler step of the model with the true accelerations and the applied command
    params = NmpcSolver(settings).params_for(Problem(own, oth, np.zeros((1, 2, 2)), 70.0, 0.0))
    own_tr, oth_tr = np.empty((2, 2)), np.empty((2, 2, 6))
    K.rollout(own, oth, a_true[None], out0.command[None], params, own_tr, oth_tr)
    out1 = ctl.step(Measurement(0.1, own_tr[1], oth_tr[1, :, :4], np.ones(2, bool)), 70.0, math.radians(-45))
    np.testing.assert_allclose(out1.estimate, a_true, atol=tol)
    assert out1.sources == ("estimate", "estimate")
    np.testing.assert_allclose(out1.accel_used, a_true, atol=tol)  # the first horizon step uses it whole


@pytest.mark.parametrize("robust", [True, False])
def test_without_intents_another_follower_is_also_predicted_straight_on(robust: bool) -> None:
    """NMPCF-M: the other follower, seen turning (a_N = 2.5 m/s^2), is predicted in the collision terms twice - by
    its estimate and straight on at its estimated velocity (a follower seen turning away may stop turning); the
    leader once. ``robust_estimates=False`` keeps the single row."""
    settings = SolverSettings(horizon=20)
    ctl = FollowerController(FollowerConfig("F1", ("leader", "F2"), mode="nmpcf-m", solver=settings,
                                            sigma_range=0.0, sigma_los=0.0, robust_estimates=robust))
    a_true = np.array([[0.0, 0.0], [0.0, 2.5]])
    own = np.array([30.0, 0.1])
    polar = np.array([[210.0, 1.2, -3.0, 0.02], [380.0, 1.5, -1.0, 0.01]])
    oth = np.concatenate([polar, other_motion_from_polar(own[0], own[1], polar)], axis=1)
    out0 = ctl.step(Measurement(0.0, own, oth[:, :4], np.ones(2, bool)), 70.0, math.radians(-45))
    params = NmpcSolver(settings).params_for(Problem(own, oth, np.zeros((1, 2, 2)), 70.0, 0.0))
    own_tr, oth_tr = np.empty((2, 2)), np.empty((2, 2, 6))
    K.rollout(own, oth, a_true[None], out0.command[None], params, own_tr, oth_tr)
    out1 = ctl.step(Measurement(0.1, own_tr[1], oth_tr[1, :, :4], np.ones(2, bool)), 70.0, math.radians(-45))
    rows = out1.result.other_states  # (N + 1, rows, 6) [.., V_m, gamma_m]
    assert rows.shape[1] == (3 if robust else 2)
    turn = rows[-1, 1, 5] - rows[0, 1, 5]  # F2 by its estimate: turns
    assert turn == pytest.approx(2.5 / oth_tr[1, 1, 4] * 2.0, rel=0.2)  # a_N / V over 2 s, fading a little
    if robust:
        np.testing.assert_allclose(rows[:, 2, 4:], np.broadcast_to(rows[0, 2, 4:], rows[:, 2, 4:].shape), atol=1e-9)
        np.testing.assert_array_equal(rows[0, 2], rows[0, 1])  # the same vehicle, the same initial state


@pytest.mark.parametrize("estimator", ["paper", "ekf"])
def test_estimate_is_held_through_a_dropout(estimator: str) -> None:
    """A random-walk acceleration is predicted unchanged; the IMM re-mixes its two models' (equal) estimates, so
    'unchanged' is to rounding there (1e-12)."""
    settings = SolverSettings(horizon=10)
    ctl = FollowerController(FollowerConfig("F1", ("leader",), mode="nmpcf-m", solver=settings, estimator=estimator))
    own = np.array([30.0, 0.0])
    oth = np.array([[150.0, 0.5, -2.0, 0.01, 30.0, 0.3]])
    ctl.step(Measurement(0.0, own, oth[:, :4], np.array([True])), 70.0, 0.0)
    est_before = ctl.step(Measurement(0.1, own, oth[:, :4], np.array([True])), 70.0, 0.0).estimate
    out = ctl.step(Measurement(0.2, own, np.full((1, 4), np.nan), np.array([False])), 70.0, 0.0)
    np.testing.assert_allclose(out.estimate, est_before, rtol=1e-12, atol=0.0)
    assert np.all(np.isfinite(out.command))


def test_rate_filter_converges_to_true_rates_and_bridges_a_missed_measurement() -> None:
    rng = np.random.default_rng(1)
    dt = 0.1
    f = np.array([0.0, 0.0, 30.0, 0.0])
    o = np.array([150.0, 80.0, 32.0, 0.2])
    filt = RateEstimator(dt, sigma_range=1.0, sigma_los=math.radians(0.5))
    errs = []
    for k in range(300):
        true = relative_polar(f, o[None])
        meas = true.copy()
        meas[:, 0] += rng.normal(0, 1.0)
        meas[:, 1] += rng.normal(0, math.radians(0.5))
        valid = np.array([k % 10 != 5])  # one in ten missed
        est = filt.step(meas[:, 0], meas[:, 1], valid, np.zeros(2))
        if k > 100:
            errs.append(est[0, 2:] - true[0, 2:])
        f = rk4_step(f, np.zeros(2), dt)
        o = rk4_step(o, np.array([0.0, 1.0]), dt)
    errs = np.array(errs)
    assert np.all(np.isfinite(errs))
    rms = np.sqrt((errs ** 2).mean(axis=0))
    assert rms[0] < 1.5  # m/s, versus 14 m/s for a raw finite difference of 1 m noise at 10 Hz
    assert rms[1] < 0.01  # rad/s


def test_lost_leader_gives_the_safe_behaviour_and_the_follower_rejoins(paper) -> None:
    """No leader measurement for 3 s: hold speed and heading (u ~ 0), then back to the slot."""
    from nmpc_formation.core.simulator import make_followers
    from nmpc_formation.core.world import LeaderGuidance, SensorEmulator, TeamTruth

    truth = TeamTruth.from_scenario(paper)
    leader = LeaderGuidance(paper.leader_profile, 0.1, paper.controller.horizon)
    sensors = SensorEmulator(paper.sensors, 0)
    ctl = make_followers(paper, "nmpcf-m")
    lost_flags, cmds = [], []
    for k in range(900):  # 90 s: mission I, then II (blackout 50-53 s)
        t = truth.t
        meas = sensors.measure_all(t, truth.states)
        if 50.0 <= t < 53.0:
            meas[0].valid[0] = False
            meas[0].polar[0] = np.nan
        mission = paper.mission_at(t)
        cmd = [leader.command(t)]
        for c, m in zip(ctl, meas):
            out = c.step(m, *mission.slots[c.config.name])
            cmd.append(out.command)
            if c.config.name == "F1":
                lost_flags.append(out.leader_lost)
                cmds.append(out.command)
        truth.step(np.array(cmd))
    lost_flags = np.array(lost_flags)
    t = 0.1 * np.arange(900)
    assert not lost_flags[t < 51.0].any()  # dead reckoning for the first second
    assert lost_flags[(t > 51.05) & (t < 53.0)].all() and not lost_flags[t >= 53.0].any()
    assert np.abs(np.array(cmds)[(t > 51.5) & (t < 53.0)]).max() < 0.5  # holds speed and heading
    lead, f1 = truth.states[0], truth.states[1]
    rho = float(np.hypot(*(lead[:2] - f1[:2])))
    assert abs(rho - 70.0) < 1.0  # rejoined its mission-II slot range
