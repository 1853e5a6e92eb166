"""Step responses of one aircraft behind its autopilot: command (a_T, a_N) steps, measure what the airframe flies.

Shared by the tests (``test/unit/test_truth_autopilot.py``) and the figure (``bench/autopilot_steps.py``).
The achieved accelerations are those of the ground track over one control period ``window_s`` (centred): what a
follower's NMPC sees of its own response, a_T = dV/dt and a_N = V dgamma/dt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..scenario.aircraft import AircraftFiles
from .autopilot import Autopilot, AutopilotGains
from .jsbsim_fdm import JsbsimFdm

__all__ = ["StepResponse", "fly_step", "settling_time"]

FDM_RATE_HZ = 120.0


@dataclass(frozen=True)
class StepResponse:
    """Samples at the FDM rate, (K,) each, from the trimmed start; the step is applied at ``t_step``."""

    t: NDArray[np.float64]
    """[s]."""
    a_t_cmd: NDArray[np.float64]
    """Commanded a_T [m/s^2]."""
    a_n_cmd: NDArray[np.float64]
    """Commanded a_N [m/s^2]."""
    a_t: NDArray[np.float64]
    """Achieved a_T over ``window_s`` [m/s^2] (NaN where the window leaves the record)."""
    a_n: NDArray[np.float64]
    """Achieved a_N over ``window_s`` [m/s^2]."""
    phi_cmd: NDArray[np.float64]
    """Bank commanded by the autopilot [rad]."""
    phi: NDArray[np.float64]
    """Bank [rad]."""
    altitude: NDArray[np.float64]
    """Above the ground [m]."""
    speed: NDArray[np.float64]
    """Ground speed [m/s]."""
    throttle: NDArray[np.float64]
    """Normalized throttle [0, 1]."""
    trim_throttle: float
    t_step: float


def fly_step(aircraft: AircraftFiles, a_t: float, a_n: float, duration_s: float = 20.0, t_step: float = 2.0,
             speed_mps: float = 30.0, altitude_m: float = 300.0, window_s: float = 0.1,
             gains: AutopilotGains | None = None, t_off: float | None = None) -> StepResponse:
    """Trim ``aircraft`` level at ``speed_mps``, ``altitude_m``, command (0, 0) until ``t_step`` [s], then (a_t,
    a_n) [m/s^2] until ``t_off`` (None: ``duration_s``), then (0, 0) again."""
    dt = 1.0 / FDM_RATE_HZ
    fdm = JsbsimFdm(aircraft, dt, aircraft.model)
    trim = fdm.start(0.0, 0.0, speed_mps, 0.0, altitude_m)
    ap = Autopilot(trim.surfaces, trim.theta, altitude_m, speed_mps, gains)
    n = int(round(duration_s * FDM_RATE_HZ))
    rows = np.empty((n + 1, 9))
    track = fdm.track()
    s = fdm.airframe()
    rows[0] = (0.0, 0.0, 0.0, track[2], track[3], 0.0, s.phi, s.altitude, trim.surfaces.throttle)
    for i in range(n):
        on = (i * dt) >= t_step - 1e-9 and (t_off is None or (i * dt) < t_off - 1e-9)
        cmd_t, cmd_n = (a_t, a_n) if on else (0.0, 0.0)
        s = fdm.airframe()
        surfaces = ap.step(cmd_t, cmd_n, s, dt)
        fdm.run(surfaces)
        track = fdm.track()
        s = fdm.airframe()
        rows[i + 1] = ((i + 1) * dt, cmd_t, cmd_n, track[2], track[3], ap.phi_cmd, s.phi, s.altitude,
                       surfaces.throttle)
    rows[0, 1:3] = rows[1, 1:3]
    t, v, gamma = rows[:, 0], rows[:, 3], np.unwrap(rows[:, 4])
    h = max(1, int(round(window_s * FDM_RATE_HZ / 2.0)))
    a_t_got = np.full(n + 1, np.nan)
    a_n_got = np.full(n + 1, np.nan)
    a_t_got[h:-h] = (v[2 * h:] - v[:-2 * h]) / (2 * h * dt)
    a_n_got[h:-h] = v[h:-h] * (gamma[2 * h:] - gamma[:-2 * h]) / (2 * h * dt)
    return StepResponse(t=t, a_t_cmd=rows[:, 1], a_n_cmd=rows[:, 2], a_t=a_t_got, a_n=a_n_got, phi_cmd=rows[:, 5],
                        phi=rows[:, 6], altitude=rows[:, 7], speed=v, throttle=rows[:, 8],
                        trim_throttle=trim.surfaces.throttle, t_step=t_step)


def settling_time(t: NDArray[np.float64], y: NDArray[np.float64], target: float, tol: float, t_step: float) -> float:
    """Seconds after ``t_step`` from which ``y`` stays within ``tol`` of ``target`` to the record's end (NaN samples
    ignored); inf if it is outside at the end."""
    keep = (t >= t_step) & np.isfinite(y)
    tt, yy = t[keep], y[keep]
    outside = np.flatnonzero(np.abs(yy - target) > tol)
    if outside.size == 0:
        return 0.0
    if outside[-1] == tt.size - 1:
        return float("inf")
    return float(tt[outside[-1] + 1] - t_step)
