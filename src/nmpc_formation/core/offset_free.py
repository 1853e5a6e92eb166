"""Offset-free slot tracking (ours, issue 26 item 4): what the slot itself does over the horizon.

Measured cause of the paper formulation's steady offset (docs/offset_free.md): in a steady turn the follower must
keep turning to hold its slot, but Eq. 16's control cost penalises the whole input, and the last inputs of the
horizon barely move the terminal state (u(N-1) not at all under Euler), so every plan stops turning at its end and
the closed loop settles where that trade balances: 1.3-1.6 m of range and 1-3 deg of bearing off. Cutting R
a hundredfold made it worse (3-4 m), so it is not a matter of weights.

Offset-free MPC removes the offset by penalising the deviation from the steady-state input that holds the target
(Pannocchia & Rawlings 2003, the target calculation): here that input is the slot's own acceleration along the
leader's predicted path. A slot at (rho_d, theta_d) is a point fixed in the leader's frame, so with the leader's
turn rate omega = a_LN / V_L and its rate alpha, r = the slot's offset from the leader,

    v_s = v_L + omega J r,        a_s = a_L + alpha J r - omega^2 r        (J: +90 deg rotation)

and the input that flies the slot is a_s in the slot's own tangential/normal axes. ``slot_reference`` computes it
for every horizon step, and the slot's speed and track at the end of the horizon, which the braking-aware terminal
speed term of ``kernels`` needs (the envelope's join: a follower closing faster than it can brake, at most
abs(a_t_min), overshoots; the term penalises, at the horizon's end, the speed excess over what can still be shed
within the distance to the slot, sqrt(2 abs(a_t_min) d)).

Everything is computed once per solve from the leader's predicted speed and heading, which the follower's inputs
do not change (the same Euler steps as ``kernels.rollout``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["slot_reference", "achieved_accel"]


@njit(cache=True)
def _slot_reference(v_l0: float, g_l0: float, acc_l: NDArray[np.float64], rho_d: float, theta_d: float, dt: float,
                    vmin: float, out_u: NDArray[np.float64]) -> tuple[float, float, float]:
    n = acc_l.shape[0]
    vm = v_l0
    gm = g_l0
    vs = 0.0
    psi = 0.0
    for i in range(n + 1):
        k = min(i, n - 1)
        at = acc_l[k, 0]
        an = acc_l[k, 1]
        vc = max(vm, vmin)
        om = an / vc
        an_dot = (acc_l[min(i + 1, n - 1), 1] - an) / dt
        alpha = (an_dot * vc - an * at) / (vc * vc)
        lam = gm - theta_d
        rx = -rho_d * math.cos(lam)
        ry = -rho_d * math.sin(lam)
        tx = math.cos(gm)
        ty = math.sin(gm)
        vx = vm * tx - om * ry
        vy = vm * ty + om * rx
        ax = at * tx - an * ty - alpha * ry - om * om * rx
        ay = at * ty + an * tx + alpha * rx - om * om * ry
        vs = max(math.hypot(vx, vy), vmin)
        psi = math.atan2(vy, vx)
        if i < n:
            out_u[i, 0] = (ax * vx + ay * vy) / vs
            out_u[i, 1] = (ay * vx - ax * vy) / vs
            vm = vm + dt * at
            gm = gm + dt * an / vc
    return vs, psi, gm


def slot_reference(v_l0: float, g_l0: float, acc_l: NDArray[np.float64], rho_d: float, theta_d: float, dt: float,
                   vmin: float = 1.0) -> tuple[NDArray[np.float64], float, float, float]:
    """The input that holds the slot (rho_d [m], theta_d [rad]) along the leader's predicted path.

    From the leader's speed v_l0 [m/s], heading g_l0 [rad] and its accelerations acc_l (N, 2) [a_T, a_N] [m/s^2]
    (the prediction's), stepped as ``kernels.rollout`` steps them: (u_ref (N, 2) [a_T, a_N] of the slot [m/s^2],
    the slot's speed V_s(N) [m/s], its track angle psi_s(N) [rad], and the leader's heading gamma_L(N) [rad])."""
    acc = np.ascontiguousarray(acc_l, dtype=np.float64)
    if acc.ndim != 2 or acc.shape[1] != 2 or acc.shape[0] < 1:
        msg = f"slot_reference: leader accelerations of shape {acc.shape}: must be (N >= 1, 2)"
        raise ValueError(msg)
    out = np.empty_like(acc)
    vs, psi, gl = _slot_reference(float(v_l0), float(g_l0), acc, float(rho_d), float(theta_d), float(dt),
                                  float(vmin), out)
    return out, float(vs), float(psi), float(gl)


def achieved_accel(v0: float, g0: float, v1: float, g1: float, elapsed: float,
                   commanded: NDArray[np.float64]) -> NDArray[np.float64]:
    """[a_T, a_N] [m/s^2] the follower flew from (v0 [m/s], g0 [rad]) to its measured (v1, g1) over ``elapsed``
    [s]: dV / dt and V dgamma / dt (V the mean speed, dgamma wrapped). ``commanded`` (2,) when the step cannot
    tell (no time elapsed, a state not finite)."""
    if not (elapsed > 0.0 and math.isfinite(v1) and math.isfinite(g1) and math.isfinite(v0) and math.isfinite(g0)):
        return np.asarray(commanded, dtype=np.float64)
    dg = (g1 - g0 + math.pi) % (2.0 * math.pi) - math.pi
    return np.array([(v1 - v0) / elapsed, 0.5 * (v0 + v1) * dg / elapsed])
