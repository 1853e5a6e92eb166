"""The tracking filter (core.tracker): its process Jacobian, Eq. 34 with ideal sensors, gating, dropouts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.estimator import AccelEstimator
from nmpc_formation.core.scenario import Scenario
from nmpc_formation.core.simulator import make_followers
from nmpc_formation.core.solver import NmpcSolver, Problem
from nmpc_formation.core.tracker import PolarTracker, TrackerSettings, process
from nmpc_formation.core.world import LeaderGuidance, SensorEmulator, TeamTruth, canonical_states


def test_process_jacobian_equals_finite_differences() -> None:
    x = np.array([[180.0, 0.7, -4.0, 0.015, 1.3, -2.2], [60.0, -2.5, 3.0, -0.04, -0.5, 4.0]])
    u = np.array([2.0, -3.0])
    _, jac = process(x, 31.0, 0.2, u, 0.1)
    for j in range(6):
        h = 1e-6 * max(1.0, abs(x[0, j]))
        xp, xm = x.copy(), x.copy()
        xp[:, j] += h
        xm[:, j] -= h
        fd = (process(xp, 31.0, 0.2, u, 0.1)[0] - process(xm, 31.0, 0.2, u, 0.1)[0]) / (2 * h)
        np.testing.assert_allclose(jac[:, :, j], fd, rtol=1e-5, atol=1e-8)


def test_with_ideal_sensors_the_filter_gives_the_papers_estimate(paper: Scenario) -> None:
    """The paper scenario's first 20 s in closed loop with ideal sensors: the filter's acceleration of
    the leader and of the other follower equals Eq. 29-30 computed on the same data to 1e-3 m/s^2
    (from the second step on; Eq. 31 gives 0 at the first)."""
    truth = TeamTruth.from_scenario(paper)
    leader = LeaderGuidance(paper.leader_profile, paper.controller.dt, paper.controller.horizon)
    sensors = SensorEmulator(paper.sensors, 0)
    ctls = make_followers(paper, "nmpcf-m")
    assert all(c.tracker is not None for c in ctls)  # the default
    dt = paper.controller.dt
    refs = [AccelEstimator(2, dt, 3.0 * 9.81) for _ in ctls]
    worst = 0.0
    for k in range(200):
        t = truth.t
        cmd = [leader.command(t)]
        for c, ref, meas in zip(ctls, refs, sensors.measure_all(t, canonical_states(truth.states))):
            out = c.step(meas, *paper.mission_at(t).slots[c.config.name])
            init = np.concatenate([meas.polar, out.result.other_states[0, :len(c.config.others), 4:]], axis=1)
            paper_estimate = ref.update(init[:, :4], meas.valid)
            if k >= 1:
                worst = max(worst, float(np.abs(out.estimate - paper_estimate).max()))
            # Eq. 29's x+(k+1): the model's one step with the estimate and the command applied
            p = NmpcSolver(c.config.solver).params_for(Problem(meas.own, init, np.zeros((1, 2, 2)), 70.0, 0.0))
            own_tr, oth_tr = np.empty((2, 2)), np.empty((2, 2, 6))
            K.rollout(meas.own, init, paper_estimate[None], out.command[None], p, own_tr, oth_tr)
            ref.record_prediction(init, oth_tr[1], paper_estimate, meas.valid)
            cmd.append(out.command)
        truth.step(np.array(cmd))
    print(f"worst difference {worst:.2e} m/s^2")
    assert worst < 1e-3, worst


def _tracker(**kw: float) -> PolarTracker:
    return PolarTracker(1, TrackerSettings(dt=0.1, sigma_range=1.0, sigma_los=math.radians(0.5), **kw))


def test_an_outlier_is_refused_counted_and_leaves_the_track_alone() -> None:
    tr = _tracker()
    z = np.array([[200.0, 0.3, np.nan, np.nan]])
    rng = np.random.default_rng(0)
    for _ in range(50):  # a vehicle holding station at 200 m
        tr.predict(30.0, 0.0, np.zeros(2))
        zn = z.copy()
        zn[0, 0] += rng.normal(0.0, 1.0)
        zn[0, 1] += rng.normal(0.0, math.radians(0.5))
        assert tr.update(zn, np.array([True]))[0]
    before = tr.x.copy()
    tr.predict(30.0, 0.0, np.zeros(2))
    predicted = tr.x.copy()
    used = tr.update(np.array([[260.0, 0.3, np.nan, np.nan]]), np.array([True]))  # 60 m off: 60 sigma
    assert not used[0] and tr.refused[0] == 1 and tr.restarts[0] == 0
    np.testing.assert_array_equal(tr.x, predicted)  # the track is only predicted
    assert abs(tr.x[0, 0] - before[0, 0]) < 1.0
    for _ in range(4):  # the same far range four more times: the vehicle really is there
        tr.predict(30.0, 0.0, np.zeros(2))
        tr.update(np.array([[260.0, 0.3, np.nan, np.nan]]), np.array([True]))
    assert tr.refused[0] == 5 and tr.restarts[0] == 1
    assert tr.x[0, 0] == pytest.approx(260.0)


def test_a_dropout_is_bridged_by_prediction_and_widens_the_position_sigma() -> None:
    tr = _tracker()
    for k in range(30):
        tr.predict(30.0, 0.0, np.zeros(2))
        tr.update(np.array([[150.0 - 2.0 * 0.1 * k, 0.2, np.nan, np.nan]]), np.array([True]))
    sigma0 = float(tr.position_sigma()[0])
    rho0 = float(tr.x[0, 0])
    for _ in range(5):  # half a second without a measurement
        tr.predict(30.0, 0.0, np.zeros(2))
        tr.update(np.full((1, 4), np.nan), np.array([False]))
    assert tr.position_sigma()[0] > 1.5 * sigma0
    assert tr.x[0, 0] == pytest.approx(rho0 - 1.0, abs=0.5)  # closing at 2 m/s, dead reckoned


def _evasion(tracker: PolarTracker, seed: int = 0) -> tuple[float, float, int]:
    """A vehicle 150 m ahead of a straight-flying follower (both 30 m/s) starts a 2 g turn at t = 5 s and holds
    it 1.5 s; range 2 m, LOS 1 deg noise. Returns the largest position error [m] and range-rate error [m/s]
    from the turn's start to 2 s after its end, and the refusals."""
    rng = np.random.default_rng(seed)
    dt, v = 0.1, 30.0
    own = np.array([0.0, 0.0])
    other, heading = np.array([150.0, 0.0]), 0.0
    worst = worst_rate = 0.0
    prev_rho = math.hypot(*(other - own))
    for k in range(86):
        t = k * dt
        if k:
            tracker.predict(v, 0.0, np.zeros(2))
        rel = other - own
        z = np.array([[math.hypot(*rel) + rng.normal(0.0, 2.0),
                       math.atan2(rel[1], rel[0]) + rng.normal(0.0, math.radians(1.0)), np.nan, np.nan]])
        tracker.update(z, np.array([True]))
        if t >= 5.0:
            est = tracker.x[0, 0] * np.array([math.cos(tracker.x[0, 1]), math.sin(tracker.x[0, 1])])
            worst = max(worst, float(np.linalg.norm(est - rel)))
        turn = 2 * 9.81 / v if 5.0 <= t < 6.5 else 0.0  # [rad/s]
        own = own + dt * np.array([v, 0.0])
        other = other + dt * v * np.array([math.cos(heading + 0.5 * turn * dt), math.sin(heading + 0.5 * turn * dt)])
        heading += turn * dt
        rho = math.hypot(*(other - own))
        if t >= 5.0:  # the true range rate over the coming step against the track's
            worst_rate = max(worst_rate, abs((rho - prev_rho) / dt - float(tracker.x[0, 2])))
        prev_rho = rho
    return worst, worst_rate, int(tracker.refused[0])


def test_the_imm_keeps_closer_to_a_2g_evasion_than_the_quiet_filter() -> None:
    """A 2 g turn of a vehicle 150 m away, 2x noise, five noise seeds: the single quiet filter (jerk density 1)
    falls 5.8-6.4 m behind, the two-model IMM 4.2-4.7 m (it shifts weight to its manoeuvring model)."""
    sr, sl = 2.0, math.radians(1.0)
    for seed in range(5):
        single = PolarTracker(1, TrackerSettings(dt=0.1, sigma_range=sr, sigma_los=sl, maneuver_jerk_psd=0.0))
        imm = PolarTracker(1, TrackerSettings(dt=0.1, sigma_range=sr, sigma_los=sl))
        assert (single.models, imm.models) == (1, 2)
        err_single, _, _ = _evasion(single, seed)
        err_imm, _, refused = _evasion(imm, seed)
        print(f"seed {seed}: single {err_single:.1f} m, IMM {err_imm:.1f} m")
        assert refused == 0
        assert err_imm < 0.85 * err_single, (seed, err_imm, err_single)


def test_the_imm_stays_quiet_in_straight_flight() -> None:
    """No manoeuvre (2x noise): the quiet model keeps most of the probability; the price of the IMM is an
    acceleration estimate about 1.5x as noisy as the single filter's (0.86 against 0.58 m/s^2 rms), which the
    estimate's fading over the horizon and the closed loop absorb (ROBUSTNESS.md: terminal errors)."""
    sr, sl = 2.0, math.radians(1.0)
    rng = np.random.default_rng(3)
    trs = [PolarTracker(1, TrackerSettings(dt=0.1, sigma_range=sr, sigma_los=sl, maneuver_jerk_psd=q))
           for q in (0.0, 30.0)]
    acc = [[], []]
    for k in range(300):
        z = np.array([[150.0 + rng.normal(0.0, sr), 0.1 + rng.normal(0.0, sl), np.nan, np.nan]])
        for i, tr in enumerate(trs):
            if k:
                tr.predict(30.0, 0.0, np.zeros(2))
            tr.update(z, np.array([True]))
            if k >= 100:
                acc[i].append(tr.accel()[0].copy())
    print(f"quiet model probability {trs[1].mu[0, 0]:.2f}")
    assert trs[1].mu[0, 0] > 0.8
    rms = [float(np.sqrt(np.mean(np.square(a)))) for a in acc]
    print(f"acceleration rms single {rms[0]:.3f}, IMM {rms[1]:.3f} m/s^2")
    assert rms[1] < 1.7 * rms[0]


def _bang_bang(tracker: PolarTracker, rows: int, seed: int = 0) -> np.ndarray:
    """A vehicle 60 m ahead and 30 m abeam of a straight-flying follower (both 30 m/s) flies a_T = a_N = +2 g for
    1 s from t = 2 s, then -2 g for 1 s (the swap's bang-bang: 4 g of change at once); 1 m / 0.5 deg noise, the
    same measurement in each of ``rows`` rows. Returns each row's position error [m] (T, rows) from t = 2 s of the
    track predicted 0.3 s on (as a follower with 0.3 s sensing latency flies it), against the truth then."""
    rng = np.random.default_rng(seed)
    dt, v = 0.1, 30.0
    own, other, heading, speed = np.array([0.0, 0.0]), np.array([60.0, 30.0]), 0.0, v
    path = []
    for k in range(64):  # the truth first: (own, other) at each step
        t = k * dt
        path.append((own.copy(), other.copy()))
        sign = 1.0 if 2.0 <= t < 3.0 else -1.0 if 3.0 <= t < 4.0 else 0.0
        turn, acc = sign * 2 * 9.81 / speed, sign * 2 * 9.81
        own = own + dt * np.array([v, 0.0])
        mid = heading + 0.5 * turn * dt
        other = other + dt * (speed + 0.5 * acc * dt) * np.array([math.cos(mid), math.sin(mid)])
        heading, speed = heading + turn * dt, speed + acc * dt
    out = []
    for k in range(60):
        if k:
            tracker.predict(v, 0.0, np.zeros(2))
        rel = path[k][1] - path[k][0]
        z = np.array([math.hypot(*rel) + rng.normal(0.0, 1.0),
                      math.atan2(rel[1], rel[0]) + rng.normal(0.0, math.radians(0.5)), np.nan, np.nan])
        tracker.update(np.tile(z, (rows, 1)), np.ones(rows, dtype=bool))
        if k * dt >= 2.0:
            ahead = tracker.copy()
            ahead.predict(v, 0.0, np.zeros(2), steps=3)
            est = ahead.x[:, 0:1] * np.stack([np.cos(ahead.x[:, 1]), np.sin(ahead.x[:, 1])], axis=-1)
            out.append(np.linalg.norm(est - (path[k + 3][1] - path[k + 3][0]), axis=1))
    return np.array(out)


def test_the_others_manoeuvring_density_leaves_the_leaders_track_alone_and_keeps_a_bang_bang_teammate() -> None:
    """``others_maneuver_jerk_psd``: row 0 (the leader) keeps the shipped model bit for bit, the other rows fly the
    given one, exactly as a tracker built with it. On a teammate flying the swap's bang-bang 2 g (``_bang_bang``)
    the shipped 30 m^2/s^5 lags until the gate refuses the true measurements and the track restarts (measured,
    seeds 0-4: 5, 5, 0, 1, 5 refused; 0.3 s ahead 9.1-22.9 m off); 300 m^2/s^5 refuses none (6.8-9.4 m): the case
    of air_scenarios.yaml's one flight below R_c (docs/safety_filter.md, "Is the track's sigma true?")."""
    base = dict(dt=0.1, sigma_range=1.0, sigma_los=math.radians(0.5))
    refused_shipped = 0
    for seed in range(5):
        trs = [PolarTracker(2, TrackerSettings(**base, **kw)) for kw in (
            {}, {"others_maneuver_jerk_psd": 300.0}, {"maneuver_jerk_psd": 300.0})]
        shipped, split, agile = (_bang_bang(tr, 2, seed) for tr in trs)
        np.testing.assert_array_equal(split[:, 0], shipped[:, 0])  # the leader's row: as shipped
        np.testing.assert_array_equal(split[:, 1], agile[:, 1])  # the others': the given model
        print(f"seed {seed}: 0.3 s ahead, largest error shipped {shipped[:, 1].max():.1f} m, agile "
              f"{agile[:, 1].max():.1f} m; refused {trs[0].refused[1]} / {trs[2].refused[1]}")
        assert trs[1].refused[1] == 0 and trs[2].refused[1] == 0
        assert agile[:, 1].max() < min(shipped[:, 1].max(), 12.0)
        refused_shipped += int(trs[0].refused[1])
    assert refused_shipped >= 10  # the shipped model loses that teammate (what the key is for)
    with pytest.raises(ValueError, match="others_maneuver_jerk_psd"):
        TrackerSettings(**base, maneuver_jerk_psd=0.0, others_maneuver_jerk_psd=300.0)
