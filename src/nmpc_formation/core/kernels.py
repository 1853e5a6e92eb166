"""Compiled (numba) kernels of the NMPCF prediction model: Euler rollout, cost, adjoint gradient, solver loop.

Prediction state, per follower (the paper's Eq. 8 plus the extra states Eq. 8 needs):

* ``own`` shape (2,): follower speed V_F [m/s] and flight path angle gamma_F [rad].
* ``oth`` shape (M, 6): per other vehicle m (index 0 is the leader)
  [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s), V_m (m/s), gamma_m (rad)].
* ``acc`` shape (N, M, 2): assumed tangential/normal acceleration of every other vehicle over
  the horizon [m/s^2] (intent, estimate held constant, or zero).
* ``u`` shape (N, 2): the follower's tangential/normal acceleration [m/s^2].

``params`` is a float64 vector, indices given by the ``P_*`` constants below; ``rc`` shape (M,) is the
collision radius penalised around each other vehicle [m] (R_c plus that track's safety margin). Beyond the paper, the
solver also keeps the follower's own speed inside an envelope [V_lo, V_hi] by a penalty of the
same form as the collision terms (a point mass would otherwise brake through zero speed).
Every function here is pure and allocation-light; the Python API lives in ``solver.py``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

P_DT = 0
P_RHO_D = 1
P_THETA_D = 2
P_W_RHO = 3
P_W_THETA = 4
P_R1 = 5
P_R2 = 6
P_MU = 7
P_RC = 8
P_UMAX = 9
P_VMIN = 10
P_RHOMIN = 11
P_V_LO = 12
P_V_HI = 13
P_MU_V = 14
P_UT_LO = 15
"""The input box of Eq. 21-22 per axis (ours: the airframe's envelope, issue 26): a_T in [P_UT_LO, P_UT_HI],
a_N in [P_UN_LO, P_UN_HI] [m/s^2]; +-P_UMAX on each axis unless the scenario narrows it."""
P_UT_HI = 16
P_UN_LO = 17
P_UN_HI = 18
N_PARAMS = 19
"""Length of the paper formulation's vector; with offset-free tracking (``core.offset_free``, docs/offset_free.md)
``params`` is longer: the entries P_OF_* below, then u_ref (N, 2) row by row from P_OF_UREF."""
P_OF_ON_UREF = 19
"""1.0: the control cost of Eq. 16 is on u - u_ref (the input that holds the slot) instead of u."""
P_OF_W_BRAKE = 20
"""Weight of the braking-aware terminal speed term (0: off) [cost / (m/s)^2]."""
P_OF_V_S = 21
"""The slot's speed at the horizon's end [m/s]."""
P_OF_PSI_S = 22
"""The slot's track angle at the horizon's end [rad]."""
P_OF_D_SLOT = 23
"""rho_d cos(gamma_L(N) - theta_d - psi_s): the slot's term of the along-track distance to it [m]."""
P_OF_DELAY = 24
"""The airframe's command delay d [steps] (0: none): the input flown at step i is u(i - d), for i < d the commands
already sent, params[P_OF_UREF + 2 N + 2 i + c]."""
P_OF_UREF = 25
"""u_ref[i, c] is params[P_OF_UREF + 2 i + c]."""
LAG_LEN = 5
"""With an airframe lag (``SolverSettings.airframe_lag_t/n``, docs/jsbsim.md) params has length
P_OF_UREF + 2 N + LAG_LEN (no command delay: the two are exclusive), the last entries [1.0, a_T, a_N, flown a_T,
flown a_N], a_c = exp(-dt / tau_c), and the acceleration the airframe flies at the step's start. The rollout then
flies, in place of u, the first-order lag ue(i) = a ue(i-1) + (1 - a) u(i), ue(-1) the flown one: what an inner loop
makes of the commands; the control cost stays on the commands."""
BRAKE_SPEED_FLOOR = 1.0
"""c0 [m/s] of the braking term: the speed excess allowed at distance d is sqrt(2 a d + c0^2) - c0 (0 at d = 0,
a finite slope there)."""

STATUS_CONVERGED = 0
STATUS_MAX_ITER = 1
STATUS_STEP_TOO_SMALL = 2

METHOD_GRADIENT = 0  # the paper's iteration (Sec. 2.3): fixed step, shrink on failure
METHOD_BB = 1  # projected gradient with Barzilai-Borwein step, monotone backtracking

_CACHE = True


@njit(cache=_CACHE, fastmath=False)
def wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi] [rad]."""
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(cache=_CACHE)
def _bounded(rho, rd, ld, vf, vm, rhomin):
    """Next (rho, rho_dot, lambda_dot) held to what two vehicles at speeds V_F, V_m can do:
    rho >= rho_min, |rho_dot| <= V_F + V_m, |rho * lambda_dot| <= V_F + V_m. Also returns which of
    the three were clipped (their derivative is then taken as 0 by the adjoint)."""
    vb = abs(vf) + abs(vm)
    c0 = rho < rhomin
    if c0:
        rho = rhomin
    c2 = abs(rd) > vb
    if c2:
        rd = vb if rd > 0.0 else -vb
    lb = vb / rho
    c3 = abs(ld) > lb
    if c3:
        ld = lb if ld > 0.0 else -lb
    return rho, rd, ld, c0, c2, c3


@njit(cache=_CACHE)
def _lag_at(params, n):
    """Index of the airframe-lag block in params (-1: no lag)."""
    at = P_OF_UREF + 2 * n
    if params.shape[0] == at + LAG_LEN and params[at] != 0.0:
        return at
    return -1


@njit(cache=_CACHE)
def flown_inputs(u, params, out):
    """The accelerations the rollout flies (N, 2) into ``out``: u itself, or its first-order airframe lag."""
    n = u.shape[0]
    at = _lag_at(params, n)
    if at < 0:
        out[:, :] = u
        return
    e0 = params[at + 3]
    e1 = params[at + 4]
    a0 = params[at + 1]
    a1 = params[at + 2]
    for i in range(n):
        e0 = a0 * e0 + (1.0 - a0) * u[i, 0]
        e1 = a1 * e1 + (1.0 - a1) * u[i, 1]
        out[i, 0] = e0
        out[i, 1] = e1


@njit(cache=_CACHE)
def rollout(own0, oth0, acc, u, params, own_tr, oth_tr):
    """Euler rollout (Eq. 12) of the relative dynamics (Eq. 8) into own_tr (N+1,2), oth_tr (N+1,M,6); with an
    airframe lag (``LAG_LEN``) of the lagged inputs."""
    if _lag_at(params, u.shape[0]) >= 0:
        ue = np.empty_like(u)
        flown_inputs(u, params, ue)
        _rollout(own0, oth0, acc, ue, params, own_tr, oth_tr)
    else:
        _rollout(own0, oth0, acc, u, params, own_tr, oth_tr)


@njit(cache=_CACHE)
def _rollout(own0, oth0, acc, u, params, own_tr, oth_tr):
    n = u.shape[0]
    m_count = oth0.shape[0]
    dt = params[P_DT]
    vmin = params[P_VMIN]
    rhomin = params[P_RHOMIN]
    own_tr[0, 0] = own0[0]
    own_tr[0, 1] = own0[1]
    for m in range(m_count):
        for s in range(6):
            oth_tr[0, m, s] = oth0[m, s]
    d = _delay(params)
    for i in range(n):
        vf = own_tr[i, 0]
        gf = own_tr[i, 1]
        u1 = _applied(u, params, i, 0, d)
        u2 = _applied(u, params, i, 1, d)
        for m in range(m_count):
            rho = oth_tr[i, m, 0]
            lam = oth_tr[i, m, 1]
            rd = oth_tr[i, m, 2]
            ld = oth_tr[i, m, 3]
            vm = oth_tr[i, m, 4]
            gm = oth_tr[i, m, 5]
            at = acc[i, m, 0]
            an = acc[i, m, 1]
            ca = math.cos(gm - lam)
            sa = math.sin(gm - lam)
            cb = math.cos(gf - lam)
            sb = math.sin(gf - lam)
            rr = max(rho, rhomin)
            f3 = rho * ld * ld + at * ca - an * sa - u1 * cb + u2 * sb
            f4 = (-2.0 * rd * ld + at * sa + an * ca - u1 * sb - u2 * cb) / rr
            # Eq. 8 is singular at rho = 0 and its Euler step unstable once dt |rho_dot| ~ rho: a vehicle
            # predicted to pass through us blew up to inf within a few steps. Keep the prediction
            # physical: rho >= rho_min, |rho_dot| and rho |lambda_dot| <= V_F + V_m (see _bounded).
            rho_n, rd_n, ld_n, _, _, _ = _bounded(rho + dt * rd, rd + dt * f3, ld + dt * f4, vf, vm, rhomin)
            oth_tr[i + 1, m, 0] = rho_n
            oth_tr[i + 1, m, 1] = lam + dt * ld
            oth_tr[i + 1, m, 2] = rd_n
            oth_tr[i + 1, m, 3] = ld_n
            oth_tr[i + 1, m, 4] = vm + dt * at
            oth_tr[i + 1, m, 5] = gm + dt * an / max(vm, vmin)
        own_tr[i + 1, 0] = vf + dt * u1
        own_tr[i + 1, 1] = gf + dt * u2 / max(vf, vmin)


@njit(cache=_CACHE)
def _delay(params) -> int:
    """The command delay d [steps] of the prediction (0 without offset-free tracking)."""
    if params.shape[0] > N_PARAMS:
        return int(params[P_OF_DELAY])
    return 0


@njit(cache=_CACHE)
def _applied(u, params, i, c, d) -> float:
    """The input flown at step i, axis c, with a command delay of d steps: u(i - d), or a command already sent."""
    if d == 0:
        return u[i, c]
    if i >= d:
        return u[i - d, c]
    return params[P_OF_UREF + 2 * u.shape[0] + 2 * i + c]


@njit(cache=_CACHE)
def _effort(u, params, i, c) -> float:
    """What Eq. 16's control cost weighs at step i, axis c: u, or u - u_ref with offset-free tracking (u_ref of the
    step the input is flown at, with a command delay)."""
    if params.shape[0] > N_PARAMS and params[P_OF_ON_UREF] != 0.0:
        k = min(i + int(params[P_OF_DELAY]), u.shape[0] - 1)
        return u[i, c] - params[P_OF_UREF + 2 * k + c]
    return u[i, c]


@njit(cache=_CACHE)
def cost_of(u, oth_tr, params, rc) -> float:
    """J of Eq. 19 for a rolled-out trajectory: terminal cost + control cost + collision penalty."""
    n = u.shape[0]
    m_count = oth_tr.shape[1]
    r1 = params[P_R1]
    r2 = params[P_R2]
    mu = params[P_MU]
    j = 0.0
    for i in range(n):
        e0 = _effort(u, params, i, 0)
        e1 = _effort(u, params, i, 1)
        j += 0.5 * (r1 * e0 * e0 + r2 * e1 * e1)
    for i in range(1, n + 1):
        for m in range(m_count):
            s = rc[m] - oth_tr[i, m, 0]
            if s > 0.0:
                j += mu * s * s
    e_rho = params[P_RHO_D] - oth_tr[n, 0, 0]
    e_th = wrap_angle(params[P_THETA_D] - (oth_tr[n, 0, 5] - oth_tr[n, 0, 1]))
    j += 0.5 * (params[P_W_RHO] * e_rho * e_rho + params[P_W_THETA] * e_th * e_th)
    return j


@njit(cache=_CACHE)
def speed_cost(own_tr, params) -> float:
    """Speed-envelope penalty mu_v * (max(0, V_lo - V_F)^2 + max(0, V_F - V_hi)^2) over states 1..N."""
    j = 0.0
    for i in range(1, own_tr.shape[0]):
        v = own_tr[i, 0]
        lo = params[P_V_LO] - v
        hi = v - params[P_V_HI]
        if lo > 0.0:
            j += params[P_MU_V] * lo * lo
        elif hi > 0.0:
            j += params[P_MU_V] * hi * hi
    return j


@njit(cache=_CACHE)
def _speed_cost_grad(v, params) -> float:
    """d(speed penalty)/dV_F at one state."""
    lo = params[P_V_LO] - v
    hi = v - params[P_V_HI]
    if lo > 0.0:
        return -2.0 * params[P_MU_V] * lo
    if hi > 0.0:
        return 2.0 * params[P_MU_V] * hi
    return 0.0


@njit(cache=_CACHE)
def _braking(own_tr, oth_tr, params):
    """The braking-aware terminal speed term (offset-free tracking, ``core.offset_free``): with dv = V_F(N) - V_s
    the speed excess over the slot's and d the along-track distance to the slot (> 0: the slot is ahead),
    0.5 w (max(0, dv - s_b(d))^2 + max(0, -dv - s_a(-d))^2), s_b(d) = sqrt(2 abs(a_t_min) max(d, 0) + c0^2) - c0
    the excess that can still be shed within d at the envelope's braking, s_a the same with a_t_max (the slot
    behind). Returns (cost, dcost/dV_F(N), dcost/drho(N), dcost/dlambda(N)) of the leader's row."""
    n = own_tr.shape[0] - 1
    w = params[P_OF_W_BRAKE]
    rho = oth_tr[n, 0, 0]
    lam = oth_tr[n, 0, 1]
    ca = math.cos(lam - params[P_OF_PSI_S])
    d = rho * ca - params[P_OF_D_SLOT]
    dv = own_tr[n, 0] - params[P_OF_V_S]
    c0 = BRAKE_SPEED_FLOOR
    j = 0.0
    g_v = 0.0
    g_d = 0.0
    a_b = -params[P_UT_LO]
    root = math.sqrt(2.0 * a_b * max(d, 0.0) + c0 * c0)
    e = dv - (root - c0)
    if e > 0.0:
        j += 0.5 * w * e * e
        g_v += w * e
        if d > 0.0:
            g_d -= w * e * a_b / root
    a_a = params[P_UT_HI]
    root = math.sqrt(2.0 * a_a * max(-d, 0.0) + c0 * c0)
    e = -dv - (root - c0)
    if e > 0.0:
        j += 0.5 * w * e * e
        g_v -= w * e
        if d < 0.0:
            g_d += w * e * a_a / root
    return j, g_v, g_d * ca, -g_d * rho * math.sin(lam - params[P_OF_PSI_S])


@njit(cache=_CACHE)
def total_cost(u, own_tr, oth_tr, params, rc) -> float:
    """Everything the solver minimises: Eq. 19 plus the speed envelope (plus the braking term when on)."""
    if params.shape[0] > N_PARAMS and params[P_OF_W_BRAKE] > 0.0:
        return cost_of(u, oth_tr, params, rc) + speed_cost(own_tr, params) + _braking(own_tr, oth_tr, params)[0]
    return cost_of(u, oth_tr, params, rc) + speed_cost(own_tr, params)


@njit(cache=_CACHE)
def gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth):
    """Adjoint gradient dJ/du (Eq. 25-28) into grad (N,2); lam_* are (2,) and (M,6) work arrays. With an airframe
    lag the sweep runs on the flown inputs ue, and the dynamics' share (the sweep's minus its control cost's, which
    is the commands') goes back through the lag: dJ/du(i) = R e(u(i)) + (1 - a) r(i), r(i) = dJ_dyn/due(i) +
    a r(i + 1)."""
    n = u.shape[0]
    at = _lag_at(params, n)
    if at < 0:
        _gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth)
        return
    ue = np.empty_like(u)
    flown_inputs(u, params, ue)
    _gradient(ue, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth)
    r0 = 0.0
    r1 = 0.0
    a0 = params[at + 1]
    a1 = params[at + 2]
    for i in range(n - 1, -1, -1):
        r0 = grad[i, 0] - params[P_R1] * _effort(ue, params, i, 0) + a0 * r0
        r1 = grad[i, 1] - params[P_R2] * _effort(ue, params, i, 1) + a1 * r1
        grad[i, 0] = params[P_R1] * _effort(u, params, i, 0) + (1.0 - a0) * r0
        grad[i, 1] = params[P_R2] * _effort(u, params, i, 1) + (1.0 - a1) * r1


@njit(cache=_CACHE)
def _gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth):
    n = u.shape[0]
    m_count = oth_tr.shape[1]
    dt = params[P_DT]
    vmin = params[P_VMIN]
    rhomin = params[P_RHOMIN]
    mu = params[P_MU]
    # Terminal multiplier, Eq. 25 (plus the collision penalty at the terminal state).
    for m in range(m_count):
        for s in range(6):
            lam_oth[m, s] = 0.0
    lam_own[0] = _speed_cost_grad(own_tr[n, 0], params)
    lam_own[1] = 0.0
    e_rho = params[P_RHO_D] - oth_tr[n, 0, 0]
    e_th = wrap_angle(params[P_THETA_D] - (oth_tr[n, 0, 5] - oth_tr[n, 0, 1]))
    lam_oth[0, 0] = -params[P_W_RHO] * e_rho
    lam_oth[0, 1] = params[P_W_THETA] * e_th
    lam_oth[0, 5] = -params[P_W_THETA] * e_th
    for m in range(m_count):
        s = rc[m] - oth_tr[n, m, 0]
        if s > 0.0:
            lam_oth[m, 0] += -2.0 * mu * s
    if params.shape[0] > N_PARAMS and params[P_OF_W_BRAKE] > 0.0:
        _, b_v, b_rho, b_lam = _braking(own_tr, oth_tr, params)
        lam_own[0] += b_v
        lam_oth[0, 0] += b_rho
        lam_oth[0, 1] += b_lam
    d = _delay(params)
    if d > 0:  # the effort is u(i)'s, the dynamics' partials at step i are u(i - d)'s (added below)
        for i in range(n):
            grad[i, 0] = params[P_R1] * _effort(u, params, i, 0)
            grad[i, 1] = params[P_R2] * _effort(u, params, i, 1)
    # Backward sweep, Eq. 26; lam currently holds lambda(i+1).
    for i in range(n - 1, -1, -1):
        vf = own_tr[i, 0]
        gf = own_tr[i, 1]
        u1 = _applied(u, params, i, 0, d)
        u2 = _applied(u, params, i, 1, d)
        if d == 0:
            g1 = params[P_R1] * _effort(u, params, i, 0)
            g2 = params[P_R2] * _effort(u, params, i, 1)
        else:
            g1 = 0.0
            g2 = 0.0
        new_own0 = lam_own[0]
        new_own1 = lam_own[1]
        vfc = max(vf, vmin)
        # own-state rows of df/du and df/dx
        g1 += lam_own[0] * dt
        g2 += lam_own[1] * dt / vfc
        if vf > vmin:
            new_own0 += lam_own[1] * dt * (-u2 / (vf * vf))
        for m in range(m_count):
            rho = oth_tr[i, m, 0]
            lm = oth_tr[i, m, 1]
            rd = oth_tr[i, m, 2]
            ld = oth_tr[i, m, 3]
            vm = oth_tr[i, m, 4]
            gm = oth_tr[i, m, 5]
            at = acc[i, m, 0]
            an = acc[i, m, 1]
            ca = math.cos(gm - lm)
            sa = math.sin(gm - lm)
            cb = math.cos(gf - lm)
            sb = math.sin(gf - lm)
            l0 = lam_oth[m, 0]
            l1 = lam_oth[m, 1]
            l2 = lam_oth[m, 2]
            l3 = lam_oth[m, 3]
            l4 = lam_oth[m, 4]
            l5 = lam_oth[m, 5]
            clamped = rho <= rhomin
            rr = max(rho, rhomin)
            num = -2.0 * rd * ld + at * sa + an * ca - u1 * sb - u2 * cb
            # a component of x(i+1) held at its bound by the rollout does not depend on x(i), u(i)
            f3 = rho * ld * ld + at * ca - an * sa - u1 * cb + u2 * sb
            _, _, _, c0, c2, c3 = _bounded(rho + dt * rd, rd + dt * f3, ld + dt * num / rr, vf, vm, rhomin)
            # rho held at rho_min keeps its derivative (straight through): with it zeroed, a prediction
            # through us gave no gradient towards a way out, and the solve stopped inside the radius
            if c2:
                l2 = 0.0
            if c3:
                l3 = 0.0
            # partials of f3 = rho*ld^2 + at*ca - an*sa - u1*cb + u2*sb
            d3_rho = ld * ld
            d3_lam = num + 2.0 * rd * ld
            d3_ld = 2.0 * rho * ld
            d3_gm = -at * sa - an * ca
            d3_gf = u1 * sb + u2 * cb
            # partials of f4 = num / rr
            d4_rho = 0.0 if clamped else -num / (rr * rr)
            d4_lam = (-at * ca + an * sa + u1 * cb - u2 * sb) / rr
            d4_rd = -2.0 * ld / rr
            d4_ld = -2.0 * rd / rr
            d4_gm = (at * ca - an * sa) / rr
            d4_gf = (-u1 * cb + u2 * sb) / rr
            # lambda(i) = lambda(i+1) (I + dt dfc/dx)
            lam_oth[m, 0] = l0 + dt * (l2 * d3_rho + l3 * d4_rho)
            lam_oth[m, 1] = l1 + dt * (l2 * d3_lam + l3 * d4_lam)
            lam_oth[m, 2] = l2 + dt * (l0 + l3 * d4_rd)
            lam_oth[m, 3] = l3 + dt * (l1 + l2 * d3_ld + l3 * d4_ld)
            d5_vm = 0.0 if vm <= vmin else -an / (vm * vm)
            lam_oth[m, 4] = l4 + dt * (l5 * d5_vm)
            lam_oth[m, 5] = l5 + dt * (l2 * d3_gm + l3 * d4_gm)
            new_own1 += dt * (l2 * d3_gf + l3 * d4_gf)
            # dH/du, Eq. 28
            g1 += dt * (l2 * (-cb) + l3 * (-sb / rr))
            g2 += dt * (l2 * sb + l3 * (-cb / rr))
            # collision penalty at x(i), i >= 1 (x(0) does not depend on u)
            if i >= 1:
                s = rc[m] - rho
                if s > 0.0:
                    lam_oth[m, 0] += -2.0 * mu * s
        if i >= 1:
            new_own0 += _speed_cost_grad(vf, params)
        lam_own[0] = new_own0
        lam_own[1] = new_own1
        if d == 0:
            grad[i, 0] = g1
            grad[i, 1] = g2
        elif i >= d:
            grad[i - d, 0] += g1
            grad[i - d, 1] += g2


@njit(cache=_CACHE)
def _project(u, params):
    """Saturation of Eq. 21-22 per axis, in place: u (N, 2) onto the box a_T in [P_UT_LO, P_UT_HI], a_N in
    [P_UN_LO, P_UN_HI] (+-u_max by default: the same comparisons, the same floats, as the paper's symmetric
    clip)."""
    n = u.shape[0]
    for c in range(2):
        lo = params[P_UT_LO] if c == 0 else params[P_UN_LO]
        hi = params[P_UT_HI] if c == 0 else params[P_UN_HI]
        for i in range(n):
            if u[i, c] > hi:
                u[i, c] = hi
            elif u[i, c] < lo:
                u[i, c] = lo


@njit(cache=_CACHE)
def solve_kernel(own0, oth0, acc, u, params, rc, method, tol, max_iter, step0, own_tr, oth_tr):
    """Minimise J over u (N,2) in place from the warm start u; returns (J, iterations, status, final step).

    ``method`` METHOD_GRADIENT is the paper's loop (step Delta kept, halved when J would grow);
    METHOD_BB uses the Barzilai-Borwein step with the same accept-only-if-J-decreases rule.
    Stops when |dJ| <= tol * (1 + |J|) or after max_iter gradient evaluations.
    """
    n = u.shape[0]
    m_count = oth0.shape[0]
    grad = np.empty((n, 2))
    grad_old = np.empty((n, 2))
    u_old = np.empty((n, 2))
    u_try = np.empty((n, 2))
    lam_own = np.empty(2)
    lam_oth = np.empty((m_count, 6))
    own_try = np.empty_like(own_tr)
    oth_try = np.empty_like(oth_tr)
    _project(u, params)
    rollout(own0, oth0, acc, u, params, own_tr, oth_tr)
    j = total_cost(u, own_tr, oth_tr, params, rc)
    gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth)
    step = step0
    status = STATUS_MAX_ITER
    it = 0
    while it < max_iter:
        it += 1
        accepted = False
        for _ in range(40):
            for i in range(n):
                u_try[i, 0] = u[i, 0] - step * grad[i, 0]
                u_try[i, 1] = u[i, 1] - step * grad[i, 1]
            _project(u_try, params)
            rollout(own0, oth0, acc, u_try, params, own_try, oth_try)
            j_try = total_cost(u_try, own_try, oth_try, params, rc)
            if j_try < j:
                accepted = True
                break
            step *= 0.5
        if not accepted:
            status = STATUS_STEP_TOO_SMALL
            break
        dj = j - j_try
        u_old[:, :] = u
        grad_old[:, :] = grad
        u[:, :] = u_try
        own_tr[:, :] = own_try
        oth_tr[:, :, :] = oth_try
        j = j_try
        gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth)
        if dj <= tol * (1.0 + abs(j)):
            status = STATUS_CONVERGED
            break
        if method == METHOD_BB:
            ss = 0.0
            sy = 0.0
            for i in range(n):
                for c in range(2):
                    s_ = u[i, c] - u_old[i, c]
                    y_ = grad[i, c] - grad_old[i, c]
                    ss += s_ * s_
                    sy += s_ * y_
            if sy > 0.0:
                step = min(max(ss / sy, 1e-3 * step0), 1e3 * step0)
            else:
                step = step0
    return j, it, status, step


@njit(cache=_CACHE)
def _cost_and_gradient(own0, oth0, acc, u, params, rc, grad):
    n = u.shape[0]
    m_count = oth0.shape[0]
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, m_count, 6))
    lam_own = np.empty(2)
    lam_oth = np.empty((m_count, 6))
    rollout(own0, oth0, acc, u, params, own_tr, oth_tr)
    j = total_cost(u, own_tr, oth_tr, params, rc)
    gradient(u, own_tr, oth_tr, acc, params, rc, grad, lam_own, lam_oth)
    return j


def cost_and_gradient(own0, oth0, acc, u, params, grad, rc=None) -> float:
    """J(u) and dJ/du (into grad) for a given u (N,2); ``rc`` (M,) defaults to params' R_c for every
    vehicle. Used by tests and benchmarks."""
    radius = np.full(oth0.shape[0], params[P_RC]) if rc is None else np.ascontiguousarray(rc, dtype=np.float64)
    return float(_cost_and_gradient(own0, oth0, acc, u, params, radius, grad))
