"""Vehicle point-mass dynamics (truth) and the leader-follower geometry of Eq. 1-7.

Vehicle state ``s`` shape (4,): [X (m), Y (m), V (m/s), gamma (rad)] in the inertial I-frame;
input ``a`` shape (2,): [a_T, a_N] tangential/normal acceleration [m/s^2].
Angles are counter-clockwise from the I-frame X axis. The LOS angle lambda points from the
follower to the other vehicle (rho_X = X_other - X_follower).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["vehicle_rate", "rk4_step", "state_from_velocity", "relative_polar", "other_motion_from_polar",
           "slot_position", "V_FLOOR"]

V_FLOOR = 1.0
"""Speed below which the truth stops turning [m/s]: a point mass with V -> 0 has gamma_dot -> inf."""


def vehicle_rate(s: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Time derivative of one or many vehicle states, shape (..., 4)."""
    x_dot = s[..., 2] * np.cos(s[..., 3])
    y_dot = s[..., 2] * np.sin(s[..., 3])
    v_dot = a[..., 0]
    g_dot = a[..., 1] / np.maximum(s[..., 2], V_FLOOR)
    return np.stack([x_dot, y_dot, v_dot, g_dot], axis=-1)


def rk4_step(s: NDArray[np.float64], a: NDArray[np.float64], dt: float, substeps: int = 1) -> NDArray[np.float64]:
    """Advance vehicle states (..., 4) by dt [s] with inputs (..., 2) held constant (zero-order hold), RK4."""
    h = dt / substeps
    for _ in range(substeps):
        k1 = vehicle_rate(s, a)
        k2 = vehicle_rate(s + 0.5 * h * k1, a)
        k3 = vehicle_rate(s + 0.5 * h * k2, a)
        k4 = vehicle_rate(s + h * k3, a)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return s


def state_from_velocity(vx: float, vy: float, x: float, y: float) -> NDArray[np.float64]:
    """Vehicle state from Table 2's [Vx (m/s), Vy (m/s), X (m), Y (m)]."""
    return np.array([x, y, math.hypot(vx, vy), math.atan2(vy, vx)])


def relative_polar(own: NDArray[np.float64], other: NDArray[np.float64]) -> NDArray[np.float64]:
    """[rho, lambda, rho_dot, lambda_dot] of ``other`` (..., 4) seen from ``own`` (4,), Eq. 1-4."""
    dx = other[..., 0] - own[0]
    dy = other[..., 1] - own[1]
    dvx = other[..., 2] * np.cos(other[..., 3]) - own[2] * math.cos(own[3])
    dvy = other[..., 2] * np.sin(other[..., 3]) - own[2] * math.sin(own[3])
    rho = np.hypot(dx, dy)
    lam = np.arctan2(dy, dx)
    rho_dot = (dx * dvx + dy * dvy) / rho
    lam_dot = (dx * dvy - dy * dvx) / (rho * rho)
    return np.stack([rho, lam, rho_dot, lam_dot], axis=-1)


def other_motion_from_polar(v_f: float, gamma_f: float, polar: NDArray[np.float64]) -> NDArray[np.float64]:
    """Speed and flight path angle [V_m, gamma_m] (..., 2) of the other vehicle from Eq. 3, 4 and 7.

    ``polar`` (..., 4) is [rho, lambda, rho_dot, lambda_dot]; only passive measurements and own motion
    are used: V_m cos(theta) = rho_dot + V_F cos(gamma_F - lambda), V_m sin(theta) = rho lambda_dot +
    V_F sin(gamma_F - lambda), theta = gamma_m - lambda.
    """
    rho, lam, rho_dot, lam_dot = (polar[..., i] for i in range(4))
    c = rho_dot + v_f * np.cos(gamma_f - lam)
    s = rho * lam_dot + v_f * np.sin(gamma_f - lam)
    return np.stack([np.hypot(c, s), np.arctan2(s, c) + lam], axis=-1)


def slot_position(leader: NDArray[np.float64], rho_d: float, theta_d: float) -> NDArray[np.float64]:
    """Inertial position (2,) [m] of the slot (rho_d, theta_d) in the leader frame, theta = gamma_L - lambda."""
    lam = leader[3] - theta_d
    return np.array([leader[0] - rho_d * math.cos(lam), leader[1] - rho_d * math.sin(lam)])
