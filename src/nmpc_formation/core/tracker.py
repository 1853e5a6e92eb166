"""Tracking filter of every other vehicle from passive range/LOS measurements (NMPCF-M's estimator).

One extended Kalman filter per other vehicle on the polar relative state the prediction uses, with
that vehicle's acceleration in its own tangential/normal frame as augmented state:

    x = [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s), a_T (m/s^2), a_N (m/s^2)]

Process: Eq. 8 with the follower's own known speed, heading and command, the other's flight path
angle from Eq. 7, one step of dt (rates by Euler as Eq. 12, range and LOS by second order); the
acceleration is a random walk of jerk density ``jerk_psd``. Measurement: rho and lambda (plus the
rates where the sensor measures them), linear. The rate rows of the process are the NMPC model's own
Euler step and linear in the acceleration, so with exact measurements the filter's acceleration is
exactly Eq. 29-30's (Eq. 34); with noise it is the minimum-variance estimate of the same quantity.

Manoeuvres: by default each track is an interacting multiple model (IMM) of two such filters that differ
only in the jerk density - a quiet one (``jerk_psd``) and a manoeuvring one (``maneuver_jerk_psd``) -
switching with per-step probabilities ``maneuver_enter`` / ``maneuver_leave``. A vehicle that starts a
2 g evasion is followed within a few steps instead of being gated out as an outlier; in straight flight the
quiet model dominates and the estimate stays as smooth as a single filter's. ``maneuver_jerk_psd = 0``
gives the single filter.

A measurement whose innovation fails a chi-square gate in every model is refused for that vehicle
(counted) and the track is predicted; ``reinit_after`` refusals in a row restart the track from the
measurement.

Degenerate geometry: when two vehicles really meet (range at the floor ``rho_min``, a LOS rate of tens of
rad/s), the polar step diverges within a few steps. A track whose numbers stop being finite, or whose
innovation covariance is not positive definite, is restarted from the next measurement and counted in
``restarts``; no measurement or geometry makes ``predict`` or ``update`` raise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .track_kernels import _predict, _snapshot, _update, process_row

__all__ = ["TrackerSettings", "PolarTracker", "GATE_CHI2"]

GATE_CHI2 = {2: 18.42, 4: 23.51}
"""Chi-square quantiles at 0.9999 for 2 and 4 degrees of freedom: one false refusal in 10^4 innovations."""


@dataclass(frozen=True)
class TrackerSettings:
    """What the tracker assumes of the sensors and of the other vehicles."""

    dt: float
    """Sampling time [s]."""
    sigma_range: float
    """1-sigma range noise [m] (floored at 1e-4 m: an ideal sensor is trusted, not divided by)."""
    sigma_los: float
    """1-sigma LOS noise [rad] (floored at 1e-7 rad)."""
    rates_measured: bool = False
    """True: the sensor also gives rho_dot, lambda_dot (with ``sigma_rho_dot``, ``sigma_lambda_dot``)."""
    sigma_rho_dot: float = 1e-4
    """1-sigma range-rate noise [m/s] when rates are measured."""
    sigma_lambda_dot: float = 1e-6
    """1-sigma LOS-rate noise [rad/s] when rates are measured."""
    jerk_psd: float = 1.0
    """Density of the acceleration random walk [m^2/s^5]: per step the acceleration may change by
    sqrt(jerk_psd dt) (0.32 m/s^2 at 1 and dt = 0.1 s), in a_T and a_N alike."""
    accel_sigma0: float = 3.0
    """1-sigma of a new track's acceleration, which starts at 0 (Eq. 31) [m/s^2]."""
    speed_sigma0: float = 15.0
    """1-sigma of a new track's relative speed when rates are not measured (they start at 0) [m/s]."""
    model_sigma_range: float = 0.01
    """Per-step process noise on range [m] and, times rho, on LOS: what the second-order step misses."""
    model_sigma_rate: float = 1e-4
    """Per-step process noise on rho_dot [m/s] and, over rho, on lambda_dot."""
    maneuver_jerk_psd: float = 30.0
    """Jerk density of the IMM's manoeuvring model [m^2/s^5] (1.7 m/s^2 per step at 30); 0: no IMM."""
    others_maneuver_jerk_psd: float | None = None
    """The manoeuvring model's jerk density of every track but the first (a follower's leader) [m^2/s^5]; None:
    ``maneuver_jerk_psd``. Needs the IMM (``maneuver_jerk_psd`` > 0)."""
    maneuver_enter: float = 0.01
    """Per-step probability that a quiet vehicle starts manoeuvring (IMM)."""
    maneuver_leave: float = 0.1
    """Per-step probability that a manoeuvre ends (IMM; mean manoeuvre 1 s at dt = 0.1 s)."""
    gate: bool = True
    """Refuse measurements whose innovation fails the chi-square test (GATE_CHI2)."""
    reinit_after: int = 5
    """This many gated refusals in a row restart the track from the measurement."""
    v_min: float = 1.0
    """Speed floor of the other vehicle in its flight-path-angle derivative [m/s]."""
    rho_min: float = 1.0
    """Range floor [m]."""
    range_noise_ref: float | None = None
    """Range [m] beyond which the range noise grows as the sensor's (``sensors.range_noise_ref_m``):
    sigma_range max(1, rho / range_noise_ref)^range_noise_exponent at the track's predicted range (None: constant)."""
    range_noise_exponent: float = 2.0
    """The exponent of that growth."""

    def __post_init__(self) -> None:
        checks = [
            (self.dt > 0, "dt", "> 0 s"), (self.sigma_range >= 0, "sigma_range", ">= 0 m"),
            (self.sigma_los >= 0, "sigma_los", ">= 0 rad"), (self.jerk_psd > 0, "jerk_psd", "> 0 m^2/s^5"),
            (self.accel_sigma0 > 0, "accel_sigma0", "> 0 m/s^2"), (self.speed_sigma0 > 0, "speed_sigma0", "> 0 m/s"),
            (self.reinit_after >= 1, "reinit_after", "an integer >= 1"),
            (self.maneuver_jerk_psd >= 0, "maneuver_jerk_psd", ">= 0 m^2/s^5 (0: no IMM)"),
            (self.others_maneuver_jerk_psd is None
             or (self.maneuver_jerk_psd > 0 and self.others_maneuver_jerk_psd > 0),
             "others_maneuver_jerk_psd", "None, or > 0 m^2/s^5 with the IMM (maneuver_jerk_psd > 0)"),
            (0 < self.maneuver_enter < 1, "maneuver_enter", "in (0, 1)"),
            (0 < self.maneuver_leave < 1, "maneuver_leave", "in (0, 1)"),
        ]
        for ok, key, allowed in checks:
            if not ok:
                msg = f"tracker setting '{key}' = {getattr(self, key)!r}: must be {allowed}"
                raise ValueError(msg)


def process(x: NDArray[np.float64], v_f: float, gamma_f: float, u: NDArray[np.float64], dt: float,
            v_min: float = 1.0, rho_min: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``process_row`` for M tracks x (M, 6): (x_next (M, 6), Jacobian (M, 6, 6))."""
    out = np.empty_like(x)
    jac = np.empty((x.shape[0], 6, 6))
    for m in range(x.shape[0]):
        process_row(np.ascontiguousarray(x[m]), v_f, gamma_f, float(u[0]), float(u[1]), dt, v_min, rho_min,
                    out[m], jac[m])
    return out, jac


class PolarTracker:
    """EKFs of M other vehicles; ``predict`` once per elapsed step, then ``update`` with that step's data."""

    def __init__(self, n_others: int, settings: TrackerSettings) -> None:
        self.settings = settings
        s = settings
        imm = s.maneuver_jerk_psd > 0
        self.models = 2 if imm else 1
        """Filters per track: 2 (quiet, manoeuvring) with the IMM, else 1."""
        self.x = np.full((n_others, 6), np.nan)
        """(M, 6) each track's estimate (the IMM's combined one)."""
        self.p = np.zeros((n_others, 6, 6))
        """(M, 6, 6) its covariance."""
        self.mu = np.ones((n_others, self.models)) / self.models
        """(M, R) model probabilities (IMM: [quiet, manoeuvring])."""
        self._xr = np.full((n_others, self.models, 6), np.nan)
        self._pr = np.zeros((n_others, self.models, 6, 6))
        q = [s.jerk_psd, s.maneuver_jerk_psd] if imm else [s.jerk_psd]
        self._q = np.tile(np.array(q), (n_others, 1))
        """(M, R) each track's acceleration density per model (the manoeuvring one of rows 1.. may differ)."""
        if imm and s.others_maneuver_jerk_psd is not None:
            self._q[1:, 1] = s.others_maneuver_jerk_psd
        e, lv = s.maneuver_enter, s.maneuver_leave
        self._trans = np.array([[1 - e, e], [lv, 1 - lv]]) if imm else np.ones((1, 1))
        self._mu0 = np.array([lv / (e + lv), e / (e + lv)]) if imm else np.ones(1)  # the chain's stationary share
        self.active = np.zeros(n_others, dtype=bool)
        self.refused = np.zeros(n_others, dtype=np.int64)
        """Measurements refused by the gate, per vehicle (total)."""
        self.restarts = np.zeros(n_others, dtype=np.int64)
        """Tracks restarted after ``reinit_after`` refusals in a row, per vehicle; also those whose estimate broke
        down (not finite, or a covariance that is not positive definite: the polar step after two vehicles met),
        which are restarted from the next measurement (inactive until then: not handed to the solver)."""
        self._streak = np.zeros(n_others, dtype=np.int64)
        self._r_floor = (max(s.sigma_range, 1e-4), max(s.sigma_los, 1e-7))
        sr, sl = self._r_floor
        self._prm = np.array([s.dt, s.v_min, s.rho_min, s.model_sigma_range, s.model_sigma_rate])
        self._r = np.array([sr * sr, sl * sl, max(s.sigma_rho_dot, 1e-6) ** 2, max(s.sigma_lambda_dot, 1e-9) ** 2])
        self._r_rows = np.ascontiguousarray(np.tile(self._r, (n_others, 1)))  # (M, 4) R per row (constant noise)
        self._init_sigma = np.array([s.speed_sigma0, s.accel_sigma0, s.rho_min])
        self._gate = GATE_CHI2[self.dim_z] if s.gate else 0.0

    @property
    def dim_z(self) -> int:
        return 4 if self.settings.rates_measured else 2

    def drop(self, rows: NDArray[np.bool_]) -> None:
        """Forget the tracks of ``rows`` (M,) (a lost vehicle starts anew when it is seen again)."""
        self.active &= ~rows
        self.x[rows] = np.nan
        self._xr[rows] = np.nan
        self._streak[rows] = 0

    def discard(self, rows: NDArray[np.bool_]) -> None:
        """Drop the tracks of ``rows`` (M,) whose estimate broke down, counted in ``restarts`` (the next
        measurement restarts them)."""
        self.drop(rows)
        self.restarts[rows] += 1

    def predict(self, v_f: float, gamma_f: float, u: NDArray[np.float64], steps: int = 1) -> None:
        """Propagate every active track over ``steps`` sampling times with own state and command held."""
        _predict(self._xr, self._pr, self.mu, self.x, self.p, self.active, float(v_f), float(gamma_f), float(u[0]),
                 float(u[1]), int(steps), self._prm, self._q, self._trans, self._streak, self.restarts)

    def update(self, z: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Correct with measurements z (M, 4) [rho, lambda, rho_dot, lambda_dot] (rates used only when
        measured) in the ``valid`` rows; returns which rows were used (not refused by the gate)."""
        used = np.zeros(self.x.shape[0], dtype=bool)
        z = np.ascontiguousarray(z, dtype=np.float64)
        _update(self._xr, self._pr, self.mu, self.x, self.p, self.active, z, np.asarray(valid, dtype=bool),
                self.dim_z, self._row_noise(z), self._gate, self.settings.reinit_after, self._init_sigma, self._mu0,
                self._streak, self.refused, self.restarts, used)
        return used

    def _row_noise(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, 4) each row's measurement variances: the range's at the track's predicted range (the measured one for
        a track that starts) when the noise grows with range, else the constant ones."""
        s = self.settings
        if s.range_noise_ref is None:
            return self._r_rows
        rho = np.where(self.active & np.isfinite(self.x[:, 0]), self.x[:, 0], z[:, 0])
        rho = np.nan_to_num(rho, nan=0.0, posinf=0.0, neginf=0.0)
        grow = np.maximum(rho / s.range_noise_ref, 1.0) ** s.range_noise_exponent
        r = self._r_rows.copy()
        r[:, 0] = (self._r_floor[0] * grow) ** 2
        return r

    def copy(self) -> PolarTracker:
        """An independent copy (every estimate, covariance and count): predicted forward without touching this one."""
        out = PolarTracker.__new__(PolarTracker)
        out.__dict__.update({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()})
        return out

    def snapshot(self, v_f: float, gamma_f: float, far: NDArray[np.float64]) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """What the solver needs, in one compiled pass: initial states (M, 6) [rho, lambda, rho_dot, lambda_dot,
        V_m, gamma_m] seen from own speed ``v_f`` [m/s] and heading ``gamma_f`` [rad] (``far`` (6,) for a vehicle
        not tracked), acceleration estimates (M, 2) [m/s^2] (0 untracked), position sigma (M,) [m] (0 untracked)."""
        m = self.x.shape[0]
        init, accel, sigma = np.empty((m, 6)), np.empty((m, 2)), np.empty(m)
        _snapshot(self.x, self.p, self.active, float(v_f), float(gamma_f), far, init, accel, sigma)
        return init, accel, sigma

    def polar(self) -> NDArray[np.float64]:
        """(M, 4) estimated [rho, lambda, rho_dot, lambda_dot]; NaN rows for vehicles never tracked."""
        return self.x[:, :4].copy()

    def accel(self) -> NDArray[np.float64]:
        """(M, 2) estimated [a_T, a_N] [m/s^2]; 0 for vehicles not tracked."""
        return np.where(self.active[:, None], self.x[:, 4:6], 0.0)

    def position_sigma(self) -> NDArray[np.float64]:
        """(M,) 1-sigma of the relative position [m]: sqrt(var(rho) + rho^2 var(lambda)); inf if untracked."""
        rho = np.where(self.active, self.x[:, 0], 0.0)
        var = self.p[:, 0, 0] + rho * rho * self.p[:, 1, 1]
        return np.where(self.active, np.sqrt(np.maximum(var, 0.0)), np.inf)

    def accel_sigma(self) -> NDArray[np.float64]:
        """(M, 2) 1-sigma of the acceleration estimate [m/s^2]."""
        return np.sqrt(np.maximum(np.stack([self.p[:, 4, 4], self.p[:, 5, 5]], axis=-1), 0.0))

