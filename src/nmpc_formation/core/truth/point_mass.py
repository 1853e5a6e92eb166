"""The point-mass truth: the controller's own model (Eq. 1), RK4 with a zero-order hold on the commands; in wind,
flown relative to the moving air."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..dynamics import rk4_step
from ..scenario import Scenario
from ..scenario.model import WindModel
from .wind import DrydenGusts

__all__ = ["PointMassTruth", "WindPointMassTruth", "GUST_RESPONSE_S"]

GUST_RESPONSE_S = 1.5
"""Time constant [s] with which a point mass's ground speed takes up the gust along its air velocity: the J3Cub's
behind its autopilot, fitted in moderate turbulence (docs/wind.md: gain 1.09 at 1.5 s, 1.13 at 2 s)."""


class PointMassTruth:
    """True states of every vehicle (V, 4) [X, Y, V, gamma], leader first; RK4 with zero-order hold.

    Takes any command instantly: (a_T, a_N) are the vehicle's accelerations, with no envelope and no lag.
    """

    def __init__(self, initial: NDArray[np.float64], dt: float, substeps: int = 1) -> None:
        self.states = np.array(initial, dtype=np.float64)
        self.dt = dt
        self.substeps = substeps
        self.k = 0

    @classmethod
    def from_scenario(cls, sc: Scenario) -> PointMassTruth:
        init = np.stack([sc.leader.initial] + [f.initial for f in sc.followers])
        return cls(init, sc.controller.dt, sc.truth_substeps)

    @property
    def t(self) -> float:
        return self.k * self.dt

    def step(self, commands: NDArray[np.float64]) -> None:
        """Apply commands (V, 2) [a_T, a_N] for one sampling time."""
        self.states = rk4_step(self.states, np.asarray(commands, dtype=np.float64), self.dt, self.substeps)
        self.k += 1

    def poses(self) -> None:
        """None: a point mass has no attitude, altitude or body rates (``states`` is all of it)."""
        return None

    def own(self) -> None:
        """None: in still air a vehicle's own [V, gamma] is its ground track, ``states[:, 2:4]``."""
        return None

    def summary(self) -> dict[str, object]:
        """What the truth has to say about the flight: nothing but its name (the point mass has no envelope)."""
        return {"model": "point_mass"}


class WindPointMassTruth:
    """The point mass in moving air (``wind:``): Eq. 1 flown relative to the air mass, the air carrying it.

    Each vehicle's air-relative state [V_a (airspeed), psi (heading, counter-clockwise from east)] follows the
    commands as Eq. 1's [V, gamma] do in still air (a_T changes the airspeed, a_N turns the air velocity): what an
    airframe's autopilot flies. Its position moves with that velocity plus the steady wind (the kinematic guidance
    model with wind of Beard & McLain, *Small Unmanned Aircraft*, ch. 9) and, with turbulence, plus the
    airframe's response to its Dryden gust (``wind.DrydenGusts``): the gust's component along the air velocity
    reaches the ground speed through a first-order lag of ``GUST_RESPONSE_S`` (an airspeed-holding autopilot gives
    the gust back as ground speed), the lateral one does not move the track (a wings-level airframe weathercocks into
    it; docs/wind.md measures both on the J3Cub). ``states`` is the ground track [X, Y, V (ground speed), gamma
    (track angle)], what the other vehicles' sensors see; ``own()`` [V, gamma] over the steady air mass, what the
    vehicle takes as its own (docs/wind.md). ``initial`` rows are [X, Y, V_a, psi].
    """

    def __init__(self, initial: NDArray[np.float64], dt: float, wind: WindModel, altitude_m: float, seed: int,
                 substeps: int = 1) -> None:
        self.air = np.array(initial, dtype=np.float64)
        self.dt = dt
        self.substeps = substeps
        self.k = 0
        self.wind = wind
        self.steady = np.array([wind.east, wind.north], dtype=np.float64)
        self.gusts = DrydenGusts(wind, altitude_m, self.air.shape[0], seed) if wind.turbulence != "none" else None
        self.gust_speed = np.zeros(self.air.shape[0])
        """(V,) each vehicle's ground speed over the air mass beyond its airspeed, from its gusts [m/s]."""
        self.states = self._ground()
        self._gust_max = 0.0

    @classmethod
    def from_scenario(cls, sc: Scenario, seed: int | None = None,
                      initial: NDArray[np.float64] | None = None) -> WindPointMassTruth:
        init = np.stack([sc.leader.initial] + [f.initial for f in sc.followers]) if initial is None else initial
        wind = sc.wind if sc.wind is not None else WindModel()
        return cls(init, sc.controller.dt, wind, sc.truth.altitude, sc.seed if seed is None else seed,
                   sc.truth_substeps)

    @property
    def t(self) -> float:
        return self.k * self.dt

    def _heading(self) -> NDArray[np.float64]:
        return np.stack([np.cos(self.air[:, 3]), np.sin(self.air[:, 3])], axis=1)

    def _ground(self) -> NDArray[np.float64]:
        v = (self.air[:, 2:3] + self.gust_speed[:, None]) * self._heading() + self.steady
        return np.column_stack([self.air[:, 0], self.air[:, 1], np.hypot(v[:, 0], v[:, 1]),
                                np.arctan2(v[:, 1], v[:, 0])])

    def step(self, commands: NDArray[np.float64]) -> None:
        """Apply commands (V, 2) [a_T, a_N] (relative to the air) for one sampling time in the wind; the wind and
        the gusts' ground speed are held over the step."""
        carried = self.steady + self.gust_speed[:, None] * self._heading()
        air = rk4_step(self.air, np.asarray(commands, dtype=np.float64), self.dt, self.substeps)
        air[:, 0:2] += carried * self.dt
        self.air = air
        if self.gusts is not None:
            along = np.sum(self.gusts.step(self.dt, air[:, 2]) * self._heading(), axis=1)
            a = math.exp(-self.dt / GUST_RESPONSE_S)
            self.gust_speed = a * self.gust_speed + (1.0 - a) * along
            self._gust_max = max(self._gust_max, float(np.max(np.abs(self.gusts.uv))))
        self.k += 1
        self.states = self._ground()

    def own(self) -> NDArray[np.float64]:
        """(V, 2) [V, gamma]: each vehicle's velocity over the steady air mass, its ground velocity (GNSS) minus the
        steady wind (its autopilot's wind estimate): the airspeed and heading, plus the gusts' ground speed."""
        return np.column_stack([self.air[:, 2] + self.gust_speed, self.air[:, 3]])

    def poses(self) -> None:
        """None: a point mass has no attitude (``states`` and ``own()`` are all of it)."""
        return None

    def summary(self) -> dict[str, object]:
        """The model and the air it flew in (the largest gust component of any vehicle [m/s])."""
        return {"model": "point_mass", "wind": {"north_mps": self.wind.north, "east_mps": self.wind.east,
                                                "turbulence": self.wind.turbulence, "gust_max_mps": self._gust_max}}
