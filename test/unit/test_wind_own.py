"""What a follower measures of itself in wind (core ``world.own_states``, ``nav_orientation``): its GNSS ground
velocity minus the steady wind, computed by the sensor emulator from the ground track the sensors see (in-process
and across processes alike, docs/wind.md); equal to the truth's own velocity over the air mass to rounding; the
field of view about that heading; still air as before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core.scenario import SensorModel
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.truth.point_mass import WindPointMassTruth
from nmpc_formation.core.world import (
    SensorEmulator,
    canonical_states,
    nav_orientation,
    own_states,
    quaternion_to_yaw,
    yaw_to_quaternion,
)

WIND = WindModel(north=-5.0, east=3.0, turbulence="moderate")


def _angle(a: np.ndarray) -> np.ndarray:
    return np.abs(np.remainder(a + np.pi, 2.0 * np.pi) - np.pi)


def test_in_still_air_the_own_state_is_the_ground_track_and_the_nav_quaternion_the_truth_s() -> None:
    st = np.array([[0.0, 0.0, 30.0, 0.3], [10.0, -60.0, 28.0, -2.9]])
    assert own_states(st, None) is None
    q = yaw_to_quaternion(0.3)
    assert nav_orientation(q, st[0], None) is q  # the very quaternion of the truth message
    meas = SensorEmulator(SensorModel(), seed=0).measure_all(0.0, st)[0]
    assert meas.own.tolist() == st[1, 2:4].tolist()


def test_the_own_state_in_wind_is_the_point_mass_velocity_over_the_air_mass_and_what_its_nav_decodes_to() -> None:
    """Three point masses in 5 m/s from the north, 3 m/s from the west and moderate turbulence, turning for 60 s: the
    emulator's own state (from the canonical ground track) is the truth's airspeed plus gust ground speed and its
    heading to 1e-9; its gamma is exactly what the nav message's quaternion decodes to; the crab is there."""
    init = np.array([[0.0, 0.0, 30.0, 0.0], [0.0, -60.0, 30.0, 0.5], [-50.0, 60.0, 25.0, 3.0]])
    truth = WindPointMassTruth(init, 0.1, WIND, 300.0, seed=3)
    rng = np.random.default_rng(0)
    crab = 0.0
    for _ in range(600):
        truth.step(rng.uniform(-2.0, 2.0, (3, 2)))
        seen = canonical_states(truth.states)
        own = own_states(seen, WIND)
        assert own is not None
        want = truth.own()
        np.testing.assert_allclose(own[:, 0], want[:, 0], rtol=0.0, atol=1e-9)
        assert _angle(own[:, 1] - want[:, 1]).max() < 1e-12
        for i in range(3):
            assert quaternion_to_yaw(*nav_orientation((0.0, 0.0, 0.0, 1.0), seen[i], WIND)) == own[i, 1]
        crab = max(crab, float(_angle(own[:, 1] - seen[:, 3]).max()))
    assert crab > math.radians(5.0)  # over the air mass, not the ground track
    assert np.abs(truth.gust_speed).max() > 0.1  # the gusts' ground speed is in it


def test_the_field_of_view_is_about_the_heading_over_the_air_mass_in_wind() -> None:
    """F1 heads east at 30 m/s over the air in 10 m/s from the south: its ground track is 18.4 deg left of its
    heading. A 20 deg field of view sees the leader dead ahead of the heading and not F2 on the ground track; in
    still air (the same states) it is the other way round, as before wind."""
    wind = WindModel(north=10.0)
    track = math.atan2(10.0, 30.0)
    st = np.array([[100.0, 0.0, 30.0, 0.0], [0.0, 0.0, math.hypot(30.0, 10.0), track],
                   [100.0 * math.cos(track), 100.0 * math.sin(track), 30.0, 0.0]])
    model = SensorModel(fov=math.radians(20.0))
    windy = SensorEmulator(model, seed=0, wind=wind).measure_all(0.0, st)[0]
    calm = SensorEmulator(model, seed=0).measure_all(0.0, st)[0]
    assert windy.own.tolist() == pytest.approx([30.0, 0.0], abs=1e-12)
    assert windy.valid.tolist() == [True, False]  # the leader, dead ahead of the heading; F2 10+ deg off
    assert calm.valid.tolist() == [False, True]  # about the ground track
    assert calm.own.tolist() == st[1, 2:4].tolist()


def test_the_own_state_in_wind_is_the_cubs_velocity_over_the_air_mass() -> None:
    """Two J3Cubs in 5 m/s from the north and light turbulence for 5 s: the emulator's own state is the FDM's ground
    velocity minus its steady wind (``JsbsimFdm.own``) to 1e-9."""
    pytest.importorskip("jsbsim")
    from nmpc_formation.core.scenario.aircraft import find_aircraft
    from nmpc_formation.core.truth.jsbsim_truth import JsbsimTruth

    aircraft = find_aircraft("J3Cub", None)
    assert aircraft is not None
    wind = WindModel(north=-5.0, turbulence="light")
    truth = JsbsimTruth(("L", "F1"), aircraft, np.array([[0.0, 0.0, 30.0, 0.0], [0.0, -60.0, 30.0, 0.3]]), 300.0,
                        0.1, wind=wind, seed=1)
    for _ in range(50):
        truth.step(np.array([[0.0, 3.0], [0.3, -2.0]]))
        own, want = own_states(canonical_states(truth.states), wind), truth.own()
        assert own is not None and want is not None
        np.testing.assert_allclose(own[:, 0], want[:, 0], rtol=0.0, atol=1e-9)
        assert _angle(own[:, 1] - want[:, 1]).max() < 1e-9
