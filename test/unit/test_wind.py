"""Wind and turbulence (``wind:``, core.truth.wind): the key, the Dryden gusts' statistics and seeding, the steady
wind on the point mass and in JSBSim's FDM."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.scenario.parse import parse_scenario
from nmpc_formation.core.scenario.yaml_io import read_yaml
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.truth import make_truth
from nmpc_formation.core.truth.point_mass import WindPointMassTruth
from nmpc_formation.core.truth.wind import FT, KT, DrydenGusts, intensity, vehicle_seed

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "config" / "scenarios" / "paper.yaml"


def _parse_with(wind: object) -> WindModel | None:
    data = copy.deepcopy(read_yaml(PAPER))
    data["wind"] = wind
    return parse_scenario(data, "w.yaml").wind


def test_the_key_reads_north_east_and_the_level_and_absent_is_still_air() -> None:
    assert load_scenario(PAPER).wind is None
    assert _parse_with({"north_mps": -5, "turbulence": "light"}) == WindModel(north=-5.0, east=0.0,
                                                                              turbulence="light")
    assert _parse_with({}) == WindModel()
    assert _parse_with(None) is None  # wind: null, as absent (a campaign's calm variant)


@pytest.mark.parametrize(("wind", "words"), [
    ({"north_mps": 51}, "key 'wind.north_mps' = 51: must be a number in [-50, 50]"),
    ({"east_mps": "fast"}, "key 'wind.east_mps' = 'fast': must be a number in [-50, 50]"),
    ({"turbulence": "strong"}, "key 'wind.turbulence' = 'strong': must be 'none', 'light', 'moderate' or 'severe'"),
    ({"gusts": 1}, "unknown key 'wind.gusts' (allowed here: north_mps, east_mps, turbulence)"),
    (5, "key 'wind' = 5: must be a mapping of keys"),
])
def test_a_bad_wind_is_one_line_naming_key_value_and_what_is_allowed(wind: object, words: str) -> None:
    with pytest.raises(ScenarioError) as err:
        _parse_with(wind)
    assert words in str(err.value)
    assert "\n" not in str(err.value)


def test_intensities_are_mil_f_8785c_low_altitude_ones() -> None:
    """Below 1000 ft: sigma_w = 0.1 W20, sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4, L_u = h / (...)^1.2, L_w = h;
    W20 = 15, 30, 45 kt; above 2000 ft the exceedance table (moderate, row 4, 3750 ft: 10.6 ft/s), L = 1750 ft."""
    h = 300.0 / FT
    s = 0.177 + 0.000823 * h
    for level, kt in (("light", 15.0), ("moderate", 30.0), ("severe", 45.0)):
        got = intensity(level, 300.0)
        sig_w = 0.1 * kt * KT
        assert got.sigma_w == pytest.approx(sig_w, rel=1e-12)
        assert got.sigma_u == pytest.approx(sig_w / s**0.4, rel=1e-12)
        assert got.length_u == pytest.approx(h / s**1.2 * FT, rel=1e-12)
        assert got.length_w == pytest.approx(300.0, rel=1e-12)
    high = intensity("moderate", 3750.0 * FT)
    assert high.sigma_u == pytest.approx(10.6 * FT, rel=1e-12)
    assert high.length_u == pytest.approx(1750.0 * FT, rel=1e-12)
    assert intensity("none", 300.0).sigma_u == 0.0


def _sample(seed: int, steps: int, n: int = 4, v_a: float = 30.0, dt: float = 0.1) -> np.ndarray:
    g = DrydenGusts(WindModel(turbulence="moderate"), 300.0, n, seed)
    out = np.empty((steps, n, 2))
    speeds = np.full(n, v_a)
    for k in range(steps):
        g.step(dt, speeds)
        out[k] = g.uv
    return out


def test_dryden_gusts_have_the_milspec_sigma_and_correlation_length_over_a_long_sample() -> None:
    """u: sigma_u and correlation time L_u / V_a (the autocorrelation at that lag is 1/e); v: sigma_v and L_u / (2
    V_a). 4 vehicles x 40000 steps of 0.1 s: 16000 s, about 1600 correlation times of u per vehicle."""
    dt, v_a = 0.1, 30.0
    x = _sample(3, 40_000, dt=dt, v_a=v_a)[2000:]  # past the start from 0
    lv = intensity("moderate", 300.0)
    for j, (sigma, tau) in enumerate(((lv.sigma_u, lv.length_u / v_a), (lv.sigma_v, 0.5 * lv.length_v / v_a))):
        series = x[:, :, j]
        assert np.std(series) == pytest.approx(sigma, rel=0.06)
        lag = int(round(tau / dt))
        rho = np.mean([np.corrcoef(series[:-lag, i], series[lag:, i])[0, 1] for i in range(series.shape[1])])
        assert rho == pytest.approx(math.exp(-1.0), abs=0.05)
        # the correlation time from the lag-1 autocorrelation: a = exp(-dt / tau)
        a = np.mean([np.corrcoef(series[:-1, i], series[1:, i])[0, 1] for i in range(series.shape[1])])
        assert -dt / math.log(a) == pytest.approx(tau, rel=0.15)


def test_equal_seeds_give_equal_gusts_and_different_seeds_or_vehicles_different_ones() -> None:
    a, b, c = _sample(7, 300, n=2), _sample(7, 300, n=2), _sample(8, 300, n=2)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a - c)) > 0.5
    assert np.max(np.abs(a[:, 0] - a[:, 1])) > 0.5  # each vehicle its own gusts
    assert len({vehicle_seed(s, i) for s in range(20) for i in range(8)}) == 160


def test_a_vehicle_commanded_nothing_drifts_with_the_steady_wind() -> None:
    """Airspeed 30 m/s east, wind 3 m/s north and 4 m/s west: after t the ground track is displaced by wind * t,
    the ground velocity is air + wind, the vehicle's own measurement stays airspeed and heading."""
    wind = WindModel(north=3.0, east=-4.0)
    truth = WindPointMassTruth(np.array([[0.0, 0.0, 30.0, 0.0], [10.0, 50.0, 25.0, 0.5 * math.pi]]), 0.1, wind,
                               300.0, 0)
    for _ in range(100):
        truth.step(np.zeros((2, 2)))
    t = truth.t
    assert t == pytest.approx(10.0)
    np.testing.assert_allclose(truth.states[:, :2], [[30.0 * t - 4.0 * t, 3.0 * t], [10.0 - 4.0 * t, 50.0 + 28.0 * t]],
                               atol=1e-9)
    np.testing.assert_allclose(truth.states[:, 2], [math.hypot(26.0, 3.0), math.hypot(4.0, 28.0)], atol=1e-12)
    np.testing.assert_allclose(truth.states[:, 3], [math.atan2(3.0, 26.0), math.atan2(28.0, -4.0)], atol=1e-12)
    np.testing.assert_allclose(truth.own(), [[30.0, 0.0], [25.0, 0.5 * math.pi]], atol=1e-12)


def test_in_a_steady_wind_the_formation_flies_as_in_still_air_relative_to_it() -> None:
    """The followers measure airspeed and heading, the others' positions relative to their own: in a uniform
    steady wind the whole closed loop is the still-air one in the moving air, so the terminal range and slot errors
    (the slot about the leader's heading) are the calm ones (to rounding), while every vehicle is carried 5 m/s x
    150 s = 750 m south."""
    sc = load_scenario(PAPER)
    windy_sc = dataclasses.replace(sc, wind=WindModel(north=-5.0))
    calm = run_scenario(sc, "nmpcf-m")
    windy = run_scenario(windy_sc, "nmpcf-m")
    for a, b in zip(mission_metrics(sc, calm.states, calm.commands),
                    mission_metrics(windy_sc, windy.states, windy.commands)):
        for f in a["followers"]:
            for key in ("terminal_range_error_m", "terminal_slot_error_m"):  # the slot about the heading
                assert b["followers"][f][key] == pytest.approx(a["followers"][f][key], abs=1e-6)
    drift = windy.states[-1, :, :2] - calm.states[-1, :, :2]
    np.testing.assert_allclose(drift, np.tile([0.0, -5.0 * sc.duration], (drift.shape[0], 1)), atol=1e-4)


def test_the_point_mass_turbulence_follows_the_flight_seed() -> None:
    sc = dataclasses.replace(load_scenario(PAPER), wind=WindModel(turbulence="light"))
    tracks = []
    for seed in (4, 4, 5):
        truth = make_truth(sc, seed=seed)
        for _ in range(50):
            truth.step(np.zeros((3, 2)))
        tracks.append(truth.states.copy())
    assert np.array_equal(tracks[0], tracks[1])
    assert np.max(np.abs(tracks[0][:, :2] - tracks[2][:, :2])) > 0.1


jsbsim = pytest.importorskip("jsbsim")


def _cubs(wind: WindModel, seed: int, steps: int) -> tuple[np.ndarray, object]:
    from nmpc_formation.core.scenario.aircraft import find_aircraft
    from nmpc_formation.core.truth.jsbsim_truth import JsbsimTruth

    aircraft = find_aircraft("J3Cub", None)
    assert aircraft is not None
    truth = JsbsimTruth(("L", "F1"), aircraft, np.array([[0.0, 0.0, 30.0, 0.0], [0.0, -60.0, 30.0, 0.3]]), 300.0,
                        0.1, wind=wind, seed=seed)
    for _ in range(steps):
        truth.step(np.zeros((2, 2)))
    return truth.states.copy(), truth


def test_jsbsim_steady_wind_reaches_the_fdm_ground_speed_is_airspeed_plus_wind() -> None:
    """J3Cubs trimmed at 30 m/s airspeed in a wind of 3 m/s north, 4 m/s west, flying straight for 10 s: the
    ground velocity is the air velocity (airspeed along the heading) plus the wind, and they drift with it."""
    wind = WindModel(north=3.0, east=-4.0)
    states0, _ = _cubs(wind, 0, 0)
    states, truth = _cubs(wind, 0, 100)
    own = truth.own()  # type: ignore[attr-defined]
    for i, heading in enumerate((0.0, 0.3)):
        v_ground = states[i, 2] * np.array([math.cos(states[i, 3]), math.sin(states[i, 3])])
        v_air = own[i, 0] * np.array([math.cos(own[i, 1]), math.sin(own[i, 1])])
        np.testing.assert_allclose(v_ground, v_air + [-4.0, 3.0], atol=0.02)
        assert own[i, 0] == pytest.approx(30.0, abs=0.3)
        assert own[i, 1] == pytest.approx(heading, abs=0.01)
        air_track = states0[i, :2] + 10.0 * 30.0 * np.array([math.cos(heading), math.sin(heading)])
        np.testing.assert_allclose(states[i, :2] - air_track, [-40.0, 30.0], atol=3.0)


def test_jsbsim_turbulence_is_seeded_equal_seeds_equal_flights_different_seeds_different_gusts() -> None:
    wind = WindModel(turbulence="moderate")
    a, ta = _cubs(wind, 11, 50)
    b, _ = _cubs(wind, 11, 50)
    c, _ = _cubs(wind, 12, 50)
    calm, _ = _cubs(WindModel(), 11, 50)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a[:, :2] - c[:, :2])) > 0.2
    assert np.max(np.abs(a[:, :2] - calm[:, :2])) > 0.2
    air = [fdm.air_velocity()[::-1] for fdm in ta.fdms]  # type: ignore[attr-defined]  # (east, north)
    gusts = [a[i, 2] * np.array([math.cos(a[i, 3]), math.sin(a[i, 3])]) - air[i] for i in range(2)]
    assert max(np.hypot(*g) for g in gusts) > 0.1  # the wind each aircraft is in, over the ground minus the air
    assert np.hypot(*(gusts[0] - gusts[1])) > 0.1  # each its own gusts
    assert ta.summary()["wind"]["turbulence"] == "moderate"  # type: ignore[attr-defined, index]
