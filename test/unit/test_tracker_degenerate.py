"""The tracker and the follower after a real collision: degenerate geometry and broken tracks never raise.

With the collision penalty off (mu = 0) two vehicles of the four-follower scenario fly through each other. In
polar coordinates the track of the other then sits at the range floor with a LOS rate of tens of rad/s; the
second-order step diverges within a few steps (rho lambda_dot^2 feeds itself), the covariance grows to 1e130
and the gate, judging by that covariance, lets measurements in again. The innovation covariance then has an
exactly zero pivot (numba raised ZeroDivisionError) or the covariance overflows to NaN (the solver refused the
NaN margin). These flights are chaotic: only "flies to the end, every command finite and within u_max" is
asserted, no distances.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.follower import FollowerConfig, FollowerController, Measurement
from nmpc_formation.core.scenario import SensorModel, load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.tracker import PolarTracker, TrackerSettings

ROOT = Path(__file__).resolve().parents[2]


def _tracker(models: float = 30.0) -> PolarTracker:
    return PolarTracker(1, TrackerSettings(dt=0.1, sigma_range=1.0, sigma_los=math.radians(0.5),
                                           maneuver_jerk_psd=models))


def _settled(tr: PolarTracker) -> None:
    """Ten steps of a vehicle holding station 50 m away."""
    for k in range(10):
        if k:
            tr.predict(30.0, 0.0, np.zeros(2))
        tr.update(np.array([[50.0, 0.3, np.nan, np.nan]]), np.array([True]))


def _finite(tr: PolarTracker) -> None:
    assert np.isfinite(tr.x).all() and np.isfinite(tr.p).all() and np.isfinite(tr.mu).all()
    init, accel, sigma = tr.snapshot(30.0, 0.0, np.array([1.0e6, 0.0, 0.0, 0.0, 30.0, 0.0]))
    assert np.isfinite(init).all() and np.isfinite(accel).all() and np.isfinite(sigma).all()
    assert np.isfinite(tr.position_sigma()).all()


@pytest.mark.parametrize("models", [0.0, 30.0])
def test_a_range_of_zero_gives_a_finite_track(models: float) -> None:
    tr = _tracker(models)
    tr.update(np.array([[0.0, 0.3, np.nan, np.nan]]), np.array([True]))  # first sight at range 0
    _finite(tr)
    assert tr.x[0, 0] == tr.settings.rho_min
    _settled(tr)
    for _ in range(20):  # then the vehicles fly into each other: range 0 over and over
        tr.predict(30.0, 0.0, np.zeros(2))
        tr.update(np.array([[0.0, -2.8, np.nan, np.nan]]), np.array([True]))
        _finite(tr)


@pytest.mark.parametrize("models", [0.0, 30.0])
def test_a_covariance_that_makes_the_innovation_covariance_singular_restarts_the_track(models: float) -> None:
    """P's position block = [[1, 1], [1, 1]] - R: S = P + R = [[1, 1], [1, 1]], whose second pivot is exactly 0
    (P is not positive definite). The update does not divide by it: the track restarts from the measurement,
    counted."""
    tr = _tracker(models)
    _settled(tr)
    r = np.array([1.0, math.radians(0.5) ** 2])
    tr._pr[0, :, :2, :2] = np.array([[1.0 - r[0], 1.0], [1.0, 1.0 - r[1]]])
    used = tr.update(np.array([[50.0, 0.3, np.nan, np.nan]]), np.array([True]))
    assert used[0] and tr.restarts[0] == 1
    _finite(tr)
    assert tr.x[0, :2] == pytest.approx([50.0, 0.3], abs=1e-12)  # (the IMM's mixture of two equal models)


@pytest.mark.parametrize("models", [0.0, 30.0])
@pytest.mark.parametrize("poison", [np.nan, np.inf, 1e300])
def test_a_track_whose_estimate_breaks_down_restarts_from_the_next_measurement(models: float, poison: float) -> None:
    tr = _tracker(models)
    _settled(tr)
    tr._pr[0] *= poison  # NaN, inf or an overflowing covariance (what the diverged polar step left)
    tr._xr[0, :, 3] = poison
    tr.predict(30.0, 0.0, np.zeros(2))
    assert not tr.active[0] and tr.restarts[0] == 1  # no longer a track: not handed to the solver
    init, _, sigma = tr.snapshot(30.0, 0.0, np.array([1.0e6, 0.0, 0.0, 0.0, 30.0, 0.0]))
    assert np.isfinite(init).all() and sigma[0] == 0.0
    used = tr.update(np.array([[48.0, 0.31, np.nan, np.nan]]), np.array([True]))
    assert used[0] and tr.active[0] and tr.restarts[0] == 1 and tr.x[0, 0] == pytest.approx(48.0, abs=1e-12)
    _finite(tr)


def test_a_follower_whose_track_broke_down_steps_with_finite_margins() -> None:
    ctl = FollowerController(FollowerConfig(name="F1", others=("L", "F2"), rates="estimated"))
    polar = np.array([[70.0, 0.2, np.nan, np.nan], [40.0, -1.0, np.nan, np.nan]])
    for k in range(5):
        ctl.step(Measurement(0.1 * k, np.array([30.0, 0.0]), polar, np.array([True, True])), 70.0, 0.0)
    assert ctl.tracker is not None
    ctl.tracker._pr[1] = np.nan
    ctl.tracker._xr[1, :, 2] = np.inf
    for k in range(5, 10):
        out = ctl.step(Measurement(0.1 * k, np.array([30.0, 0.0]), polar, np.array([True, True])), 70.0, 0.0)
        assert out.margin is not None and np.isfinite(out.margin).all()
        assert np.isfinite(out.command).all()
    assert ctl.tracker.restarts[1] == 1 and ctl.tracker.active.all()


def test_a_track_the_solver_cannot_be_handed_is_not_tracked(monkeypatch: pytest.MonkeyPatch) -> None:
    """Defence in depth in the follower: a track finite in every number whose snapshot is not (a relative speed
    of 2e308 m/s overflows) is discarded, counted, and the solver gets the row of an unmeasured vehicle."""
    ctl = FollowerController(FollowerConfig(name="F1", others=("L", "F2"), rates="estimated"))
    polar = np.array([[70.0, 0.2, np.nan, np.nan], [40.0, -1.0, np.nan, np.nan]])
    for k in range(5):
        ctl.step(Measurement(0.1 * k, np.array([30.0, 0.0]), polar, np.array([True, True])), 70.0, 0.0)
    tr = ctl.tracker
    assert tr is not None
    monkeypatch.setattr(tr, "predict", lambda *args, **kw: None)
    tr.x[1] = [1.0, -1.0, 1.5e308, 1.5e308, 0.0, 0.0]
    out = ctl.step(Measurement(0.5, np.array([30.0, 0.0]), polar, np.array([True, False])), 70.0, 0.0)
    assert out.margin is not None and np.isfinite(out.margin).all() and out.margin[1] == 0.0
    assert np.isfinite(out.command).all() and "F2" in out.lost
    assert tr.restarts[1] == 1 and not tr.active[1]


@pytest.mark.parametrize("seed", [2, 3, 6, 11])
def test_vehicles_that_really_collide_fly_on(seed: int) -> None:
    """mu = 0, noisy sensors without rates: these four seeds raised (2, 3: ZeroDivisionError in the update's
    inverse; 6, 11: a NaN margin)."""
    sc = load_scenario(ROOT / "config/scenarios/four_followers.yaml")
    sensors = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, rates="estimated")
    sc = dataclasses.replace(sc, sensors=sensors, duration=110.0, controller=dataclasses.replace(sc.controller, mu=0.0))
    series = run_scenario(sc, "nmpcf-m", seed=seed)
    assert series.commands.shape[0] == sc.steps
    assert np.isfinite(series.commands).all() and np.isfinite(series.states).all()
    assert np.abs(series.commands).max() <= sc.controller.u_max
