"""Estimators onboard a follower: other vehicles' acceleration (Eq. 29-31) and range/LOS rates.

``AccelEstimator`` is NMPCF-M's estimate from the one-step prediction error. The paper's Eq. 29
divides the LOS-rate error by Delta T only; to be an acceleration [m/s^2] that Eq. 30 may rotate it
must also be multiplied by rho(k-1) (Eq. 8 divides by x_1), which is what makes Eq. 34 exact.
``RateEstimator`` is the onboard filter for rho_dot and lambda_dot when they are not measured.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["AccelEstimator", "RateEstimator"]


class AccelEstimator:
    """Acceleration [a_T, a_N] of M other vehicles from the prediction error (Eq. 29-31), shape (M, 2).

    ``gain`` 1 is the paper's Eq. 30 (exact after one step, Eq. 34); a gain g < 1 moves the estimate
    only g of the way to Eq. 30's value each step, a first-order filter for noisy sensors.
    """

    def __init__(self, n_others: int, dt: float, a_limit: float, gain: float = 1.0) -> None:
        if not 0.0 < gain <= 1.0:
            msg = f"estimator gain {gain!r}: must be in (0, 1]"
            raise ValueError(msg)
        self.dt = dt
        self.a_limit = a_limit
        self.gain = gain
        self.estimate = np.zeros((n_others, 2))  # Eq. 31: a_hat(0) = 0
        self._pred: NDArray[np.float64] | None = None  # (M, 2) predicted [rho_dot, lambda_dot] at k
        self._base: NDArray[np.float64] | None = None  # (M, 2) acceleration the prediction assumed
        self._rho_prev: NDArray[np.float64] | None = None
        self._theta_prev: NDArray[np.float64] | None = None
        self._valid_prev: NDArray[np.bool_] | None = None

    def update(self, polar: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.float64]:
        """Eq. 29-30 at step k from measured polar (M, 4) [rho, lambda, rho_dot, lambda_dot].

        Rows not ``valid`` now or at k-1 keep their estimate (hold on dropout). Returns (M, 2).
        """
        if self._pred is None:
            return self.estimate
        # set together by record_prediction
        assert self._base is not None and self._rho_prev is not None and self._theta_prev is not None
        assert self._valid_prev is not None
        ok = valid & self._valid_prev
        a1 = (polar[:, 2] - self._pred[:, 0]) / self.dt
        a2 = self._rho_prev * (polar[:, 3] - self._pred[:, 1]) / self.dt
        c = np.cos(self._theta_prev)
        s = np.sin(self._theta_prev)
        new = self._base + np.stack([c * a1 + s * a2, -s * a1 + c * a2], axis=-1)
        if self.gain < 1.0:  # low-pass: a noisy rate error divided by dt would otherwise dominate
            new = self.estimate + self.gain * (new - self.estimate)
        mag = np.linalg.norm(new, axis=1, keepdims=True)
        new = np.where(mag > self.a_limit, new * (self.a_limit / np.maximum(mag, 1e-12)), new)
        finite = ok & np.all(np.isfinite(new), axis=1)
        self.estimate = np.where(finite[:, None], new, self.estimate)
        return self.estimate

    def record_prediction(self, initial: NDArray[np.float64], predicted_next: NDArray[np.float64],
                          accel_used: NDArray[np.float64], valid: NDArray[np.bool_]) -> None:
        """Store step k's initial states (M, 6), predicted x(k+1) (M, 6) and the acceleration used (M, 2)."""
        self._pred = predicted_next[:, 2:4].copy()
        self._base = accel_used.copy()
        self._rho_prev = initial[:, 0].copy()
        self._theta_prev = initial[:, 5] - initial[:, 1]
        self._valid_prev = valid.copy()


class RateEstimator:
    """Range and LOS rates from range and LOS angle alone: a Kalman filter on the relative position.

    State per other vehicle: relative position and velocity [px, py, vx, vy] (m, m/s) in the I-frame,
    driven by the follower's own known acceleration, the other vehicle's acceleration as white noise
    of density ``accel_psd`` [m^2/s^3]. Measurements are converted to Cartesian with the covariance of
    a range error ``sigma_range`` [m] and a LOS error ``sigma_los`` [rad].
    """

    def __init__(self, dt: float, sigma_range: float, sigma_los: float, accel_psd: float = 4.0) -> None:
        self.dt = dt
        self.sigma_range = max(sigma_range, 1e-3)
        self.sigma_los = max(sigma_los, 1e-5)
        self.q = accel_psd
        self._x: NDArray[np.float64] | None = None  # (M, 4)
        self._p: NDArray[np.float64] | None = None  # (M, 4, 4)

    def _cov_meas(self, rho: NDArray[np.float64], lam: NDArray[np.float64]) -> NDArray[np.float64]:
        c, s = np.cos(lam), np.sin(lam)
        sr2, sl2 = self.sigma_range ** 2, (rho * self.sigma_los) ** 2
        r = np.empty(rho.shape + (2, 2))
        r[..., 0, 0] = sr2 * c * c + sl2 * s * s
        r[..., 1, 1] = sr2 * s * s + sl2 * c * c
        r[..., 0, 1] = r[..., 1, 0] = (sr2 - sl2) * c * s
        return r

    _seen: NDArray[np.bool_]

    def step(self, rho: NDArray[np.float64], lam: NDArray[np.float64], valid: NDArray[np.bool_],
             own_accel_xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Predict with the last own acceleration (2,) [m/s^2], update with valid rows; returns (M, 4) polar.

        Rows never measured yet are NaN; rows not measured now are the filter's prediction.
        """
        rho = np.asarray(rho, dtype=np.float64)
        lam = np.asarray(lam, dtype=np.float64)
        z = np.stack([rho * np.cos(lam), rho * np.sin(lam)], axis=-1)
        m = rho.shape[0]
        if self._x is None or self._p is None:
            self._x = np.zeros((m, 4))
            self._p = np.zeros((m, 4, 4))
            self._seen = np.zeros(m, dtype=bool)
        dt = self.dt
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        q1 = np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]]) * self.q
        qm = np.zeros((4, 4))
        qm[np.ix_([0, 2], [0, 2])] = q1
        qm[np.ix_([1, 3], [1, 3])] = q1
        # relative acceleration = other's (noise) - own (known)
        b = -np.array([0.5 * dt * dt * own_accel_xy[0], 0.5 * dt * dt * own_accel_xy[1],
                       dt * own_accel_xy[0], dt * own_accel_xy[1]])
        self._x = self._x @ f.T + b
        self._p = f @ self._p @ f.T + qm
        h = np.zeros((2, 4))
        h[0, 0] = h[1, 1] = 1.0
        r = self._cov_meas(rho, lam)
        for i in np.flatnonzero(valid):
            if not self._seen[i]:  # first sight: position from the measurement, velocity unknown
                self._x[i] = [z[i, 0], z[i, 1], 0.0, 0.0]
                self._p[i] = np.zeros((4, 4))
                self._p[i, :2, :2] = r[i]
                self._p[i, 2, 2] = self._p[i, 3, 3] = 30.0 ** 2
                self._seen[i] = True
                continue
            p = self._p[i]
            s_mat = h @ p @ h.T + r[i]
            gain = p @ h.T @ np.linalg.inv(s_mat)
            self._x[i] = self._x[i] + gain @ (z[i] - h @ self._x[i])
            self._p[i] = (np.eye(4) - gain @ h) @ p
        seen = self._seen
        px, py, vx, vy = (self._x[:, i] for i in range(4))
        r_est = np.where(seen, np.maximum(np.hypot(px, py), 1e-6), np.nan)
        out = np.empty((m, 4))
        out[:, 0] = np.where(valid, rho, r_est)
        out[:, 1] = np.where(valid, lam, np.where(seen, np.arctan2(py, px), np.nan))
        out[:, 2] = (px * vx + py * vy) / r_est
        out[:, 3] = (px * vy - py * vx) / (r_est * r_est)
        return out
