"""Plausible garbage: sensor values that pass every per-message check (current stamps, finite, in range)
but that no flight can produce, given the true measurement of the step (issue 10, item 1).

``impossible_nav`` / ``impossible_polar`` draw, from a seeded generator, an own state or a polar array that
breaks one physical rule of core ``MeasurementGate`` (its ``NAV_REASONS`` / ``REASONS`` code is returned), by a
margin far beyond what the true motion between two steps of 0.1 s can change, so that the code does not
depend on where the true flight is.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["impossible_nav", "impossible_polar", "NAV_KINDS", "ROW_KINDS"]

NAV_KINDS = ("speed_below_min", "speed_jump", "heading_jump")
ROW_KINDS = ("range_below_floor", "range_jump", "los_jump", "rate_beyond_speeds")


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def impossible_nav(rng: np.random.Generator, speed: float, heading: float) -> tuple[float, float, str]:
    """(V [m/s], gamma [rad], reason) near the true own state ``speed``, ``heading`` (V within (0, 200] except
    for speed_below_min: 0, -1 or below 1 m/s)."""
    kind = NAV_KINDS[int(rng.integers(len(NAV_KINDS)))]
    if kind == "speed_below_min":
        return float(rng.choice([0.0, -1.0, float(rng.uniform(1e-300, 0.99))])), heading, kind
    if kind == "speed_jump":  # u_max dt = 1.96 m/s per step; 5-150 m/s off, kept inside (1, 200]
        v = speed + float(rng.choice([-1.0, 1.0])) * float(rng.uniform(5.0, 150.0))
        if not 1.0 < v <= 200.0:
            v = speed + 5.0 + float(rng.uniform(0.0, 100.0)) if v <= 1.0 else speed - 5.0
        return v, heading, kind
    return speed, _wrap(heading + float(rng.choice([-1.0, 1.0])) * float(rng.uniform(0.5, math.pi))), kind


def impossible_polar(rng: np.random.Generator, true_polar: NDArray[np.float64],
                     max_range: float = 10000.0) -> tuple[NDArray[np.float64], list[str]]:
    """A polar array (M, 4) with EVERY row impossible given the true rows (ranges >= 50 m assumed), and the
    reason per row: a range below 1 m (down to 1e-300), a range 60 m - 5 km off (one step allows 40 m at
    V_max = 200 m/s), a LOS 1 rad - pi off at the true range, rates beyond 400 m/s (up to 1e308)."""
    p = np.array(true_polar, dtype=np.float64)
    reasons = []
    for j in range(p.shape[0]):
        kind = ROW_KINDS[int(rng.integers(len(ROW_KINDS)))]
        if kind == "range_below_floor":
            p[j, 0] = float(rng.choice([1e-300, 1e-9, float(rng.uniform(1e-6, 0.99))]))
        elif kind == "range_jump":
            off = float(rng.uniform(60.0, 5000.0))
            p[j, 0] = p[j, 0] + off if p[j, 0] + off <= max_range else p[j, 0] - off
            if p[j, 0] < 1.0:
                p[j, 0] = true_polar[j, 0] + 60.0
        elif kind == "los_jump":
            p[j, 1] = _wrap(p[j, 1] + float(rng.choice([-1.0, 1.0])) * float(rng.uniform(1.0, math.pi)))
        else:
            p[j, 2] = float(rng.choice([-1.0, 1.0])) * float(rng.choice([401.0, 1e6, 1e308]))
        reasons.append(kind)
    return p, reasons
