"""Sensing as it is: late, rate-limited polar measurements whose range noise grows with range (docs/sensing.md).

The sensor's side (``SensorSchedule``): a polar measurement is captured on the steps of its own rate
(``sensors.rate_hz``: every ``period`` steps, step 0 first) and delivered ``delay = ceil(latency_s / dt)`` steps
later, stamped with its capture time; the own nav (speed, heading) is not delayed. Its range noise is
``range_sigma``: sigma_0 max(1, rho / rho_ref)^p.

The follower's side (``OwnHistory``): the own speed, heading and command of every step it solved, so that a
tracking filter kept at a measurement's capture time can be predicted forward over the latency with the commands
really flown (``advance``).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .scenario.model import SensorModel

__all__ = ["range_sigma", "SensorSchedule", "OwnHistory", "Predictor"]


def range_sigma(model: SensorModel, rho: NDArray[np.float64]) -> NDArray[np.float64] | float:
    """1-sigma range noise [m] at ranges ``rho`` [m]: ``range_noise`` (constant: the float itself), or with
    ``range_noise_ref`` range_noise max(1, rho / range_noise_ref)^range_noise_exponent (NaN range: sigma_0)."""
    if model.range_noise_ref is None:
        return model.range_noise
    r = np.nan_to_num(np.asarray(rho, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    return model.range_noise * np.maximum(r / model.range_noise_ref, 1.0) ** model.range_noise_exponent


class SensorSchedule:
    """When polar measurements are captured and delivered, in whole steps of ``dt`` [s]."""

    def __init__(self, model: SensorModel, dt: float) -> None:
        self.dt = dt
        self.delay = max(int(math.ceil(model.latency_s / dt - 1e-9)), 0)
        """Steps from capture to delivery."""
        self.period = 1 if model.rate_hz is None else max(int(round(1.0 / (model.rate_hz * dt))), 1)
        """Steps between captures."""

    @property
    def ideal(self) -> bool:
        """Captured every step and delivered in the same step (the sensors as they always were)."""
        return self.delay == 0 and self.period == 1

    def captures(self, k: int) -> bool:
        """Whether a polar measurement is captured at step ``k``."""
        return k >= 0 and k % self.period == 0

    def delivered(self, k: int) -> int | None:
        """The capture step whose measurement is delivered at step ``k`` (None: none)."""
        j = k - self.delay
        return j if self.captures(j) else None


class Predictor(Protocol):
    """What ``OwnHistory.advance`` drives: a filter predicted over steps with own state and command held."""

    def predict(self, v_f: float, gamma_f: float, u: NDArray[np.float64], steps: int = 1) -> None: ...


class OwnHistory:
    """The own speed [m/s], heading [rad] and command [a_T, a_N] [m/s^2] of the steps a follower solved, by time [s].

    ``keep`` entries at most (the oldest goes): enough to cover the latency and the capture period."""

    def __init__(self, dt: float, keep: int) -> None:
        self.dt = dt
        self.entries: deque[tuple[float, float, float, NDArray[np.float64]]] = deque(maxlen=max(keep, 2))

    def record(self, t: float, v: float, gamma: float, u: NDArray[np.float64]) -> None:
        """Step at time ``t`` flew command ``u`` from own state (v, gamma)."""
        self.entries.append((t, v, gamma, u))

    def last(self) -> tuple[float, float, float, NDArray[np.float64]] | None:
        """The latest step recorded (t, v, gamma, u), None before the first."""
        return self.entries[-1] if self.entries else None

    def replace_last_input(self, u: NDArray[np.float64]) -> None:
        """The latest step flew ``u`` after all (what the airframe did, known one step later)."""
        t, v, gamma, _ = self.entries[-1]
        self.entries[-1] = (t, v, gamma, u)

    def advance(self, filt: Predictor, t_from: float, t_to: float) -> None:
        """Predict ``filt`` from time ``t_from`` to ``t_to`` [s]: each stretch with the own state and command of the
        latest step solved at or before its start (the earliest known before any), in one call per stretch."""
        eps = 1e-9
        t = t_from
        entries = self.entries
        total = 0  # at most 100 steps in all, as a filter is predicted over a gap (a stalled run)
        while entries and t < t_to - eps and total < 100:
            i = len(entries) - 1  # the latest entry at or before t (searched from the newest: it is near)
            while i > 0 and entries[i][0] > t + eps:
                i -= 1
            e = entries[i]
            nxt = entries[i + 1][0] if i + 1 < len(entries) and entries[i + 1][0] > t + eps else None
            if e[0] > t + eps:  # none at or before t: the earliest known, up to the next
                nxt = e[0]
            end = t_to if nxt is None else min(nxt, t_to)
            steps = int(min(max(round((end - t) / self.dt), 1), 100 - total))
            filt.predict(e[1], e[2], e[3], steps)
            t += steps * self.dt
            total += steps
