"""Where a fixed wing inside an envelope can be: its reachable set as a box in its own velocity frame.

A vehicle flying [X, Y, V, gamma] with a_T in [a_T min, a_T max] (a_T min < 0 < a_T max) and abs(a_N) <= a_N max
(the point mass of ``core.dynamics``; turn rate a_N / V, speed never below 0) starts at a speed V0 known to lie in
[V1, V2]. Its deviation delta(t) from the straight line V0 t along its initial heading, in that heading's frame
(along, across), stays in

* along: [lo(t), hi(t)], hi = a_T max t^2 / 2 (it gains speed no faster), and lo = -int_0^t (D(s) + c(s) s) ds: a
  turn costs progress, V0 (1 - cos phi) with abs(phi) <= Phi(s) = int_0^s a_N max / max(V1 + a_T min u, 0) du (the
  most it can have turned, capped at pi), which falls with V0 while Phi <= 2.3 rad (d/dV [V (1 - cos Phi_V)] <=
  1 - cos Phi - Phi sin Phi < 0 there): D = V1 (1 - cos Phi) there, 2 V2 beyond; and braking, c = -a_T min (a_T max
  too once Phi > pi / 2, where a gain in speed is a loss in progress);
* across: abs <= w(t) = hypot(max(-a_T min, a_T max), a_N max) t^2 / 2: the lateral acceleration in that frame is
  a_T sin(phi) + a_N cos(phi).

Each integral is a Riemann sum taken at the conservative end of every sub-step (Phi at its end, the integrands
growing over it), so the box contains every path that respects the envelope from every V0 in [V1, V2], not only
nearly. An airframe is not that point mass: it rolls, overshoots, is pushed by gusts. A residual acceleration r (any
direction, on top of the envelope) grows every side by r t^2 / 2 (``bench/reach_consistency.py`` measures the r a
J3Cub behind its autopilot needs). The safety filter (``core.safety_filter``,
``controller.safety_teammate_envelope_residual_mps2``) uses the box for teammates, which fly the team's airframe:
for a J3Cub (a_T in [-0.5, 0.7], a_N <= 9.81 m/s^2) at 31.5 m/s it is 17 m deep behind, 3.4 m ahead and 47 m to
either side after 3.1 s, where a disc at the Cub's 9.84 m/s^2 is 47 m in every direction. docs/safety_filter.md,
"Teammates in the envelope".
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["PHI_MONOTONE", "SUBSTEPS", "box_extents", "envelope_box"]

SUBSTEPS = 4
"""Sub-steps of each interval between two sample times in the Riemann sums (the box's over-estimate falls as 1/n)."""
PHI_MONOTONE = 2.3
"""[rad] Up to this turn (below the root 2.33 of 1 - cos x = x sin x) the progress a turn costs falls with speed."""


@njit(cache=True)
def box_extents(v1: float, v2: float, times: NDArray[np.float64], lo_t: float, hi_t: float,  # noqa: PLR0913
                n_max: float, residual: float, out: NDArray[np.float64]) -> None:
    """The box at each of ``times`` (J,) [s] (increasing, >= 0) for a start at a speed in [v1, v2] [m/s] into
    ``out`` (J, 3): [lo (m, <= 0), hi (m), w (m)] (``envelope_box``); lo_t < 0 < hi_t, n_max > 0, residual >= 0
    [m/s^2]."""
    side = 0.5 * math.hypot(max(-lo_t, hi_t), n_max)
    s, phi, deficit = 0.0, 0.0, 0.0
    for j in range(times.shape[0]):
        h = (times[j] - s) / SUBSTEPS
        for _ in range(SUBSTEPS if h > 0.0 else 0):
            s1 = s + h
            phi = min(phi + h * n_max / max(v1 + lo_t * s1, 1e-3), math.pi)
            turn = v1 * (1.0 - math.cos(phi)) if phi <= PHI_MONOTONE else 2.0 * v2
            brake = -lo_t if phi <= 0.5 * math.pi else max(-lo_t, hi_t)
            deficit += h * (turn + brake * s1)
            s = s1
        t = times[j]
        grow = 0.5 * residual * t * t
        out[j, 0] = -deficit - grow
        out[j, 1] = 0.5 * hi_t * t * t + grow
        out[j, 2] = side * t * t + grow


def envelope_box(v0: float, times: NDArray[np.float64], box: tuple[float, float, float], residual: float = 0.0,
                 v_spread: float = 0.0) -> NDArray[np.float64]:
    """(J, 3) [lo, hi, w] [m] of the reachable set at ``times`` (J,) [s] from a speed in [v0 - v_spread, v0 +
    v_spread] [m/s] within ``box`` (a_T min, a_T max, a_N max) [m/s^2] and ``residual`` [m/s^2] off it: along track
    in [lo, hi], across within +-w of the straight line."""
    out = np.empty((len(times), 3))
    box_extents(max(float(v0) - v_spread, 0.0), float(v0) + v_spread, np.ascontiguousarray(times, dtype=np.float64),
                float(box[0]), float(box[1]), float(box[2]), float(residual), out)
    return out
