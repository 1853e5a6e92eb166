"""Compiled (numba) projected L-BFGS loop on the NMPCF cost: the same rollout, cost and adjoint gradient
as ``kernels`` (Eq. 12, 19, 25-28), a better step direction.

Why: with the collision penalty active (mu = 1e4 on rho, against control weights ~ rho_d) the cost is
badly conditioned, and the gradient / Barzilai-Borwein loops took their 200-iteration cap in 1-2 % of
the solves of a four-follower swap on noisy sensors, ending 1e-3 to 1e-1 (relative) above the minimum.
Ten curvature pairs (s, y) of the iterates give a quasi-Newton direction that solved those same problems
in 28-35 iterations to the minimum (README, "Solver"). The input bound |u_i| <= u_max (Eq. 21-22) is kept
by projection, per axis onto the box of ``params`` (``K.P_UT_LO`` .. ``K.P_UN_HI``: +-u_max, or the airframe's
envelope); a component at its bound with the gradient pushing outward is held (not moved by the direction),
as in L-BFGS-B's free-variable step, simplified.

The cost and gradient are ``kernels.total_cost`` and ``kernels.gradient`` whole: with offset-free tracking
(``core.offset_free``) their extra terms come with them, nothing here changes. (numba's on-disk cache of this
file does not see a change of ``kernels``: an edit there that this file must compile in needs a touch here.)

Shapes as in ``kernels``: own0 (2,), oth0 (M, 6), acc (N, M, 2), u (N, 2) in place, rc (M,).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from . import kernels as K

__all__ = ["LBFGS_MEMORY", "solve_lbfgs"]

Arr = NDArray[np.float64]

LBFGS_MEMORY = 10
"""Curvature pairs kept (a 100-variable problem; 5-20 are the usual range)."""
ARMIJO = 1.0e-4
"""Sufficient decrease: accept J(u + t d) < J(u) - ARMIJO * g . (u - u_try)."""


@njit(cache=K._CACHE)
def _held(u: float, g: float, lo: float, hi: float) -> bool:
    """A component at its bound [lo, hi] that the gradient pushes further out."""
    return (u >= hi and g < 0.0) or (u <= lo and g > 0.0)


@njit(cache=K._CACHE)
def _direction(u: Arr, g: Arr, s_hist: Arr, y_hist: Arr, rho_h: Arr, alpha: Arr, count: int, head: int,
               gamma: float, box: Arr, d: Arr) -> float:
    """d (2N,) = -H g by the two-loop recursion over the last ``count`` pairs; returns g . d. ``box`` (4,):
    [a_T lo, a_T hi, a_N lo, a_N hi] [m/s^2]."""
    n = u.shape[0]
    mem = s_hist.shape[0]
    nv = 2 * n
    for i in range(n):
        for c in range(2):
            d[2 * i + c] = 0.0 if _held(u[i, c], g[i, c], box[2 * c], box[2 * c + 1]) else g[i, c]
    for back in range(count):
        idx = (head - 1 - back) % mem
        a = 0.0
        for k in range(nv):
            a += s_hist[idx, k] * d[k]
        a *= rho_h[idx]
        alpha[idx] = a
        for k in range(nv):
            d[k] -= a * y_hist[idx, k]
    for k in range(nv):
        d[k] *= gamma
    for back in range(count - 1, -1, -1):
        idx = (head - 1 - back) % mem
        b = 0.0
        for k in range(nv):
            b += y_hist[idx, k] * d[k]
        b *= rho_h[idx]
        for k in range(nv):
            d[k] += (alpha[idx] - b) * s_hist[idx, k]
    gd = 0.0
    for i in range(n):
        for c in range(2):
            k = 2 * i + c
            d[k] = 0.0 if _held(u[i, c], g[i, c], box[2 * c], box[2 * c + 1]) else -d[k]
            gd += g[i, c] * d[k]
    return gd


@njit(cache=K._CACHE)
def solve_lbfgs(own0: Arr, oth0: Arr, acc: Arr, u: Arr, params: Arr, rc: Arr, tol: float, max_iter: int,
                step0: float, own_tr: Arr, oth_tr: Arr) -> tuple[float, int, int, float]:
    """Minimise J over u (N,2) in place from the warm start u; returns (J, iterations, status, last step).

    Stops as ``kernels.solve_kernel`` does: when an accepted step decreases J by <= tol * (1 + |J|)
    (STATUS_CONVERGED), after max_iter accepted steps (STATUS_MAX_ITER), or when 40 halvings of the step
    along the direction and then along the scaled gradient find no decrease (STATUS_STEP_TOO_SMALL).
    """
    n = u.shape[0]
    m_count = oth0.shape[0]
    nv = 2 * n
    mem = LBFGS_MEMORY
    box = np.empty(4)  # [a_T lo, a_T hi, a_N lo, a_N hi]: Eq. 21-22 per axis
    box[0] = params[K.P_UT_LO]
    box[1] = params[K.P_UT_HI]
    box[2] = params[K.P_UN_LO]
    box[3] = params[K.P_UN_HI]
    g = np.empty((n, 2))
    g_old = np.empty((n, 2))
    u_old = np.empty((n, 2))
    u_try = np.empty((n, 2))
    lam_own = np.empty(2)
    lam_oth = np.empty((m_count, 6))
    own_try = np.empty_like(own_tr)
    oth_try = np.empty_like(oth_tr)
    s_hist = np.zeros((mem, nv))
    y_hist = np.zeros((mem, nv))
    rho_h = np.zeros(mem)
    alpha = np.zeros(mem)
    d = np.empty(nv)
    K._project(u, params)
    K.rollout(own0, oth0, acc, u, params, own_tr, oth_tr)
    j = K.total_cost(u, own_tr, oth_tr, params, rc)
    K.gradient(u, own_tr, oth_tr, acc, params, rc, g, lam_own, lam_oth)
    count = 0
    head = 0
    gamma = step0
    status = K.STATUS_MAX_ITER
    it = 0
    t = 1.0
    j_try = j
    while it < max_iter:
        it += 1
        accepted = False
        for attempt in range(2):  # the quasi-Newton direction, then (memory dropped) the scaled gradient
            if attempt == 1:
                count = 0
                gamma = step0
            gd = _direction(u, g, s_hist, y_hist, rho_h, alpha, count, head, gamma, box, d)
            if gd >= 0.0:
                continue
            t = 1.0
            for _ in range(40):
                dec = 0.0
                for i in range(n):
                    for c in range(2):
                        v = u[i, c] + t * d[2 * i + c]
                        v = min(max(v, box[2 * c]), box[2 * c + 1])
                        u_try[i, c] = v
                        dec += g[i, c] * (u[i, c] - v)
                K.rollout(own0, oth0, acc, u_try, params, own_try, oth_try)
                j_try = K.total_cost(u_try, own_try, oth_try, params, rc)
                if j_try < j - ARMIJO * dec:
                    accepted = True
                    break
                t *= 0.5
            if accepted or count == 0:
                break
        if not accepted:
            status = K.STATUS_STEP_TOO_SMALL
            break
        dj = j - j_try
        u_old[:, :] = u
        g_old[:, :] = g
        u[:, :] = u_try
        own_tr[:, :] = own_try
        oth_tr[:, :, :] = oth_try
        j = j_try
        K.gradient(u, own_tr, oth_tr, acc, params, rc, g, lam_own, lam_oth)
        if dj <= tol * (1.0 + abs(j)):
            status = K.STATUS_CONVERGED
            break
        sy = 0.0
        yy = 0.0
        for i in range(n):
            for c in range(2):
                k = 2 * i + c
                s_hist[head, k] = u[i, c] - u_old[i, c]
                y_hist[head, k] = g[i, c] - g_old[i, c]
                sy += s_hist[head, k] * y_hist[head, k]
                yy += y_hist[head, k] * y_hist[head, k]
        if sy > 1e-12 * yy and sy > 0.0:  # keep the pair only where the curvature is positive
            rho_h[head] = 1.0 / sy
            gamma = sy / yy
            head = (head + 1) % mem
            count = min(count + 1, mem)
    return j, it, status, t
