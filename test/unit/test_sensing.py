"""Sensing as a sensor does it (issue 9, item 4): the emulator's LOS is an angle in (-pi, pi], a vehicle
beyond the sensor's range is not measured, and a follower refuses one implausible row, not the message."""

from __future__ import annotations

from support.paths import ROOT

import copy
import math
import re

import numpy as np
import pytest

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.measurement_check import REASONS, check_polar, describe_row, wrap_angle
from nmpc_formation.core.scenario import SensorModel, load_scenario, parse_scenario
from nmpc_formation.core.world import SensorEmulator

PI = math.pi


# --- wrapping -------------------------------------------------------------------------------------------

def test_wrap_angle_maps_into_minus_pi_pi_and_keeps_inside_values_bit_for_bit() -> None:
    inside = np.array([0.0, 1.0, -1.0, PI, -PI, 3.14159, -3.14159, np.nextafter(PI, 0.0)])
    np.testing.assert_array_equal(wrap_angle(inside), inside)
    outside = np.array([3.15657, -3.16085, 2 * PI, -2 * PI, 3 * PI, 7.0, -7.0, 1e3, np.nextafter(PI, 4.0)])
    w = wrap_angle(outside)
    assert np.all(w > -PI) and np.all(w <= PI)
    np.testing.assert_allclose(np.cos(w), np.cos(outside), atol=1e-9)
    np.testing.assert_allclose(np.sin(w), np.sin(outside), atol=1e-9)
    assert w[0] == pytest.approx(3.15657 - 2 * PI, abs=1e-12)
    assert w[1] == pytest.approx(-3.16085 + 2 * PI, abs=1e-12)
    assert w[2] == pytest.approx(0.0, abs=1e-12) and w[4] == pytest.approx(PI, abs=1e-12)


def _behind(n: int = 2) -> np.ndarray:
    """Follower 1 flies at the origin heading +x; the leader and follower 2 are right behind it (LOS = pi)."""
    st = np.zeros((n + 1, 4))
    st[:, 2] = 30.0
    st[0, :2] = (-100.0, 0.0)
    st[1, :2] = (0.0, 0.0)
    if n >= 2:
        st[2, :2] = (-300.0, 1e-9)
    return st


def test_noisy_los_is_wrapped_into_minus_pi_pi() -> None:
    """The true LOS is pi: with 0.5 deg noise about half the draws would land beyond pi unwrapped."""
    em = SensorEmulator(SensorModel(range_noise=1.0, los_noise=math.radians(0.5)), seed=0)
    lam = np.concatenate([em.measure_all(0.1 * k, _behind())[0].polar[:, 1] for k in range(200)])
    assert np.all(lam > -PI) and np.all(lam <= PI)
    near_minus = (lam < 0).mean()
    assert 0.3 < near_minus < 0.7  # the ones that crossed pi come back as ~ -pi, not as 3.15
    err = np.angle(np.exp(1j * (lam - PI)))
    assert np.abs(err).max() < math.radians(3.0)


def test_noise_draws_are_as_before_for_every_row_every_step() -> None:
    """Seeds give the same noise as before the sensor range: M range, M LOS, M dropout draws per follower,
    also for rows that end up not measured; an in-range LOS is the old float bit for bit."""
    model = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, max_range=250.0)
    em = SensorEmulator(model, seed=7)
    rng = np.random.default_rng(7)
    from nmpc_formation.core.dynamics import relative_polar
    states = _behind()
    states[0, :2] = (100.0, 20.0)  # leader ahead: LOS far from pi
    for k in range(5):
        out = em.measure_all(0.1 * k, states)
        for f, meas in zip((1, 2), out):
            others = [j for j in range(3) if j != f]
            truth = relative_polar(states[f], states[others])
            nr, nl, drop = rng.standard_normal(2), rng.standard_normal(2), rng.random(2)
            rho = truth[:, 0] + model.range_noise * nr
            lam = truth[:, 1] + model.los_noise * nl
            want_valid = (drop >= model.dropout) & (rho <= model.max_range)
            np.testing.assert_array_equal(meas.valid, want_valid)
            np.testing.assert_array_equal(meas.polar[want_valid, 0], rho[want_valid])
            np.testing.assert_array_equal(meas.polar[want_valid, 1], lam[want_valid])
            assert np.isnan(meas.polar[~want_valid]).all()
        assert not out[0].valid[1] and not out[1].valid[1]  # F1 <-> F2 are 300 m apart: beyond 250 m


def test_measuring_the_followers_in_any_order_gives_the_same_numbers_as_measure_all() -> None:
    """The emulator node writes a follower's sensors as soon as it is measured, in the launcher's order: the noise of
    every follower is drawn first, in the fixed order, so the numbers are measure_all's bit for bit, step after step."""
    model = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, follower_range=100.0)
    states = np.array([[0.0, 0.0, 30.0, 0.1], [-50.0, 40.0, 31.0, 0.0], [-90.0, -60.0, 29.0, 0.2],
                       [-200.0, 10.0, 30.0, -0.1], [-280.0, 5.0, 30.0, 0.0]])
    whole, each = SensorEmulator(model, seed=3), SensorEmulator(model, seed=3)
    for k, order in enumerate(([2, 0, 3, 1], [0, 1, 2, 3], [3, 2, 1, 0])):
        want = whole.measure_all(0.1 * k, states)
        got = list(each.measure_each(0.1 * k, states, order))
        assert [i for i, _ in got] == order
        for i, meas in got:
            np.testing.assert_array_equal(meas.polar, want[i].polar)
            np.testing.assert_array_equal(meas.valid, want[i].valid)
            np.testing.assert_array_equal(meas.own, want[i].own)
        states = states + 1.0
    assert not want[3].valid[1:3].any()  # the last follower does not see F1 and F2, 230+ m away


@pytest.mark.parametrize("order", [[0, 1, 2], [0, 1, 1, 2], [0, 1, 2, 4], []])
def test_an_order_that_is_not_every_follower_once_is_refused_before_any_draw(order: list[int]) -> None:
    em = SensorEmulator(SensorModel(range_noise=1.0), seed=0)
    states = np.array([[0.0, 0.0, 30.0, 0.0], [-50.0, 40.0, 30.0, 0.0], [-90.0, -60.0, 30.0, 0.0],
                       [-150.0, 0.0, 30.0, 0.0], [-200.0, 0.0, 30.0, 0.0]])
    with pytest.raises(ValueError, match=r"measurement order .*: must be every follower index 0\.\.3 once"):
        em.measure_each(0.0, states, order)
    fresh = SensorEmulator(SensorModel(range_noise=1.0), seed=0)
    np.testing.assert_array_equal(em.measure_all(0.0, states)[0].polar,  # no draw was taken by the refused call
                                  fresh.measure_all(0.0, states)[0].polar)


def test_a_vehicle_beyond_the_sensor_range_is_not_measured_the_others_are() -> None:
    st = _behind()
    st[2, :2] = (0.0, 12000.0)  # follower 2 is 12 km away from follower 1
    em = SensorEmulator(SensorModel(), seed=0)  # default range 10 km
    f1, f2 = em.measure_all(0.0, st)
    assert f1.valid.tolist() == [True, False] and np.isnan(f1.polar[1]).all()
    assert f1.polar[0, 0] == pytest.approx(100.0)
    assert f2.valid.tolist() == [False, False]  # the leader is 12 km from follower 2 as well
    em = SensorEmulator(SensorModel(max_range=20000.0), seed=0)
    assert em.measure_all(0.0, st)[0].valid.all()


def test_a_follower_sees_other_followers_within_follower_range_and_the_leader_to_max_range() -> None:
    st = np.array([[0.0, 0.0, 30.0, 0.0],  # leader
                   [-400.0, 0.0, 30.0, 0.0],  # F1: 400 m behind the leader
                   [-400.0, 150.0, 30.0, 0.0],  # F2: 150 m abeam of F1
                   [-400.0, -90.0, 30.0, 0.0]])  # F3: 90 m abeam of F1, 240 m from F2
    em = SensorEmulator(SensorModel(follower_range=100.0), seed=0)
    f1, f2, f3 = em.measure_all(0.0, st)
    assert f1.valid.tolist() == [True, False, True]  # leader 400 m: seen; F2 150 m: not; F3 90 m: seen
    assert f2.valid.tolist() == [True, False, False] and f3.valid.tolist() == [True, True, False]
    assert np.isnan(f1.polar[1]).all() and f1.polar[2, 0] == pytest.approx(90.0)
    # the draws are the same whatever is seen: a larger range changes visibility only
    g1 = SensorEmulator(SensorModel(follower_range=500.0), seed=0).measure_all(0.0, st)[0]
    assert g1.valid.all() and g1.polar[2, 0] == f1.polar[2, 0]


def test_a_vehicle_outside_the_field_of_view_is_not_measured() -> None:
    st = np.array([[0.0, 0.0, 30.0, 0.0], [-100.0, 0.0, 30.0, 0.0], [-200.0, 10.0, 30.0, 0.0]])
    f1, f2 = SensorEmulator(SensorModel(fov=math.radians(120.0)), seed=0).measure_all(0.0, st)
    assert f1.valid.tolist() == [True, False]  # F2 behind F1: outside +-60 deg about its heading
    assert f2.valid.tolist() == [True, True]  # F2 looks forward at both
    assert SensorEmulator(SensorModel(), seed=0).measure_all(0.0, st)[0].valid.all()  # default: all round


# --- the scenario key -----------------------------------------------------------------------------------

def _raw(paper_path: str = "config/scenarios/paper.yaml") -> dict:
    import yaml
    root = ROOT
    return yaml.safe_load((root / paper_path).read_text(encoding="utf-8"))


def test_sensor_range_key_default_and_value() -> None:
    assert parse_scenario(_raw()).sensors.max_range == 10000.0
    d = _raw()
    d["sensors"] = {**(d.get("sensors") or {}), "max_range_m": 2500}
    assert parse_scenario(d).sensors.max_range == 2500.0


@pytest.mark.parametrize("value", [0, -1.0, ".inf", "far", True, None])
def test_sensor_range_key_refused_naming_key_value_and_allowed(value: object) -> None:
    d = copy.deepcopy(_raw())
    d["sensors"] = {**(d.get("sensors") or {}), "max_range_m": math.inf if value == ".inf" else value}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(d, "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    assert "key 'sensors.max_range_m'" in msg and "must be a number in (0, 10000] (m)" in msg


def test_follower_range_and_field_of_view_keys() -> None:
    sc = parse_scenario(_raw())
    assert sc.sensors.follower_range == math.inf and sc.sensors.fov == pytest.approx(2 * math.pi)
    d = _raw()
    d["sensors"] = {**(d.get("sensors") or {}), "follower_range_m": 200, "fov_deg": 270}
    got = parse_scenario(d).sensors
    assert got.follower_range == 200.0 and got.fov == pytest.approx(math.radians(270.0))
    for key, bad, allowed in (("follower_range_m", 0, "(0, 10000] (m)"), ("fov_deg", 400, "(0, 360] (deg)")):
        d = _raw()
        d["sensors"] = {key: bad}
        with pytest.raises(ScenarioError, match=rf"key 'sensors\.{key}'.*must be a number in {re.escape(allowed)}"):
            parse_scenario(d, "x.yaml")


def test_paper_noisy_keeps_the_default_range() -> None:
    sc = load_scenario(ROOT / "config" / "scenarios" / "paper_noisy.yaml")
    assert sc.sensors.max_range == 10000.0


# --- the per-row check ----------------------------------------------------------------------------------

def _rows() -> np.ndarray:
    return np.array([[100.0, 0.5, -1.0, 0.01],
                     [300.0, -3.0, 0.5, 0.001],
                     [np.nan, np.nan, np.nan, np.nan],  # a dropout
                     [50.0, PI, np.nan, np.nan]])  # rates not measured; LOS exactly pi is inside


def test_plausible_rows_are_used_and_a_dropout_is_not_measured() -> None:
    c = check_polar(_rows(), max_range=10000.0)
    assert c.valid.tolist() == [True, True, False, True]
    assert c.reasons == ("", "", "", "")
    assert c.refused == []


@pytest.mark.parametrize(("row", "reason"), [
    ([100.0, 3.15657, 0.0, 0.0], "los_beyond_pi"),
    ([100.0, -3.2, 0.0, 0.0], "los_beyond_pi"),
    ([10000.5, 0.1, 0.0, 0.0], "range_beyond_max"),
    ([0.0, 0.1, 0.0, 0.0], "range_not_positive"),
    ([-5.0, 0.1, 0.0, 0.0], "range_not_positive"),
    ([np.inf, 0.1, 0.0, 0.0], "not_finite"),
    ([100.0, -np.inf, 0.0, 0.0], "not_finite"),
    ([100.0, np.nan, 0.0, 0.0], "half_measured"),
    ([np.nan, 0.1, 0.0, 0.0], "half_measured"),
    ([100.0, 0.1, np.inf, 0.0], "rate_not_finite"),
    ([-5.0, 7.0, 0.0, 0.0], "range_not_positive"),  # the first rule broken names it
])
def test_one_implausible_row_is_refused_alone(row: list[float], reason: str) -> None:
    p = _rows()
    p[1] = row
    c = check_polar(p, max_range=10000.0)
    assert c.valid.tolist() == [True, False, False, True]
    assert c.reasons == ("", reason, "", "")
    assert c.refused == [1]
    assert reason in REASONS
    text = describe_row(p, 1, reason, "F2", 10000.0)
    assert text.startswith("F2") and "\n" not in text


def test_every_row_can_be_refused_and_the_range_limit_is_inclusive() -> None:
    p = np.array([[10000.0, 0.0, 0.0, 0.0], [20000.0, 0.0, 0.0, 0.0], [5.0, 4.0, 0.0, 0.0]])
    c = check_polar(p, max_range=10000.0)
    assert c.valid.tolist() == [True, False, False]
    assert c.reasons == ("", "range_beyond_max", "los_beyond_pi")
    assert check_polar(p).valid.tolist() == [True, True, False]  # no range limit by default
    assert describe_row(p, 1, "range_beyond_max", "leader", 10000.0) == \
        "leader/range = 20000 m: beyond max_range_m = 10000"
    assert describe_row(p, 2, "los_beyond_pi", "F2") == "F2/los = 4 rad: beyond pi"


def test_a_polar_array_of_the_wrong_shape_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match=r"shape \(3,\): must be \(M, 4\)"):
        check_polar(np.zeros(3))


def test_seen_at_start_is_what_the_sensor_sees_of_the_initial_states() -> None:
    from nmpc_formation.core.world import seen_at_start

    paper = load_scenario(ROOT / "config" / "scenarios" / "paper.yaml")
    assert seen_at_start(paper) == {"F1": ("leader", "F2"), "F2": ("leader", "F1")}
    v16 = load_scenario(ROOT / "config" / "scenarios" / "sixteen_followers.yaml")  # follower range 150 m
    seen = seen_at_start(v16)
    assert all(s[0] == "leader" for s in seen.values())  # the reference, 420+ m away for the last ones
    # F1 (first on the right arm): F2 across (99 m), F3 and F5 behind it on its arm (70, 140 m); F4 is 158 m away
    assert seen["F1"] == ("leader", "F2", "F3", "F5")
    assert seen["F16"] == ("leader", "F12", "F14") and max(len(v) for v in seen.values()) == 5  # not 16
