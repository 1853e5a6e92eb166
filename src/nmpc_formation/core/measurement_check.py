"""Per-row plausibility of passive polar measurements: which rows a follower may use, and why not the others.

A polar array holds one row per other vehicle, [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s)];
a row with range and LOS both NaN was not measured (a dropout, or a vehicle beyond the sensor's range).
One implausible row (a LOS beyond pi, a range beyond the sensor's reach, ...) says nothing about the others,
so it is refused alone. The ROS follower node applies this rule to every polar message it receives; the
sensor emulator (core.world) never produces a row it refuses, so in-process and across processes the
followers fly the same rows.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["REASONS", "RowCheck", "check_polar", "describe_row", "wrap_angle"]

REASONS: dict[str, str] = {
    "half_measured": "only one of range and LOS",
    "not_finite": "range or LOS infinite",
    "rate_not_finite": "a rate infinite",
    "range_not_positive": "range <= 0",
    "range_beyond_max": "range beyond the sensor's maximum",
    "los_beyond_pi": "LOS beyond pi",
}
"""Why a row is refused: code -> a few words (the code is what /diagnostics counts)."""


class RowCheck(NamedTuple):
    valid: NDArray[np.bool_]
    """(M,) rows measured and plausible."""
    reasons: tuple[str, ...]
    """(M,) per row the REASONS code it was refused for; '' for a row used or not measured."""

    @property
    def refused(self) -> list[int]:
        """Indices of the refused rows."""
        return [j for j, r in enumerate(self.reasons) if r]


def wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles [rad] wrapped into (-pi, pi]; a value already inside is returned bit for bit."""
    a = np.asarray(a, dtype=np.float64)
    w = math.pi - np.mod(math.pi - a, 2.0 * math.pi)
    w = np.where(w <= -math.pi, w + 2.0 * math.pi, w)  # np.mod may round up to 2 pi
    return np.where(np.abs(a) <= math.pi, a, w)


def check_polar(polar: NDArray[np.float64], max_range: float = math.inf) -> RowCheck:
    """Which rows of ``polar`` (M, 4) are usable; ``max_range`` [m] is the largest plausible range.

    Not measured (valid False, no reason): range and LOS both NaN. Refused: one of them NaN, either
    infinite, a rate infinite (a NaN rate is "not measured" and left to the caller), range <= 0,
    range > max_range, abs(LOS) > pi. The first rule a row breaks, in that order, is its reason.
    """
    p = np.asarray(polar, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 4:
        msg = f"polar measurements of shape {p.shape}: must be (M, 4) [rho, lambda, rho_dot, lambda_dot]"
        raise ValueError(msg)
    rho, lam = p[:, 0], p[:, 1]
    nan_rho, nan_lam = np.isnan(rho), np.isnan(lam)
    with np.errstate(invalid="ignore"):
        rules = [
            ("half_measured", nan_rho != nan_lam),
            ("not_finite", np.isinf(rho) | np.isinf(lam)),
            ("rate_not_finite", np.isinf(p[:, 2:]).any(axis=1)),
            ("range_not_positive", rho <= 0.0),
            ("range_beyond_max", rho > max_range),
            ("los_beyond_pi", np.abs(lam) > math.pi),
        ]
    reasons = [""] * p.shape[0]
    for code, broken in rules:
        for j in np.flatnonzero(broken):
            if not reasons[j]:
                reasons[j] = code
    valid = ~(nan_rho & nan_lam) & np.array([not r for r in reasons], dtype=bool)
    return RowCheck(valid=valid, reasons=tuple(reasons))


def describe_row(polar: NDArray[np.float64], j: int, reason: str, vehicle: str,
                 max_range: float = math.inf) -> str:
    """One line saying what row j (the measurement of ``vehicle``) holds and why it is refused."""
    rho, lam = float(polar[j, 0]), float(polar[j, 1])
    if reason == "range_beyond_max":
        return f"{vehicle}/range = {rho:.6g} m: beyond max_range_m = {max_range:g}"
    if reason == "los_beyond_pi":
        return f"{vehicle}/los = {lam:.6g} rad: beyond pi"
    if reason == "range_not_positive":
        return f"{vehicle}/range = {rho:.6g}: must be > 0 m"
    if reason == "half_measured":
        return f"{vehicle} has only one of range and LOS (range {rho:.6g}, LOS {lam:.6g})"
    if reason == "not_finite":
        return f"{vehicle}: infinite value (range {rho:.6g}, LOS {lam:.6g})"
    if reason == "rate_not_finite":
        return f"{vehicle}: infinite value in its rates ({float(polar[j, 2]):.6g}, {float(polar[j, 3]):.6g})"
    return f"{vehicle}: {REASONS.get(reason, reason)}"
