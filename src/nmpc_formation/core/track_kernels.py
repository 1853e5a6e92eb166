"""Compiled kernels of the tracking filter (core.tracker): the process, IMM mixing, predict and update."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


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
    """Inverse, determinant and True of a small symmetric positive definite matrix (d <= 4) by Gauss-Jordan,
    no pivoting needed; False (and no inverse) at the first pivot that is not finite and > 0, i.e. when ``a``
    is not positive definite (also numerically: a covariance of 1e130 has absorbed R and can be exactly rank 1)."""
    d = a.shape[0]
    m = a.copy()
    inv = np.eye(d)
    det = 1.0
    for c in range(d):
        piv = m[c, c]
        if not (piv > 0.0 and math.isfinite(piv)):  # numba raises on a division by exactly 0
            return inv, 0.0, False
        det *= piv
        for j in range(d):
            m[c, j] /= piv
            inv[c, j] /= piv
        for r in range(d):
            if r != c:
                f = m[r, c]
                for j in range(d):
                    m[r, j] -= f * m[c, j]
                    inv[r, j] -= f * inv[c, j]
    return inv, det, True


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
def _mix(xs, ps, w, out_x, out_p):
    """Moment-matched mixture of R Gaussians (xs (R, 6), ps (R, 6, 6), weights w (R,) summing to 1) into
    out_x (6,), out_p (6, 6); LOS differences wrapped about the first component's."""
    ref = xs[0, 1]
    for a in range(6):
        out_x[a] = 0.0
    for r in range(xs.shape[0]):
        for a in range(6):
            out_x[a] += w[r] * (_wrap1(xs[r, 1] - ref) if a == 1 else xs[r, a])
    out_x[1] = _wrap1(out_x[1] + ref)
    for a in range(6):
        for b in range(6):
            out_p[a, b] = 0.0
    dx = np.empty(6)
    for r in range(xs.shape[0]):
        for a in range(6):
            dx[a] = xs[r, a] - out_x[a]
        dx[1] = _wrap1(dx[1])
        for a in range(6):
            for b in range(6):
                out_p[a, b] += w[r] * (ps[r, a, b] + dx[a] * dx[b])


@njit(cache=True)
def _predict(xr, pr, mu, x, p, active, v_f, gamma_f, u1, u2, steps, prm, q, trans,  # noqa: PLR0913 - a kernel
             streak, restarts):
    """Propagate every active track over ``steps`` sampling times, each model r of xr (M, R, 6), pr (M, R, 6, 6)
    with acceleration density q[m, r] (q (M, R)); with R > 1 the models are first mixed by the switching matrix
    trans (R, R) (IMM) and mu (M, R) becomes the predicted model probability. x (M, 6), p (M, 6, 6) get the
    combined moments.
    prm = [dt, v_min, rho_min, model_sigma_range, model_sigma_rate]. A track that comes out not ``_sound`` (the
    polar step diverges after the vehicles met: rho at the floor, lambda_dot of tens of rad/s, rho lambda_dot^2
    feeding itself until it overflows) is ``_broken``: inactive, counted in ``restarts``."""
    dt, v_min, rho_min = prm[0], prm[1], prm[2]
    n_mod = xr.shape[1]
    out = np.empty(6)
    jac = np.empty((6, 6))
    x0 = np.empty((n_mod, 6))
    p0 = np.empty((n_mod, 6, 6))
    c = np.empty(n_mod)
    w = np.empty(n_mod)
    for m in range(xr.shape[0]):
        if not active[m]:
            continue
        for _ in range(steps):
            if n_mod > 1:  # IMM mixing: each model starts from the mixture its predecessors predict
                for j in range(n_mod):
                    c[j] = 0.0
                    for i in range(n_mod):
                        c[j] += trans[i, j] * mu[m, i]
                for j in range(n_mod):
                    for i in range(n_mod):
                        w[i] = trans[i, j] * mu[m, i] / c[j]
                    _mix(xr[m], pr[m], w, x0[j], p0[j])
                for j in range(n_mod):
                    mu[m, j] = c[j]
            else:
                x0[0] = xr[m, 0]
                p0[0] = pr[m, 0]
            for j in range(n_mod):
                process_row(x0[j], v_f, gamma_f, u1, u2, dt, v_min, rho_min, out, jac)
                pm = _mat_mul(_mat_mul(jac, p0[j]), jac.T.copy())
                rr = max(out[0], rho_min)
                pm[0, 0] += prm[3] ** 2
                pm[1, 1] += (prm[3] / rr) ** 2
                pm[2, 2] += prm[4] ** 2
                pm[3, 3] += (prm[4] / rr) ** 2
                pm[4, 4] += q[m, j] * dt  # random-walk acceleration
                pm[5, 5] += q[m, j] * dt
                xr[m, j] = out
                pr[m, j] = pm
        for j in range(n_mod):
            xr[m, j, 1] = _wrap1(xr[m, j, 1])
        _combine(xr, pr, mu, x, p, m)
        if not _sound(xr, pr, mu, x, p, m):
            _broken(xr, pr, x, p, active, streak, restarts, m)


@njit(cache=True)
def _combine(xr, pr, mu, x, p, m):
    """Track m's output moments x[m], p[m] from its models (the single model itself when R = 1)."""
    if xr.shape[1] == 1:
        x[m] = xr[m, 0]
        p[m] = pr[m, 0]
    else:
        _mix(xr[m], pr[m], mu[m], x[m], p[m])


@njit(cache=True)
def _sound(xr, pr, mu, x, p, m):
    """Whether track m's estimate is still one: every state, covariance and model probability finite, and so
    what the solver is handed from it (the position variance var(rho) + rho^2 var(lambda), rho lambda_dot)."""
    for j in range(xr.shape[1]):
        if not math.isfinite(mu[m, j]):
            return False
        for a in range(6):
            if not math.isfinite(xr[m, j, a]):
                return False
            for b in range(6):
                if not math.isfinite(pr[m, j, a, b]):
                    return False
    for a in range(6):
        if not math.isfinite(x[m, a]):
            return False
        for b in range(6):
            if not math.isfinite(p[m, a, b]):
                return False
    return math.isfinite(p[m, 0, 0] + x[m, 0] * x[m, 0] * p[m, 1, 1]) and math.isfinite(x[m, 0] * x[m, 3])


@njit(cache=True)
def _broken(xr, pr, x, p, active, streak, restarts, m):
    """Track m's estimate broke down: no longer a track (restarted from the next measurement), counted."""
    active[m] = False
    streak[m] = 0
    restarts[m] += 1
    for a in range(6):
        x[m, a] = np.nan
        for b in range(6):
            p[m, a, b] = 0.0
    for j in range(xr.shape[1]):
        for a in range(6):
            xr[m, j, a] = np.nan
            for b in range(6):
                pr[m, j, a, b] = 0.0


@njit(cache=True)
def _kalman(xm, pm, nu, s_inv, d, r):
    """Correct one model (xm (6,), pm (6, 6) in place) with innovation nu (d,), inverse covariance s_inv (d, d)."""
    gain = _mat_mul(pm[:, :d].copy(), s_inv)  # (6, d); H selects the first d states
    ikh = np.eye(6)
    for a in range(6):
        for c in range(d):
            ikh[a, c] -= gain[a, c]
            xm[a] += gain[a, c] * nu[c]
    p_new = _mat_mul(_mat_mul(ikh, pm.copy()), ikh.T.copy())
    for a in range(6):
        for b in range(6):
            for c in range(d):
                p_new[a, b] += gain[a, c] * r[c] * gain[b, c]  # Joseph form
    pm[:, :] = 0.5 * (p_new + p_new.T)


@njit(cache=True)
def _restart(xm, pm, z, d, r, init_sigma):
    """A new track of one model from the measurement z: position (and rates when measured) from it."""
    rho = max(z[0], init_sigma[2])
    xm[0] = rho
    xm[1] = z[1]
    for a in range(6):
        for b in range(6):
            pm[a, b] = 0.0
    pm[0, 0] = r[0]
    pm[1, 1] = r[1]
    if d == 4:
        xm[2] = z[2]
        xm[3] = z[3]
        pm[2, 2] = r[2]
        pm[3, 3] = r[3]
    else:
        xm[2] = 0.0
        xm[3] = 0.0
        pm[2, 2] = init_sigma[0] ** 2
        pm[3, 3] = (init_sigma[0] / rho) ** 2
    xm[4] = 0.0
    xm[5] = 0.0
    pm[4, 4] = init_sigma[1] ** 2
    pm[5, 5] = init_sigma[1] ** 2


@njit(cache=True)
def _update(xr, pr, mu, x, p, active, z, valid, d, r, gate_chi2, reinit_after, init_sigma, mu0,  # noqa: PLR0913
            streak, refused, restarts, used):
    """Measurement update of every valid row i with z (M, 4) (first d columns used), R = diag(r[i, :d]) (r (M, 4):
    per row, as a range noise that grows with range), of every model; with R > 1 the model probabilities mu (M, R)
    follow the innovation likelihoods. A row that every model's chi-square gate refuses counts in ``refused``;
    ``reinit_after`` in a row restart the track with model probabilities mu0 (R,).
    init_sigma = [speed_sigma0, accel_sigma0, rho_min]. Fills ``used`` (M,).

    A track whose innovation covariance is not positive definite (its covariance is no longer one: after the
    vehicles met it reached 1e130 and S was exactly singular), whose chi-square is not finite, or that the
    correction leaves not ``_sound``, restarts from the measurement, counted in ``restarts``; a measurement
    that gives no sound track either (a range of 1e300 m) leaves the track ``_broken`` and the row unused."""
    n_mod = xr.shape[1]
    nus = np.empty((n_mod, d))
    s_invs = np.empty((n_mod, d, d))
    loglik = np.empty(n_mod)
    for i in range(xr.shape[0]):
        used[i] = False
        if not valid[i]:
            continue
        finite = True
        for c in range(d):
            if not math.isfinite(z[i, c]):
                finite = False
        if not finite:
            continue
        ri = r[i]
        restart = not active[i]
        if active[i]:
            chi2_min = math.inf
            ok = True
            for j in range(n_mod):
                for c in range(d):
                    nus[j, c] = z[i, c] - xr[i, j, c]
                nus[j, 1] = _wrap1(nus[j, 1])
                s_mat = pr[i, j, :d, :d].copy()
                for c in range(d):
                    s_mat[c, c] += ri[c]
                s_inv, det, ok = _spd_inverse(s_mat)
                if not ok:
                    break
                s_invs[j] = s_inv
                chi2 = 0.0
                for a in range(d):
                    for b in range(d):
                        chi2 += nus[j, a] * s_inv[a, b] * nus[j, b]
                if not math.isfinite(chi2):
                    ok = False
                    break
                loglik[j] = -0.5 * chi2 - 0.5 * math.log(max(det, 1e-300))
                chi2_min = min(chi2_min, chi2)
            if not ok:  # no longer a track: start anew from the measurement
                restarts[i] += 1
                restart = True
            elif gate_chi2 > 0.0 and chi2_min > gate_chi2:
                refused[i] += 1
                streak[i] += 1
                if streak[i] < reinit_after:
                    continue
                restarts[i] += 1
                restart = True
            else:
                for j in range(n_mod):
                    _kalman(xr[i, j], pr[i, j], nus[j], s_invs[j], d, ri)
                    xr[i, j, 0] = max(xr[i, j, 0], init_sigma[2])
                    xr[i, j, 1] = _wrap1(xr[i, j, 1])
                if n_mod > 1:
                    top = loglik.max()
                    total = 0.0
                    for j in range(n_mod):
                        mu[i, j] *= math.exp(loglik[j] - top)
                        total += mu[i, j]
                    if total > 0.0 and math.isfinite(total):
                        for j in range(n_mod):
                            mu[i, j] = max(mu[i, j] / total, 1e-6)  # no model ever becomes impossible
                    else:  # never from finite likelihoods (the top model alone gives total >= 1e-6): anew
                        for j in range(n_mod):
                            mu[i, j] = mu0[j]
                streak[i] = 0
        if restart:  # first sight or restart: position (and rates) from the measurement
            _restart_all(xr, pr, mu, active, streak, z, d, ri, init_sigma, mu0, i)
        _combine(xr, pr, mu, x, p, i)
        if not _sound(xr, pr, mu, x, p, i):
            if not restart:  # the correction broke it: start anew from the measurement
                restarts[i] += 1
                _restart_all(xr, pr, mu, active, streak, z, d, ri, init_sigma, mu0, i)
                _combine(xr, pr, mu, x, p, i)
            if not _sound(xr, pr, mu, x, p, i):
                _broken(xr, pr, x, p, active, streak, restarts, i)
                continue
        used[i] = True


@njit(cache=True)
def _restart_all(xr, pr, mu, active, streak, z, d, r, init_sigma, mu0, i):  # noqa: PLR0913 - a kernel
    """Track i anew from its measurement z[i], every model, model probabilities mu0."""
    for j in range(xr.shape[1]):
        _restart(xr[i, j], pr[i, j], z[i], d, r, init_sigma)
        mu[i, j] = mu0[j]
    active[i] = True
    streak[i] = 0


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
