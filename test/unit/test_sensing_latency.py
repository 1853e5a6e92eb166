"""Sensing as it is (issue 28, item 2): late measurements stamped with their capture time, a capture rate of their
own, a range noise that grows with range, and the followers' compensation of the latency (docs/sensing.md)."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from nmpc_formation.core.dynamics import relative_polar
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.follower import FollowerConfig, FollowerController
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import SensorModel, load_scenario, parse_scenario
from nmpc_formation.core.sensing import OwnHistory, SensorSchedule, range_sigma
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import SolverSettings
from nmpc_formation.core.step_inputs import SensorInbox
from nmpc_formation.core.tracker import PolarTracker, TrackerSettings
from nmpc_formation.core.world import SensorEmulator
from support.paths import ROOT

DT = 0.1


def _states(t: float) -> np.ndarray:
    """A leader crossing ahead of follower 1: the leader at (100, 100) flying south at 30 m/s, the follower at the
    origin flying east at 30 m/s (both straight: the relative velocity is 42 m/s); a second follower far behind."""
    st = np.zeros((3, 4))
    st[0] = (100.0, 100.0 - 30.0 * t, 30.0, -math.pi / 2)
    st[1] = (30.0 * t, 0.0, 30.0, 0.0)
    st[2] = (30.0 * t - 500.0, -300.0, 30.0, 0.0)
    return st


# --- the delay and the rate -------------------------------------------------------------------------------------

def test_a_measurement_taken_at_t_arrives_at_t_plus_latency_stamped_t_with_the_same_bits() -> None:
    model = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1)
    now = SensorEmulator(model, seed=4, followers=2, dt=DT)  # every step, at once: the reference
    late = SensorEmulator(dataclasses.replace(model, latency_s=0.3), seed=4, followers=2, dt=DT)
    taken = [now.measure_all(k * DT, _states(k * DT)) for k in range(40)]
    got = [late.measure_all(k * DT, _states(k * DT)) for k in range(40)]
    for k in range(40):
        for f in range(2):
            m = got[k][f]
            np.testing.assert_array_equal(m.own, _states(k * DT)[f + 1, 2:4])  # the own nav is not delayed
            if k < 3:
                assert not m.fresh and not m.valid.any() and np.isnan(m.polar).all()
                continue
            src = taken[k - 3][f]
            assert m.fresh and m.polar_t == src.t == (k - 3) * DT
            np.testing.assert_array_equal(m.polar, src.polar)  # NaN where not measured, bit for bit elsewhere
            np.testing.assert_array_equal(m.valid, src.valid)
    assert sum(int(m.valid.sum()) for row in got[3:] for m in row) > 100


def test_a_late_sensor_in_wind_gives_the_own_air_data_of_now() -> None:
    """wind (issue 28 item 1) and sensors.latency_s (item 2) together: the own state a follower gets is what the truth
    says it measures of itself now (``own``: over the air mass in wind), never delayed, at every step."""
    late = SensorEmulator(SensorModel(latency_s=0.3, rate_hz=5.0), seed=4, followers=2, dt=DT)
    for k in range(20):
        st = _states(k * DT)
        own = st[:, 2:4] + np.array([[1.5, -0.02]])  # an air data that is not the ground track
        for f, m in enumerate(late.measure_all(k * DT, st, own)):
            np.testing.assert_array_equal(m.own, own[f + 1])


def test_latency_is_rounded_up_to_whole_steps() -> None:
    for lat, steps in ((0.0, 0), (0.1, 1), (0.15, 2), (0.3, 3), (0.30000000001, 3)):
        assert SensorSchedule(SensorModel(latency_s=lat), DT).delay == steps


@pytest.mark.parametrize(("rate", "per_s"), [(10.0, 10), (5.0, 5), (2.0, 2)])
def test_measurements_come_at_their_own_rate(rate: float, per_s: int) -> None:
    em = SensorEmulator(SensorModel(rate_hz=rate, latency_s=0.1), seed=0, followers=2, dt=DT)
    fresh = np.array([[m.fresh for m in em.measure_all(k * DT, _states(k * DT))] for k in range(100)])
    assert fresh.sum(axis=0).tolist() == [per_s * 10 - (1 if rate == 10.0 else 0)] * 2  # 10 s, the first 0.1 s late
    for s in range(1, 10):
        assert fresh[10 * s:10 * (s + 1), 0].sum() == per_s  # per second, every second


def test_without_the_new_keys_the_emulator_draws_as_before() -> None:
    model = SensorModel(range_noise=1.0, los_noise=0.01, dropout=0.1)
    a, b = SensorEmulator(model, seed=9), SensorEmulator(model, seed=9, dt=DT)
    for k in range(20):
        for ma, mb in zip(a.measure_all(k * DT, _states(k * DT)), b.measure_all(k * DT, _states(k * DT))):
            np.testing.assert_array_equal(ma.polar, mb.polar)
            assert mb.fresh and mb.polar_t is None


def test_latency_and_rate_need_the_sampling_time() -> None:
    with pytest.raises(ValueError, match="need the sampling time"):
        SensorEmulator(SensorModel(latency_s=0.1), seed=0)


# --- range noise that grows with range ---------------------------------------------------------------------------

def test_range_noise_grows_with_the_square_of_the_range_beyond_the_reference() -> None:
    model = SensorModel(range_noise=1.0, range_noise_ref=50.0)
    assert range_sigma(model, np.array([10.0, 50.0, 100.0, 200.0])).tolist() == [1.0, 1.0, 4.0, 16.0]
    assert range_sigma(SensorModel(range_noise=2.0), np.array([500.0])) == 2.0  # constant: the float itself
    rng_err = {}
    for rho in (40.0, 150.0):
        st = np.zeros((2, 4))
        st[:, 2] = 30.0
        st[0, :2] = (rho, 0.0)
        em = SensorEmulator(model, seed=1)
        rng_err[rho] = np.array([em.measure_all(0.0, st)[0].polar[0, 0] - rho for _ in range(4000)])
    assert np.std(rng_err[40.0]) == pytest.approx(1.0, rel=0.05)
    assert np.std(rng_err[150.0]) == pytest.approx(9.0, rel=0.05)  # (150 / 50)^2


def test_the_filter_assumes_the_same_growth() -> None:
    s = TrackerSettings(dt=DT, sigma_range=1.0, sigma_los=0.01, range_noise_ref=50.0)
    tr = PolarTracker(2, s)
    z = np.array([[40.0, 0.1, np.nan, np.nan], [200.0, 0.2, np.nan, np.nan]])
    r = tr._row_noise(z)
    assert r[:, 0].tolist() == [1.0, 256.0] and r[0, 1] == r[1, 1] == pytest.approx(1e-4)
    tr.update(z, np.array([True, True]))
    assert math.sqrt(tr.p[0, 0, 0]) == pytest.approx(1.0) and math.sqrt(tr.p[1, 0, 0]) == pytest.approx(16.0)


# --- the compensation --------------------------------------------------------------------------------------------

def _position_error(polar: np.ndarray, truth: np.ndarray) -> float:
    """Distance [m] between the relative positions of two (rho, lambda) pairs."""
    a = polar[0] * np.array([math.cos(polar[1]), math.sin(polar[1])])
    b = truth[0] * np.array([math.cos(truth[1]), math.sin(truth[1])])
    return float(np.hypot(*(a - b)))


def _late_errors(compensate: bool, latency: float = 0.3) -> np.ndarray:
    """Follower 1's predicted position error [m] of the leader at each step t (what its solver gets), the leader and
    the follower flying straight (the follower's command recorded as flown: 0), measurements ``latency`` late."""
    model = SensorModel(range_noise=0.0, los_noise=0.0, latency_s=latency, rates="estimated")
    em = SensorEmulator(model, seed=0, followers=2, dt=DT)
    ctl = FollowerController(FollowerConfig(name="F1", others=("leader", "F2"), solver=SolverSettings(dt=DT),
                                            rates="estimated", sigma_range=0.0, sigma_los=0.0,
                                            latency_compensation=compensate))
    out = []
    for k in range(28):  # (they would meet at t = 3.3 s)
        t = k * DT
        st = _states(t)
        meas = em.measure_all(t, st)[0]
        init, *_ = ctl._track(meas)
        if k >= 12:
            out.append(_position_error(init[0, :2], relative_polar(st[1], st[[0]])[0, :2]))
        ctl._history.record(t, float(st[1, 2]), float(st[1, 3]), np.zeros(2))
    return np.array(out)


def test_compensation_predicts_a_late_measurement_to_now() -> None:
    """42 m/s of relative speed and 0.3 s of latency: used as if taken now, the leader is 12.6 m off; predicted
    forward from its capture time with the own commands flown, within a millimetre."""
    late = _late_errors(compensate=False)
    comp = _late_errors(compensate=True)
    assert late.min() > 11.0 and late.max() < 14.0  # 42.4 m/s x 0.3 s = 12.7 m
    assert comp.max() < 1e-3  # (2e-5 m: the filter's own second-order step)
    assert comp.max() < late.min() / 1e4
    assert _late_errors(compensate=True, latency=0.0).max() < 1e-3


def test_own_history_predicts_each_stretch_with_the_inputs_flown() -> None:
    class Probe:
        def __init__(self) -> None:
            self.calls: list[tuple[float, float, float, int]] = []

        def predict(self, v_f: float, gamma_f: float, u: np.ndarray, steps: int = 1) -> None:
            self.calls.append((v_f, gamma_f, float(u[1]), steps))

    h = OwnHistory(DT, 10)
    for k in (0, 1, 3, 4):  # step 2 was not solved: step 1's inputs held over it
        h.record(k * DT, 30.0 + k, 0.1 * k, np.array([0.0, float(k)]))
    p = Probe()
    h.advance(p, 0.0, 0.5)
    assert p.calls == [(30.0, 0.0, 0.0, 1), (31.0, 0.1, 1.0, 2), (33.0, 0.1 * 3, 3.0, 1), (34.0, 0.4, 4.0, 1)]


def test_stamps_older_than_the_filters_newest_are_refused_and_counted() -> None:
    ctl = FollowerController(FollowerConfig(name="F1", others=("leader", "F2"), solver=SolverSettings(dt=DT),
                                            sigma_range=1.0, sigma_los=0.01))
    em = SensorEmulator(SensorModel(), seed=0, followers=2, dt=DT)
    caps = [em.measure_all(k * DT, _states(k * DT))[0] for k in range(6)]
    order = [0, 1, 3, 2, 4, 4, 5]  # capture 2 after 3, capture 4 twice
    for n, j in enumerate(order):
        meas = dataclasses.replace(caps[j], t=(n + 1) * DT, polar_t=caps[j].t, own=caps[j].own)
        ctl._track(meas)
        ctl._history.record(meas.t, float(meas.own[0]), float(meas.own[1]), np.zeros(2))
    assert ctl.stale_measurements == 2
    assert ctl._track_t == pytest.approx(5 * DT)


# --- closed loop --------------------------------------------------------------------------------------------------

def _fly(margins_: object, **sensors: object) -> tuple[float, float]:
    sc = load_scenario(ROOT / "config/scenarios/paper_noisy.yaml")
    sc = dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, **sensors))
    s = run_scenario(sc, "nmpcf-m", seed=1)
    ms = mission_metrics(sc, s.states, s.commands)
    terminal = max(e["terminal_range_error_m"] for m in ms for e in m["followers"].values())
    return terminal, min(m["team_min_distance_m"] for m in ms)


def test_closed_loop_with_late_slow_range_dependent_sensing_keeps_the_formation(margins) -> None:
    """The paper's missions on 1x noise with 0.3 s of latency (compensated), measurements at 5 Hz and a range noise
    growing beyond 100 m: every terminal error within a few metres, no two vehicles closer than R_c = 30 m."""
    terminal, closest = _fly(margins, latency_s=0.3, rate_hz=5.0, range_noise_ref=100.0)
    margins.below("terminal range error (m)", terminal, 6.0)
    margins.above("closest approach (m)", closest, 40.0)


# --- the keys -----------------------------------------------------------------------------------------------------

def _load_with(**sensors: object) -> object:
    data = copy.deepcopy(__import__("yaml").safe_load((ROOT / "config/scenarios/paper.yaml").read_text()))
    data["sensors"].update(sensors)
    return parse_scenario(data, "paper.yaml")


def test_the_keys_are_read_in_the_cores_units() -> None:
    sc = _load_with(latency_s=0.3, rate_hz=5, range_noise_ref_m=80.0, range_noise_exponent=1.5,
                    latency_compensation=False)
    m = sc.sensors  # type: ignore[attr-defined]
    assert (m.latency_s, m.rate_hz, m.range_noise_ref, m.range_noise_exponent, m.latency_compensation) == (
        0.3, 5.0, 80.0, 1.5, False)
    d = _load_with().sensors  # type: ignore[attr-defined]
    assert (d.latency_s, d.rate_hz, d.range_noise_ref, d.latency_compensation) == (0.0, None, None, True)


@pytest.mark.parametrize(("key", "value", "allowed"), [
    ("latency_s", -0.1, "a number in [0, 10] (s)"),
    ("latency_s", 11, "a number in [0, 10] (s)"),
    ("latency_s", "late", "a number in [0, 10] (s)"),
    ("rate_hz", 0, "a rate in (0, 1000] (Hz) or null"),
    ("rate_hz", 3, "a rate whose period 1/rate_hz is a whole number of sampling times (controller.dt_s = 0.1 s)"),
    ("rate_hz", 20, "a rate whose period 1/rate_hz is a whole number of sampling times"),
    ("range_noise_ref_m", 0, "a range in (0, 10000] (m) or null"),
    ("range_noise_exponent", 5, "a number in [0, 4]"),
    ("latency_compensation", "yes", "true or false"),
])
def test_a_bad_key_is_one_line_naming_key_value_and_what_is_allowed(key: str, value: object, allowed: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        _load_with(**{key: value})
    text = str(exc.value)
    assert "\n" not in text
    shown = float(value) if "period" in allowed else value  # (checked against dt once read: as a number)
    assert f"key 'sensors.{key}' = {shown!r}: must be " in text
    assert allowed in text


def test_a_follower_nodes_inbox_makes_a_step_without_polar_from_its_nav_alone() -> None:
    """5 Hz, 0.1 s late: polar is delivered at steps 1, 3, 5, ...; steps 0, 2, 4 are complete on their nav."""
    sch = SensorSchedule(SensorModel(rate_hz=5.0, latency_s=0.1), DT)
    inbox = SensorInbox(2, 1.0, lambda k: sch.delivered(k) is not None)
    for k in range(4):
        inbox.offer_nav(k, np.array([30.0, 0.0]))
    assert [inbox.complete(k) for k in range(4)] == [True, False, True, False]
    inbox.offer_polar(1, np.zeros((2, 4)), np.ones(2, dtype=bool), True)
    assert inbox.complete(1)
    own, polar, valid, _ = inbox.take(2)  # none expected: NaN rows, not valid
    assert np.isnan(polar).all() and not valid.any()
    assert inbox.dropout(3, 10.0, lambda k: None) is None  # (grace not started: wait)


@pytest.mark.parametrize(("period", "lost_after"), [(0.0, 1.1), (0.5, 1.6)])
def test_a_vehicle_is_lost_after_three_capture_periods_of_a_slow_sensor(period: float, lost_after: float) -> None:
    """Measured at t = 0 only, then nothing arrives: lost after lost_timeout = 1 s at the control rate, after
    3 x 0.5 s at 2 Hz (two dropped captures in a row must not restart a track)."""
    ctl = FollowerController(FollowerConfig(name="F1", others=("leader", "F2"), solver=SolverSettings(dt=DT),
                                            sigma_range=1.0, sigma_los=0.01, sensor_period=period))
    em = SensorEmulator(SensorModel(), seed=0, followers=2, dt=DT)
    first = em.measure_all(0.0, _states(0.0))[0]
    ctl._track(first)
    gone = None
    for k in range(1, 25):
        t = k * DT
        ctl._history.record((k - 1) * DT, 30.0, 0.0, np.zeros(2))
        blank = dataclasses.replace(first, t=t, polar=np.full((2, 4), np.nan), valid=np.zeros(2, dtype=bool),
                                    fresh=False)
        _, _, lost, _, _ = ctl._track(blank)
        if lost[0] and gone is None:
            gone = t
    assert gone == pytest.approx(lost_after)
