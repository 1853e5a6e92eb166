"""Wind and turbulence of the ``wind:`` key: MIL-F-8785C intensities and the Dryden gusts of the point-mass truth.

The intensities and scale lengths are MIL-F-8785C's as JSBSim's ``FGWinds`` computes them (its ``ttMilspec``
model, which the JSBSim truth flies): below 1000 ft sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 +
0.000823 h)^0.4, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, L_w = h (h in ft); above 2000 ft sigma = the
probability-of-exceedance table at the level's row, L = 1750 ft; linear in between. The levels are MIL-F-8785C's
(and FGWinds' documentation's): the wind at 20 ft W20 = 15, 30, 45 kt and the exceedance rows 3, 4, 6 (1e-2,
1e-3, 1e-5) for light, moderate, severe.

``DrydenGusts`` draws the horizontal gusts of V vehicles in the forms JSBSim's milspec model uses (MIL-HDBK-1797
first-order approximations, Yeager 1998 eq. 30-31): u along the mean wind, a first-order Gauss-Markov process of
time constant L_u / V_a; v across it, of time constant L_u / (2 V_a) (the integral scale of Dryden's lateral
spectrum). Discretized exactly (a = exp(-dt / tau)), so sigma and the correlation hold at any step; each process
starts at 0 (as JSBSim's). Each vehicle has its own processes: independent gusts, the pessimistic case for the
relative motion of a formation whose separations (30-60 m) are small against L_u (about 300 m at 300 m).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..scenario.model import WindModel

__all__ = ["LEVELS", "Intensity", "intensity", "DrydenGusts", "vehicle_seed", "KT", "FT"]

KT = 1852.0 / 3600.0
"""Metres per second per knot."""
FT = 0.3048
"""Metres per foot."""


class Level(NamedTuple):
    """A turbulence level: the wind at 20 ft [m/s] (low altitude) and the exceedance row of Fig. 7 (high)."""

    w20_mps: float
    poe_row: int


LEVELS = {"none": Level(0.0, 0), "light": Level(15.0 * KT, 3), "moderate": Level(30.0 * KT, 4),
          "severe": Level(45.0 * KT, 6)}
"""MIL-F-8785C's levels (FGWinds' table: windspeed_at_20ft_AGL-fps 25 / 50 / 75, severity 3 / 4 / 6)."""

_POE_ALT_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0, 80000.0)
_POE_FPS = (  # MIL-F-8785C Fig. 7 as FGWinds has it: rows 1..7 (exceedance 2e-1 .. 1e-6), sigma [ft/s]
    (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
)


class Intensity(NamedTuple):
    """Turbulence intensities [m/s] and scale lengths [m] at one altitude."""

    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u: float
    length_v: float
    length_w: float


def intensity(level: str, altitude_m: float) -> Intensity:
    """MIL-F-8785C's sigmas and scale lengths for ``level`` at ``altitude_m`` above the ground, as FGWinds."""
    lv = LEVELS[level]
    h = max(altitude_m / FT, 10.0)  # FGWinds clips the height at 10 ft
    w20 = lv.w20_mps / FT  # ft/s
    if lv.poe_row == 0:
        return Intensity(0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    if h <= 1000.0:
        s = 0.177 + 0.000823 * h
        sig_w = 0.1 * w20
        sig_u = sig_w / s**0.4
        l_u, l_w = h / s**1.2, h
    else:
        high = float(np.interp(h, _POE_ALT_FT, _POE_FPS[lv.poe_row - 1]))
        if h <= 2000.0:
            l_u = l_w = 1000.0 + (h - 1000.0) / 1000.0 * 750.0
            sig_u = sig_w = 0.1 * w20 + (h - 1000.0) / 1000.0 * (high - 0.1 * w20)
        else:
            l_u = l_w = 1750.0
            sig_u = sig_w = high
    return Intensity(sig_u * FT, sig_u * FT, sig_w * FT, l_u * FT, l_u * FT, l_w * FT)


def vehicle_seed(seed: int, vehicle: int) -> int:
    """The turbulence seed of vehicle ``vehicle`` in a flight of scenario seed ``seed``: a 31-bit integer (JSBSim's
    ``atmosphere/randomseed`` is an int), different per vehicle, and not the sensors' stream."""
    return int(np.random.SeedSequence([seed, vehicle, 0x57494E44]).generate_state(1)[0]) & 0x7FFFFFFF


class DrydenGusts:
    """Horizontal Dryden gusts (east, north) [m/s] of ``n`` vehicles in ``wind`` at ``altitude_m``, one
    generator per vehicle (``vehicle_seed(seed, i)``); ``step(dt, airspeeds)`` advances them one sampling time.

    u runs along the mean wind (north when there is none, as FGWinds' psiw), v across it."""

    def __init__(self, wind: WindModel, altitude_m: float, n: int, seed: int) -> None:
        self.level = intensity(wind.turbulence, altitude_m)
        self.rngs = [np.random.default_rng(vehicle_seed(seed, i)) for i in range(n)]
        psiw = math.atan2(wind.east, wind.north) if wind.north != 0.0 or wind.east != 0.0 else 0.0
        self._u_dir = np.array([math.sin(psiw), math.cos(psiw)])  # east, north of the u axis
        self._v_dir = np.array([math.cos(psiw), -math.sin(psiw)])  # u rotated 90 deg clockwise (to the right)
        self.uv = np.zeros((n, 2))
        """(n, 2) the current gusts along u and v [m/s]."""

    def gusts(self) -> NDArray[np.float64]:
        """(n, 2) the current gusts east, north [m/s]."""
        out: NDArray[np.float64] = self.uv[:, :1] * self._u_dir + self.uv[:, 1:] * self._v_dir
        return out

    def step(self, dt: float, airspeeds: NDArray[np.float64]) -> NDArray[np.float64]:
        """Advance every vehicle's gusts by dt [s] at its airspeed [m/s] (the time constants L / V_a); returns
        ``gusts()``."""
        lv = self.level
        v_a = np.maximum(np.asarray(airspeeds, dtype=np.float64), 1.0)
        for i, rng in enumerate(self.rngs):
            nu = rng.standard_normal(2)
            for j, (sigma, tau) in enumerate(((lv.sigma_u, lv.length_u / v_a[i]),
                                              (lv.sigma_v, 0.5 * lv.length_v / v_a[i]))):
                a = math.exp(-dt / tau)
                self.uv[i, j] = a * self.uv[i, j] + sigma * math.sqrt(1.0 - a * a) * nu[j]
        return self.gusts()
