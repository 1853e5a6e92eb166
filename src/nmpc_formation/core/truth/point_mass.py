"""The point-mass truth: the controller's own model (Eq. 1), RK4 with a zero-order hold on the commands; in wind,
flown relative to the moving air."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics import rk4_step
from ..scenario import Scenario
from ..scenario.model import WindModel
from .wind import DrydenGusts

__all__ = ["PointMassTruth", "WindPointMassTruth"]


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
    """The point mass in moving air (``wind:``): Eq. 1 flown relative to the air, the air carrying it.

    Each vehicle's air-relative state [V_a (airspeed), psi (heading, counter-clockwise from east)] follows the
    commands as Eq. 1's [V, gamma] do in still air (a_T changes the airspeed, a_N turns the air velocity): what an
    airframe's autopilot flies. Its position moves with the air velocity plus the wind: the steady wind and, with
    turbulence, the vehicle's Dryden gust (``wind.DrydenGusts``), held over each sampling time (the kinematic
    guidance model with wind of Beard & McLain, *Small Unmanned Aircraft*, ch. 9). ``states`` is the ground track
    [X, Y, V (ground speed), gamma (track angle)], what the other vehicles' sensors see; ``own()`` the air data
    [V_a, psi], what the vehicle measures of itself (docs/wind.md). ``initial`` rows are [X, Y, V_a, psi].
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
        self.gust = np.zeros((self.air.shape[0], 2))
        """(V, 2) each vehicle's gust east, north [m/s], held over the next step."""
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

    def _ground(self) -> NDArray[np.float64]:
        v = self.air[:, 2:3] * np.stack([np.cos(self.air[:, 3]), np.sin(self.air[:, 3])], axis=1)
        v = v + self.steady + self.gust
        return np.column_stack([self.air[:, 0], self.air[:, 1], np.hypot(v[:, 0], v[:, 1]),
                                np.arctan2(v[:, 1], v[:, 0])])

    def step(self, commands: NDArray[np.float64]) -> None:
        """Apply commands (V, 2) [a_T, a_N] (relative to the air) for one sampling time in the wind."""
        air = rk4_step(self.air, np.asarray(commands, dtype=np.float64), self.dt, self.substeps)
        air[:, 0:2] += (self.steady + self.gust) * self.dt
        self.air = air
        if self.gusts is not None:
            self.gust = self.gusts.step(self.dt, air[:, 2])
            self._gust_max = max(self._gust_max, float(np.max(np.hypot(self.gust[:, 0], self.gust[:, 1]))))
        self.k += 1
        self.states = self._ground()

    def own(self) -> NDArray[np.float64]:
        """(V, 2) [V_a (m/s), psi (rad)]: each vehicle's airspeed and heading (air data and AHRS)."""
        return self.air[:, 2:4].copy()

    def poses(self) -> None:
        """None: a point mass has no attitude (``states`` and ``own()`` are all of it)."""
        return None

    def summary(self) -> dict[str, object]:
        """The model and the air it flew in (the largest horizontal gust of any vehicle [m/s])."""
        return {"model": "point_mass", "wind": {"north_mps": self.wind.north, "east_mps": self.wind.east,
                                                "turbulence": self.wind.turbulence, "gust_max_mps": self._gust_max}}
