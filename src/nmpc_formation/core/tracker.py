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

A measurement whose innovation fails a chi-square gate is refused for that vehicle (counted) and the
track is predicted; ``reinit_after`` refusals in a row restart the track from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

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
    gate: bool = True
    """Refuse measurements whose innovation fails the chi-square test (GATE_CHI2)."""
    reinit_after: int = 5
    """This many gated refusals in a row restart the track from the measurement."""
    v_min: float = 1.0
    """Speed floor of the other vehicle in its flight-path-angle derivative [m/s]."""
    rho_min: float = 1.0
    """Range floor [m]."""

    def __post_init__(self) -> None:
        checks = [
            (self.dt > 0, "dt", "> 0 s"), (self.sigma_range >= 0, "sigma_range", ">= 0 m"),
            (self.sigma_los >= 0, "sigma_los", ">= 0 rad"), (self.jerk_psd > 0, "jerk_psd", "> 0 m^2/s^5"),
            (self.accel_sigma0 > 0, "accel_sigma0", "> 0 m/s^2"), (self.speed_sigma0 > 0, "speed_sigma0", "> 0 m/s"),
            (self.reinit_after >= 1, "reinit_after", "an integer >= 1"),
        ]
        for ok, key, allowed in checks:
            if not ok:
                msg = f"tracker setting '{key}' = {getattr(self, key)!r}: must be {allowed}"
                raise ValueError(msg)


@njit(cache=True)
def _wrap1(a: float) -> float:
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(cache=True)
def _mat_mul(a, b):
    """a (n, k) @ b (k, m) by loops (numba's @ would need SciPy's BLAS)."""
    n, k = a.shape
    m = b.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for q in range(k):
                acc += a[i, q] * b[q, j]
            out[i, j] = acc
    return out


@njit(cache=True)
def _spd_inverse(a):
    """Inverse of a small symmetric positive definite matrix (d <= 4) by Gauss-Jordan, no pivoting needed."""
    d = a.shape[0]
    m = a.copy()
    inv = np.eye(d)
    for c in range(d):
        piv = m[c, c]
        for j in range(d):
            m[c, j] /= piv
            inv[c, j] /= piv
        for r in range(d):
            if r != c:
                f = m[r, c]
                for j in range(d):
                    m[r, j] -= f * m[c, j]
                    inv[r, j] -= f * inv[c, j]
    return inv


@njit(cache=True)
def process_row(x, v_f, gamma_f, u1, u2, dt, v_min, rho_min, out, jac):  # noqa: PLR0913 - a kernel
    """One step of the tracker's process for one track x (6,) into out (6,) and its Jacobian jac (6, 6).

    ``v_f``, ``gamma_f`` [m/s, rad] and ``u1``, ``u2`` [m/s^2] are the follower's own state and command
    over the step. The other's alpha = gamma_m - lambda follows from Eq. 7, so it depends on x.
    """
    rho, lam, rd, ld, at, an = x[0], x[1], x[2], x[3], x[4], x[5]
    rr = max(rho, rho_min)
    cb = math.cos(gamma_f - lam)
    sb = math.sin(gamma_f - lam)
    c = rd + v_f * cb  # V_m cos(alpha), Eq. 3
    s = rho * ld + v_f * sb  # V_m sin(alpha), Eq. 4
    vm = max(math.hypot(c, s), v_min)
    ca = c / vm
    sa = s / vm
    num = -2.0 * rd * ld + at * sa + an * ca - u1 * sb - u2 * cb
    f3 = rho * ld * ld + at * ca - an * sa - u1 * cb + u2 * sb  # Eq. 8
    f4 = num / rr
    h = 0.5 * dt * dt
    out[0] = max(rho + dt * rd + h * f3, rho_min)
    out[1] = lam + dt * ld + h * f4
    out[2] = rd + dt * f3
    out[3] = ld + dt * f4
    out[4] = at
    out[5] = an
    # (c, s) -> (ca, sa): d ca = (sa^2 dc - ca sa ds) / vm, d sa = (-ca sa dc + ca^2 ds) / vm
    dc = np.zeros(6)
    ds = np.zeros(6)
    dc[1] = v_f * sb
    dc[2] = 1.0
    ds[0] = ld
    ds[1] = -v_f * cb
    ds[3] = rho
    d3 = np.empty(6)
    d4 = np.empty(6)
    for j in range(6):
        dca = (sa * sa * dc[j] - ca * sa * ds[j]) / vm
        dsa = (-ca * sa * dc[j] + ca * ca * ds[j]) / vm
        d3[j] = at * dca - an * dsa
        d4[j] = an * dca + at * dsa  # d num, divided by rr below
    d3[0] += ld * ld
    d3[1] += -u1 * sb - u2 * cb
    d3[3] += 2.0 * rho * ld
    d3[4] += ca
    d3[5] += -sa
    d4[1] += u1 * cb - u2 * sb
    d4[2] += -2.0 * ld
    d4[3] += -2.0 * rd
    d4[4] += sa
    d4[5] += ca
    for j in range(6):
        d4[j] /= rr
    if rho > rho_min:
        d4[0] -= num / (rr * rr)
    for i in range(6):
        for j in range(6):
            jac[i, j] = 0.0
    for j in range(6):
        jac[0, j] = h * d3[j]
        jac[1, j] = h * d4[j]
        jac[2, j] = dt * d3[j]
        jac[3, j] = dt * d4[j]
    for i in range(6):
        jac[i, i] += 1.0
    jac[0, 2] += dt
    jac[1, 3] += dt


@njit(cache=True)
def _predict(x, p, active, v_f, gamma_f, u1, u2, steps, prm):
    """Propagate every active track (x (M, 6), p (M, 6, 6) in place) over ``steps`` sampling times.
    prm = [dt, v_min, rho_min, model_sigma_range, model_sigma_rate, jerk_psd]."""
    dt, v_min, rho_min = prm[0], prm[1], prm[2]
    out = np.empty(6)
    jac = np.empty((6, 6))
    for m in range(x.shape[0]):
        if not active[m]:
            continue
        xm = x[m].copy()
        pm = p[m].copy()
        for _ in range(steps):
            process_row(xm, v_f, gamma_f, u1, u2, dt, v_min, rho_min, out, jac)
            xm[:] = out
            pm = _mat_mul(_mat_mul(jac, pm), jac.T.copy())
            rr = max(xm[0], rho_min)
            pm[0, 0] += prm[3] ** 2
            pm[1, 1] += (prm[3] / rr) ** 2
            pm[2, 2] += prm[4] ** 2
            pm[3, 3] += (prm[4] / rr) ** 2
            pm[4, 4] += prm[5] * dt  # random-walk acceleration
            pm[5, 5] += prm[5] * dt
        xm[1] = _wrap1(xm[1])
        x[m] = xm
        p[m] = pm


@njit(cache=True)
def _update(x, p, active, z, valid, d, r, gate_chi2, reinit_after, init_sigma, streak, refused, restarts, used):
    """Measurement update of every valid row with z (M, 4) (first d columns used), R = diag(r[:d]).
    Gated rows count in ``refused``; ``reinit_after`` in a row restart the track. init_sigma =
    [speed_sigma0, accel_sigma0, rho_min]. Fills ``used`` (M,)."""
    for i in range(x.shape[0]):
        used[i] = False
        if not valid[i]:
            continue
        finite = True
        for c in range(d):
            if not math.isfinite(z[i, c]):
                finite = False
        if not finite:
            continue
        restart = not active[i]
        if active[i]:
            nu = np.empty(d)
            for c in range(d):
                nu[c] = z[i, c] - x[i, c]
            nu[1] = _wrap1(nu[1])
            s_mat = p[i, :d, :d].copy()
            for c in range(d):
                s_mat[c, c] += r[c]
            s_inv = _spd_inverse(s_mat)
            chi2 = 0.0
            for a in range(d):
                for b in range(d):
                    chi2 += nu[a] * s_inv[a, b] * nu[b]
            if gate_chi2 > 0.0 and chi2 > gate_chi2:
                refused[i] += 1
                streak[i] += 1
                if streak[i] < reinit_after:
                    continue
                restarts[i] += 1
                restart = True
            else:
                gain = _mat_mul(p[i, :, :d].copy(), s_inv)  # (6, d); H selects the first d states
                ikh = np.eye(6)
                for a in range(6):
                    for c in range(d):
                        ikh[a, c] -= gain[a, c]
                        x[i, a] += gain[a, c] * nu[c]
                p_new = _mat_mul(_mat_mul(ikh, p[i].copy()), ikh.T.copy())
                for a in range(6):
                    for b in range(6):
                        for c in range(d):
                            p_new[a, b] += gain[a, c] * r[c] * gain[b, c]  # Joseph form
                p[i] = 0.5 * (p_new + p_new.T)
                x[i, 0] = max(x[i, 0], init_sigma[2])
                x[i, 1] = _wrap1(x[i, 1])
                streak[i] = 0
        if restart:  # first sight or restart: position (and rates) from the measurement
            rho = max(z[i, 0], init_sigma[2])
            x[i, 0] = rho
            x[i, 1] = z[i, 1]
            for a in range(6):
                for b in range(6):
                    p[i, a, b] = 0.0
            p[i, 0, 0] = r[0]
            p[i, 1, 1] = r[1]
            if d == 4:
                x[i, 2] = z[i, 2]
                x[i, 3] = z[i, 3]
                p[i, 2, 2] = r[2]
                p[i, 3, 3] = r[3]
            else:
                x[i, 2] = 0.0
                x[i, 3] = 0.0
                p[i, 2, 2] = init_sigma[0] ** 2
                p[i, 3, 3] = (init_sigma[0] / rho) ** 2
            x[i, 4] = 0.0
            x[i, 5] = 0.0
            p[i, 4, 4] = init_sigma[1] ** 2
            p[i, 5, 5] = init_sigma[1] ** 2
            active[i] = True
            streak[i] = 0
        used[i] = True


@njit(cache=True)
def _snapshot(x, p, active, v_f, gamma_f, far, init, accel, sigma):
    """Prediction initial states (M, 6) (Eq. 7 for V_m, gamma_m; ``far`` for an inactive track), acceleration
    estimates (M, 2) (0 inactive) and position sigma (M,) [m] (0 inactive), into init, accel, sigma."""
    for m in range(x.shape[0]):
        if not active[m]:
            init[m, :] = far
            accel[m, 0] = 0.0
            accel[m, 1] = 0.0
            sigma[m] = 0.0
            continue
        rho, lam, rd, ld = x[m, 0], x[m, 1], x[m, 2], x[m, 3]
        c = rd + v_f * math.cos(gamma_f - lam)
        s = rho * ld + v_f * math.sin(gamma_f - lam)
        init[m, 0], init[m, 1], init[m, 2], init[m, 3] = rho, lam, rd, ld
        init[m, 4] = math.hypot(c, s)
        init[m, 5] = math.atan2(s, c) + lam
        accel[m, 0] = x[m, 4]
        accel[m, 1] = x[m, 5]
        sigma[m] = math.sqrt(max(p[m, 0, 0] + rho * rho * p[m, 1, 1], 0.0))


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
        self.x = np.full((n_others, 6), np.nan)
        self.p = np.zeros((n_others, 6, 6))
        self.active = np.zeros(n_others, dtype=bool)
        self.refused = np.zeros(n_others, dtype=np.int64)
        """Measurements refused by the gate, per vehicle (total)."""
        self.restarts = np.zeros(n_others, dtype=np.int64)
        """Tracks restarted after ``reinit_after`` refusals in a row, per vehicle."""
        self._streak = np.zeros(n_others, dtype=np.int64)
        s = settings
        self._r_floor = (max(s.sigma_range, 1e-4), max(s.sigma_los, 1e-7))
        sr, sl = self._r_floor
        self._prm = np.array([s.dt, s.v_min, s.rho_min, s.model_sigma_range, s.model_sigma_rate, s.jerk_psd])
        self._r = np.array([sr * sr, sl * sl, max(s.sigma_rho_dot, 1e-6) ** 2, max(s.sigma_lambda_dot, 1e-9) ** 2])
        self._init_sigma = np.array([s.speed_sigma0, s.accel_sigma0, s.rho_min])
        self._gate = GATE_CHI2[self.dim_z] if s.gate else 0.0

    @property
    def dim_z(self) -> int:
        return 4 if self.settings.rates_measured else 2

    def drop(self, rows: NDArray[np.bool_]) -> None:
        """Forget the tracks of ``rows`` (M,) (a lost vehicle starts anew when it is seen again)."""
        self.active &= ~rows
        self.x[rows] = np.nan
        self._streak[rows] = 0

    def predict(self, v_f: float, gamma_f: float, u: NDArray[np.float64], steps: int = 1) -> None:
        """Propagate every active track over ``steps`` sampling times with own state and command held."""
        _predict(self.x, self.p, self.active, float(v_f), float(gamma_f), float(u[0]), float(u[1]), int(steps),
                 self._prm)

    def update(self, z: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Correct with measurements z (M, 4) [rho, lambda, rho_dot, lambda_dot] (rates used only when
        measured) in the ``valid`` rows; returns which rows were used (not refused by the gate)."""
        used = np.zeros(self.x.shape[0], dtype=bool)
        z = np.ascontiguousarray(z, dtype=np.float64)
        _update(self.x, self.p, self.active, z, np.asarray(valid, dtype=bool), self.dim_z, self._r, self._gate,
                self.settings.reinit_after, self._init_sigma, self._streak, self.refused, self.restarts, used)
        return used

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

