"""Vehicle point-mass dynamics (truth) and the leader-follower geometry of Eq. 1-7.

Vehicle state ``s`` shape (4,): [X (m), Y (m), V (m/s), gamma (rad)] in the inertial I-frame;
input ``a`` shape (2,): [a_T, a_N] tangential/normal acceleration [m/s^2].
Angles are counter-clockwise from the I-frame X axis. The LOS angle lambda points from the
follower to the other vehicle (rho_X = X_other - X_follower).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["vehicle_rate", "rk4_step", "state_from_velocity", "relative_polar", "other_motion_from_polar",
           "slot_position", "warm_up_geometry", "V_FLOOR"]

V_FLOOR = 1.0
"""Speed below which the truth stops turning [m/s]: a point mass with V -> 0 has gamma_dot -> inf."""


def vehicle_rate(s: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Time derivative of one or many vehicle states, shape (..., 4)."""
    x_dot = s[..., 2] * np.cos(s[..., 3])
    y_dot = s[..., 2] * np.sin(s[..., 3])
    v_dot = a[..., 0]
    g_dot = a[..., 1] / np.maximum(s[..., 2], V_FLOOR)
    return np.stack([x_dot, y_dot, v_dot, g_dot], axis=-1)


@njit(cache=True)
def _rk4_team(s: NDArray[np.float64], a: NDArray[np.float64], dt: float, substeps: int) -> NDArray[np.float64]:
    """``rk4_step`` for states (V, 4) and inputs (V, 2), in scalar arithmetic in numpy's order of operations."""
    out = s.copy()
    h = dt / substeps
    half = 0.5 * h
    sixth = h / 6.0
    for _ in range(substeps):
        for v in range(out.shape[0]):
            x, y, sp, g = out[v, 0], out[v, 1], out[v, 2], out[v, 3]
            a0, a1 = a[v, 0], a[v, 1]
            k1x, k1y, k1g = sp * math.cos(g), sp * math.sin(g), a1 / max(sp, V_FLOOR)
            s2v, s2g = sp + half * a0, g + half * k1g
            k2x, k2y, k2g = s2v * math.cos(s2g), s2v * math.sin(s2g), a1 / max(s2v, V_FLOOR)
            s3v, s3g = sp + half * a0, g + half * k2g
            k3x, k3y, k3g = s3v * math.cos(s3g), s3v * math.sin(s3g), a1 / max(s3v, V_FLOOR)
            s4v, s4g = sp + h * a0, g + h * k3g
            k4x, k4y, k4g = s4v * math.cos(s4g), s4v * math.sin(s4g), a1 / max(s4v, V_FLOOR)
            out[v, 0] = x + sixth * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            out[v, 1] = y + sixth * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
            out[v, 2] = sp + sixth * (a0 + 2.0 * a0 + 2.0 * a0 + a0)
            out[v, 3] = g + sixth * (k1g + 2.0 * k2g + 2.0 * k3g + k4g)
    return out


def rk4_step(s: NDArray[np.float64], a: NDArray[np.float64], dt: float, substeps: int = 1) -> NDArray[np.float64]:
    """Advance vehicle states (..., 4) by dt [s] with inputs (..., 2) held constant (zero-order hold), RK4."""
    if s.ndim == 2 and a.shape == (s.shape[0], 2):  # the team: compiled, the same arithmetic
        return _rk4_team(np.ascontiguousarray(s, dtype=np.float64), np.ascontiguousarray(a, dtype=np.float64),
                         float(dt), int(substeps))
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


@njit(cache=True)
def _relative_polar_rows(own: NDArray[np.float64], other: NDArray[np.float64]) -> NDArray[np.float64]:
    """``relative_polar`` for ``other`` (M, 4), in scalar arithmetic in numpy's order of operations."""
    out = np.empty((other.shape[0], 4))
    vx0 = own[2] * math.cos(own[3])
    vy0 = own[2] * math.sin(own[3])
    for m in range(other.shape[0]):
        dx = other[m, 0] - own[0]
        dy = other[m, 1] - own[1]
        dvx = other[m, 2] * math.cos(other[m, 3]) - vx0
        dvy = other[m, 2] * math.sin(other[m, 3]) - vy0
        rho = math.hypot(dx, dy)
        out[m, 0] = rho
        out[m, 1] = math.atan2(dy, dx)
        out[m, 2] = (dx * dvx + dy * dvy) / rho
        out[m, 3] = (dx * dvy - dy * dvx) / (rho * rho)
    return out


@njit(cache=True)
def _motion_rows(v_f: float, gamma_f: float, polar: NDArray[np.float64]) -> NDArray[np.float64]:
    """``other_motion_from_polar`` for ``polar`` (M, 4), in scalar arithmetic in numpy's order of operations."""
    out = np.empty((polar.shape[0], 2))
    for m in range(polar.shape[0]):
        rho, lam, rho_dot, lam_dot = polar[m, 0], polar[m, 1], polar[m, 2], polar[m, 3]
        c = rho_dot + v_f * math.cos(gamma_f - lam)
        s = rho * lam_dot + v_f * math.sin(gamma_f - lam)
        out[m, 0] = math.hypot(c, s)
        out[m, 1] = math.atan2(s, c) + lam
    return out


def relative_polar(own: NDArray[np.float64], other: NDArray[np.float64]) -> NDArray[np.float64]:
    """[rho, lambda, rho_dot, lambda_dot] of ``other`` (..., 4) seen from ``own`` (4,), Eq. 1-4."""
    if other.ndim == 2 and own.shape == (4,):  # compiled, the same arithmetic
        return _relative_polar_rows(np.ascontiguousarray(own, dtype=np.float64),
                                    np.ascontiguousarray(other, dtype=np.float64))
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
    if polar.ndim == 2:  # compiled, the same arithmetic
        return _motion_rows(float(v_f), float(gamma_f), np.ascontiguousarray(polar, dtype=np.float64))
    rho, lam, rho_dot, lam_dot = (polar[..., i] for i in range(4))
    c = rho_dot + v_f * np.cos(gamma_f - lam)
    s = rho * lam_dot + v_f * np.sin(gamma_f - lam)
    return np.stack([np.hypot(c, s), np.arctan2(s, c) + lam], axis=-1)


def slot_position(leader: NDArray[np.float64], rho_d: float, theta_d: float) -> NDArray[np.float64]:
    """Inertial position (2,) [m] of the slot (rho_d, theta_d) in the leader frame, theta = gamma_L - lambda."""
    lam = leader[3] - theta_d
    return np.array([leader[0] - rho_d * math.cos(lam), leader[1] - rho_d * math.sin(lam)])


def warm_up_geometry() -> None:
    """Load the compiled kernels of this module (the truth's RK4, the relative polar state, Eq. 7) from the
    on-disk cache: a node that calls this at start is ready for its first step, not a few steps late."""
    team = np.array([[0.0, 0.0, 30.0, 0.0], [-50.0, 60.0, 30.0, 0.1], [-50.0, -60.0, 30.0, -0.1]])
    rk4_step(team, np.zeros((3, 2)), 0.1)
    other_motion_from_polar(30.0, 0.1, relative_polar(team[1], team[[0, 2]]))
