"""The inner loop on its own: signs, saturations and anti-windup on made-up states; then its step responses on the
J3Cub (JSBSim), against stated settling times and tolerances with a wide margin (measured values in each docstring;
a closed loop amplifies the last bit of a float, so nothing here is bit-exact across machines)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core.scenario.aircraft import AircraftFiles, find_aircraft
from nmpc_formation.core.truth.autopilot import AirframeState, Autopilot, AutopilotGains, G, Surfaces, bank_for
from nmpc_formation.core.truth.step_response import StepResponse, fly_step, settling_time

TRIM = Surfaces(aileron=0.01, elevator=0.16, throttle=0.57, rudder=0.0)
LEVEL = AirframeState(phi=0.0, theta=0.0, p=0.0, q=0.0, r=0.0, beta=0.0, speed=30.0, altitude=300.0, climb_rate=0.0)


TRADE = AutopilotGains(energy_band_m=40.0)
"""The energy trade as paper_jsbsim_energy.yaml sets it: 40 m of height."""


def _autopilot(gains: AutopilotGains | None = None) -> Autopilot:
    return Autopilot(TRIM, theta_trim=0.0, altitude_m=300.0, speed_mps=30.0, gains=gains)


def test_a_left_turn_banks_left_and_the_bank_is_clipped() -> None:
    assert bank_for(0.5 * G, math.radians(50.0)) == pytest.approx(-math.atan(0.5))
    assert bank_for(-0.5 * G, math.radians(50.0)) == pytest.approx(math.atan(0.5))
    assert bank_for(2.0 * G, math.radians(50.0)) == pytest.approx(-math.radians(50.0))


def test_in_level_flight_at_the_reference_the_trim_is_flown() -> None:
    out = _autopilot().step(0.0, 0.0, LEVEL, 1.0 / 120.0)
    assert out == pytest.approx(TRIM)


def test_each_axis_pushes_the_right_way() -> None:
    dt = 1.0 / 120.0
    left = _autopilot().step(0.0, 0.5 * G, LEVEL, dt)
    assert left.aileron < TRIM.aileron  # roll left (JSBSim: + rolls right)
    low = _autopilot().step(0.0, 0.0, LEVEL._replace(altitude=290.0), dt)
    assert low.elevator < TRIM.elevator  # nose up (+ pitches down)
    faster = _autopilot().step(0.3, 0.0, LEVEL, dt)
    assert faster.throttle > TRIM.throttle
    slipping = _autopilot().step(0.0, 0.0, LEVEL._replace(beta=math.radians(3.0)), dt)
    assert slipping.rudder < TRIM.rudder  # wind from the right: yaw right (+ yaws left)


def test_saturated_outputs_stop_their_integrators_and_the_speed_reference_stays_near_the_speed() -> None:
    ap = _autopilot()
    dt = 1.0 / 120.0
    slow = LEVEL._replace(speed=24.0, altitude=200.0)  # far below the reference speed and altitude
    for _ in range(120 * 60):
        out = ap.step(5.0, 2.0 * G, slow, dt)  # asks for more than any output can give, for a minute
    assert out.throttle == 1.0 and out.aileron == -1.0
    g = ap.gains
    assert abs(ap.i_v) * g.ki_v < 0.5 and abs(ap.i_phi) * g.ki_phi < 1.0  # frozen at the limit, not a minute's worth
    assert ap.speed_ref == pytest.approx(slow.speed + g.speed_lead_mps)
    assert ap.i_h == 0.0  # the pitch command sat at theta_max from the first step: the altitude integrator never ran


def test_the_energy_trade_changes_nothing_while_the_throttle_suffices() -> None:
    """a_T inside the throttle's range at the held altitude: every output equal to the autopilot's without it."""
    dt = 1.0 / 120.0
    plain, trading = _autopilot(), _autopilot(TRADE)
    for k in range(600):
        s = LEVEL._replace(speed=30.0 + 0.01 * k, altitude=300.0 + math.sin(k / 50.0), climb_rate=math.cos(k / 50.0))
        a_t = 0.45 * math.sin(k / 30.0)  # inside [-0.5, +0.7]
        assert plain.step(a_t, 0.2 * G, s, dt) == trading.step(a_t, 0.2 * G, s, dt)
    assert trading.altitude_ref == 300.0 and trading.climb_ref == 0.0


def test_more_a_t_than_full_throttle_dives_for_the_rest_and_stops_at_the_band() -> None:
    dt = 1.0 / 120.0
    ap, g = _autopilot(TRADE), TRADE
    out = ap.step(1.2, 0.0, LEVEL, dt)
    assert ap.climb_ref == pytest.approx(-(1.2 - g.a_t_throttle_max) * 30.0 / G)  # h_dot = -(a_T - a_max) V / g
    assert ap.altitude_ref == pytest.approx(300.0 + ap.climb_ref * dt)
    assert out.elevator > _autopilot().step(1.2, 0.0, LEVEL, dt).elevator  # nose down (+ pitches down)
    for _ in range(120 * 60):
        ap.step(1.2, 0.0, LEVEL, dt)
    assert ap.altitude_ref == 300.0 - g.energy_band_m and ap.climb_ref == 0.0
    fast = _autopilot(TRADE)
    fast.step(1.2, 0.0, LEVEL._replace(speed=g.speed_max_mps), dt)  # at the speed ceiling: no dive
    assert fast.altitude_ref == 300.0


def test_more_braking_than_idle_climbs_for_the_rest_but_not_near_the_stall() -> None:
    dt = 1.0 / 120.0
    ap, g = _autopilot(TRADE), TRADE
    ap.step(-1.0, 0.0, LEVEL, dt)
    assert ap.climb_ref == pytest.approx((1.0 + g.a_t_throttle_min) * 30.0 / G)
    slow = _autopilot(TRADE)
    slow.step(-1.0, 0.0, LEVEL._replace(speed=g.speed_protect_mps), dt)
    assert slow.altitude_ref == 300.0 and slow.climb_ref == 0.0


def test_the_height_is_paid_back_with_what_the_throttle_has_left() -> None:
    dt = 1.0 / 120.0
    g = TRADE
    for a_t, climb in ((0.0, 20.0 / g.energy_return_s), (0.6, (g.a_t_throttle_max - 0.6) * 30.0 / G)):
        ap = _autopilot(TRADE)
        ap.altitude_ref = 280.0  # 20 m borrowed
        out = ap.step(a_t, 0.0, LEVEL, dt)
        assert ap.climb_ref == pytest.approx(climb), a_t
        if a_t == 0.0:  # the throttle pays for the climb: asked for a_T + g h_dot / V
            assert out.throttle > _autopilot().step(0.0, 0.0, LEVEL._replace(altitude=280.0), dt).throttle


# ---------------------------------------------------------------- step responses on the J3Cub (JSBSim)

@pytest.fixture(scope="module")
def cub() -> AircraftFiles:
    aircraft = find_aircraft("J3Cub")
    assert aircraft is not None, "the jsbsim wheel ships the J3Cub"
    return aircraft


def _after(r: StepResponse, t0: float, t1: float, y: np.ndarray) -> np.ndarray:
    keep = (r.t >= r.t_step + t0) & (r.t <= r.t_step + t1) & np.isfinite(y)
    return y[keep]


def test_the_cub_trims_near_30_mps_and_holds_altitude_for_20_s_of_zero_command(cub: AircraftFiles) -> None:
    """Measured: throttle 0.574, altitude and speed constant to 1 mm and 1 mm/s over 20 s."""
    r = fly_step(cub, 0.0, 0.0, duration_s=20.0, t_step=0.0)
    assert 0.3 < r.trim_throttle < 0.9
    assert np.abs(r.speed - 30.0).max() < 0.5
    assert np.abs(r.altitude - 300.0).max() < 3.0
    assert np.abs(r.phi).max() < math.radians(1.0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_half_g_turn_is_flown_within_10_percent_after_4_s(cub: AircraftFiles, sign: float) -> None:
    """a_N step of 0.5 g: measured within 10 % after 2.2 s (left) / 2.5 s (right), overshoot 11-13 %, steady within
    0.3 %, altitude loss 1.3-1.5 m."""
    a_n = sign * 0.5 * G
    r = fly_step(cub, 0.0, a_n, duration_s=20.0)
    assert settling_time(r.t, r.a_n, a_n, 0.10 * abs(a_n), r.t_step) < 4.0
    steady = _after(r, 10.0, 17.5, r.a_n)
    assert np.abs(steady - a_n).max() < 0.03 * abs(a_n)
    assert np.nanmax(sign * r.a_n) < 1.25 * abs(a_n)
    assert np.abs(r.altitude - 300.0).max() < 5.0


def test_a_speed_step_of_0_3_mps2_is_flown_within_0_1_after_3_s(cub: AircraftFiles) -> None:
    """a_T step of +0.3 m/s^2: measured within 0.1 m/s^2 after 0.8 s, mean 0.30 over the last 10 s, throttle 0.78."""
    r = fly_step(cub, 0.3, 0.0, duration_s=20.0)
    assert settling_time(r.t, r.a_t, 0.3, 0.1, r.t_step) < 3.0
    assert abs(float(np.mean(_after(r, 8.0, 17.5, r.a_t))) - 0.3) < 0.05
    assert np.abs(r.altitude - 300.0).max() < 5.0


def test_a_30_deg_bank_loses_less_than_5_m(cub: AircraftFiles) -> None:
    """a_N = g tan(30 deg): measured altitude loss 1.6 m, bank settles on 30 deg."""
    r = fly_step(cub, 0.0, G * math.tan(math.radians(30.0)), duration_s=20.0)
    assert 300.0 - r.altitude.min() < 5.0
    assert np.abs(_after(r, 8.0, 18.0, r.phi) + math.radians(30.0)).max() < math.radians(1.5)


def _mean_a_t(r: StepResponse) -> float:
    return float(np.mean(_after(r, 1.0, 6.0, r.a_t)))


@pytest.mark.parametrize("a_t", [1.0, -1.0])
def test_the_energy_trade_flies_an_a_t_the_throttle_alone_cannot(cub: AircraftFiles, a_t: float) -> None:
    """a_T steps of +-1 m/s^2 (the throttle gives +0.7 / -0.5): measured mean over 1-6 s after the step +1.03 / -0.87
    with the trade (6.4 m lost / 8.5 m gained), +0.75 / -0.51 without."""
    traded = fly_step(cub, a_t, 0.0, duration_s=10.0, gains=TRADE)
    plain = fly_step(cub, a_t, 0.0, duration_s=10.0)
    assert abs(_mean_a_t(traded) - a_t) < 0.25
    assert abs(_mean_a_t(plain)) < 0.8 * abs(a_t)
    assert np.abs(traded.altitude - 300.0).max() < TRADE.energy_band_m


def test_the_height_borrowed_comes_back_and_the_band_holds(cub: AircraftFiles) -> None:
    """+1 m/s^2 for 8 s, then 0: measured 6.4 m below at 10 s, 0.1 m at 60 s, the speed held at 38.0 m/s. +1.5 for 30 s
    with a 20 m band: measured 19.9 m below at the lowest."""
    back = fly_step(cub, 1.0, 0.0, duration_s=62.0, gains=TRADE, t_off=10.0)
    assert 300.0 - back.altitude.min() > 3.0  # it did trade
    assert abs(back.altitude[-1] - 300.0) < 1.5
    assert np.ptp(_after(back, 40.0, 59.0, back.speed)) < 0.5
    banded = fly_step(cub, 1.5, 0.0, duration_s=30.0, gains=AutopilotGains(energy_band_m=20.0))
    assert 300.0 - banded.altitude.min() < 20.0 + 3.0


def test_inside_the_throttle_range_the_trade_flies_bit_for_bit_as_without(cub: AircraftFiles) -> None:
    """The same FDM, the same commands: the trade never acts, so every sample is equal (one machine, one path)."""
    plain = fly_step(cub, 0.3, 0.5 * G, duration_s=12.0)
    traded = fly_step(cub, 0.3, 0.5 * G, duration_s=12.0, gains=TRADE)
    assert np.array_equal(plain.speed, traded.speed) and np.array_equal(plain.altitude, traded.altitude)
