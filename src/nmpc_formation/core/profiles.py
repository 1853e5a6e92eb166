"""Acceleration profiles of a scripted vehicle (the leader): Eq. 37 and its family, constant, piecewise."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["AxisProfile", "Constant", "DampedSine", "PiecewiseConstant", "AccelProfile"]


class AxisProfile(Protocol):
    """One acceleration axis as a function of time."""

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Acceleration [m/s^2] at times t [s] (any shape)."""
        ...


@dataclass(frozen=True)
class Constant:
    value: float = 0.0

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full(np.shape(t), self.value, dtype=np.float64)


@dataclass(frozen=True)
class DampedSine:
    """c + A exp(-t/tau) sin(omega t + phi); tau = inf gives an undamped sine (Eq. 37's family)."""

    c: float = 0.0
    amplitude: float = 0.0
    tau: float = math.inf
    omega: float = 1.0
    phi: float = 0.0

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=np.float64)
        decay = np.exp(-t / self.tau) if math.isfinite(self.tau) else 1.0
        return self.c + self.amplitude * decay * np.sin(self.omega * t + self.phi)


@dataclass(frozen=True)
class PiecewiseConstant:
    """values[i] from times[i] on (times strictly increasing, times[0] = 0); values[0] before."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        idx = np.searchsorted(np.asarray(self.times), np.asarray(t, dtype=np.float64), side="right") - 1
        return np.asarray(self.values, dtype=np.float64)[np.clip(idx, 0, len(self.values) - 1)]


@dataclass(frozen=True)
class AccelProfile:
    """Tangential and normal acceleration of a vehicle over time."""

    tangential: AxisProfile
    normal: AxisProfile

    def at(self, t: float) -> NDArray[np.float64]:
        """[a_T, a_N] (2,) at time t [s]."""
        return np.array([float(self.tangential(np.array(t))), float(self.normal(np.array(t)))])

    def horizon(self, t0: float, dt: float, n: int) -> NDArray[np.float64]:
        """(n, 2) accelerations at t0 + i dt, i = 0..n-1 (the intent over the horizon)."""
        ts: NDArray[np.float64] = t0 + dt * np.arange(n, dtype=np.float64)
        return np.stack([self.tangential(ts), self.normal(ts)], axis=-1)
