"""Plausibility of passive measurements: which polar rows and own states a follower may use, and why not the others.

A polar array holds one row per other vehicle, [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s)];
a row with range and LOS both NaN was not measured (a dropout, or a vehicle beyond the sensor's range).
One implausible row (a LOS beyond pi, a range beyond the sensor's reach, ...) says nothing about the others,
so it is refused alone. The ROS follower node applies this rule to every polar message it receives; the
sensor emulator (core.world) never produces a row it refuses, so in-process and across processes the
followers fly the same rows.

``MeasurementGate`` adds what only physics and the previous measurement can tell (issue 10, item 1): a
range below a floor, rates beyond what two vehicles at V_max can do, a range or LOS that moved further
since the last measurement used than two vehicles at V_max can move it in the elapsed time, and an own
speed outside the envelope or speed and heading changes beyond what the follower's own u_max allows.
Noise is allowed for: each jump bound grows by ``noise_sigmas`` standard deviations of the difference of
two noisy values. The ROS follower node and ``core.simulator.run_scenario`` both put every measurement
through a gate before the controller (core.follower and its tracker are behind it, unchanged).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["REASONS", "NAV_REASONS", "RowCheck", "PlausibilityLimits", "MeasurementGate", "check_polar",
           "describe_row", "wrap_angle"]

REASONS: dict[str, str] = {
    "half_measured": "only one of range and LOS",
    "not_finite": "range or LOS infinite",
    "rate_not_finite": "a rate infinite",
    "range_not_positive": "range <= 0",
    "range_beyond_max": "range beyond the sensor's maximum",
    "los_beyond_pi": "LOS beyond pi",
    "range_below_floor": "range below the range floor",
    "rate_beyond_speeds": "a rate beyond what two vehicles at V_max can do",
    "range_jump": "range moved more than two vehicles at V_max can in the elapsed time",
    "los_jump": "LOS moved more than two vehicles at V_max can in the elapsed time",
}
"""Why a row is refused: code -> a few words (the code is what /diagnostics counts)."""

NAV_REASONS: dict[str, str] = {
    "speed_below_min": "own speed below the envelope",
    "speed_beyond_max": "own speed beyond the envelope",
    "speed_jump": "own speed changed more than u_max allows in the elapsed time",
    "heading_jump": "own heading turned more than u_max allows in the elapsed time",
}
"""Why an own state (nav) is refused: code -> a few words."""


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
    if a.ndim == 1 and all(abs(x) <= math.pi for x in a.tolist()):  # the common case, without numpy's overhead
        return a.copy()
    w = math.pi - np.mod(math.pi - a, 2.0 * math.pi)
    w = np.where(w <= -math.pi, w + 2.0 * math.pi, w)  # np.mod may round up to 2 pi
    return np.where(np.abs(a) <= math.pi, a, w)


def _row_reason(rho: float, lam: float, rd: float, ld: float, max_range: float, min_range: float,
                max_closing: float) -> str:
    """The first rule of ``check_polar`` one row breaks, '' if none (scalar: M is small, numpy per rule was
    most of a step's cost)."""
    nan_rho, nan_lam = math.isnan(rho), math.isnan(lam)
    if nan_rho and nan_lam:
        return ""
    if nan_rho != nan_lam:
        return "half_measured"
    if math.isinf(rho) or math.isinf(lam):
        return "not_finite"
    if math.isinf(rd) or math.isinf(ld):
        return "rate_not_finite"
    if rho <= 0.0:
        return "range_not_positive"
    if rho > max_range:
        return "range_beyond_max"
    if abs(lam) > math.pi:
        return "los_beyond_pi"
    if rho < min_range:
        return "range_below_floor"
    if abs(rd) > max_closing or abs(rho * ld) > max_closing:  # NaN rates compare False: not measured
        return "rate_beyond_speeds"
    return ""


def check_polar(polar: NDArray[np.float64], max_range: float = math.inf, min_range: float = 0.0,
                max_closing: float = math.inf) -> RowCheck:
    """Which rows of ``polar`` (M, 4) are usable; ``max_range`` [m] is the largest plausible range.

    Not measured (valid False, no reason): range and LOS both NaN. Refused: one of them NaN, either
    infinite, a rate infinite (a NaN rate is "not measured" and left to the caller), range <= 0,
    range > max_range, abs(LOS) > pi, range < ``min_range`` [m], abs(rho_dot) or rho abs(lambda_dot) beyond
    ``max_closing`` [m/s] (V_F + V_m). The first rule a row breaks, in that order, is its reason.
    """
    p = np.asarray(polar, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 4:
        msg = f"polar measurements of shape {p.shape}: must be (M, 4) [rho, lambda, rho_dot, lambda_dot]"
        raise ValueError(msg)
    rows = p.tolist()
    reasons = [_row_reason(rho, lam, rd, ld, max_range, min_range, max_closing) for rho, lam, rd, ld in rows]
    valid = np.array([not r and not (math.isnan(row[0]) and math.isnan(row[1])) for r, row in zip(reasons, rows)],
                     dtype=bool)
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
    if reason == "rate_beyond_speeds":
        return (f"{vehicle}: rates rho_dot = {float(polar[j, 2]):.6g} m/s, lambda_dot = {float(polar[j, 3]):.6g} rad/s "
                f"at range {rho:.6g} m: {REASONS[reason]}")
    return f"{vehicle}: {REASONS.get(reason, reason)} (range {rho:.6g} m, LOS {lam:.6g} rad)"


@dataclass(frozen=True)
class PlausibilityLimits:
    """What a measurement may say and how fast it may change; the defaults are the follower node's."""

    max_speed: float = 200.0
    """V_max [m/s]: no vehicle flies faster (the follower's ``max_speed_mps``); bounds own speed, rates, jumps."""
    min_speed: float = 1.0
    """An own speed below this [m/s] is refused: the vehicles fly forwards (the prediction's own speed floor)."""
    u_max: float = 2.0 * 9.81
    """The follower's own acceleration bound per axis [m/s^2] (Eq. 17): abs(dV) <= u_max dt,
    abs(dgamma) <= u_max dt / V."""
    min_range: float = 1.0
    """A range below this [m] is refused (the prediction's floor: no vehicle is measured inside another)."""
    max_range: float = math.inf
    """A range beyond this [m] is refused (the follower's ``max_range_m``)."""
    sigma_range: float = 0.0
    """Range noise [m, 1 sigma] of the sensor (the scenario's ``sensors.range_noise_m``)."""
    sigma_los: float = 0.0
    """LOS noise [rad, 1 sigma] (the scenario's ``sensors.los_noise_deg``)."""
    noise_sigmas: float = 6.0
    """A jump bound grows by this many sigma of the difference of two noisy values (sqrt 2 sigma)."""

    def __post_init__(self) -> None:
        for name in ("max_speed", "u_max", "min_range", "max_range", "noise_sigmas"):
            v = getattr(self, name)
            if not v > 0:
                msg = f"plausibility limit {name} = {v}: must be > 0"
                raise ValueError(msg)
        for name in ("min_speed", "sigma_range", "sigma_los"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                msg = f"plausibility limit {name} = {v}: must be finite and >= 0"
                raise ValueError(msg)
        if not self.min_speed < self.max_speed:
            msg = f"plausibility limit min_speed = {self.min_speed}: must be below max_speed = {self.max_speed}"
            raise ValueError(msg)

    @property
    def max_closing(self) -> float:
        """V_F + V_m at V_max [m/s]: the largest abs(rho_dot) and rho abs(lambda_dot)."""
        return 2.0 * self.max_speed

    @property
    def range_allowance(self) -> float:
        """Noise allowance [m] on a range difference."""
        return self.noise_sigmas * math.sqrt(2.0) * self.sigma_range

    @property
    def los_allowance(self) -> float:
        """Noise allowance [rad] on a LOS difference."""
        return self.noise_sigmas * math.sqrt(2.0) * self.sigma_los


def _angle_diff(a: float, b: float) -> float:
    """abs(a - b) wrapped into [0, pi] [rad] (``wrap_angle`` in scalar arithmetic: it runs per row per step)."""
    d = a - b
    if abs(d) <= math.pi:
        return abs(d)
    w = math.pi - (math.pi - d) % (2.0 * math.pi)
    if w <= -math.pi:
        w += 2.0 * math.pi
    return abs(w)


class MeasurementGate:
    """One follower's physical plausibility check, stateful: each measurement against the last one used.

    ``check_nav`` / ``check_rows`` judge a measurement of time t against what was ``commit``-ted (the
    measurement a step was flown with) before t; they change nothing, so many candidates of one step (a
    second writer on the topic) are judged against the same reference. A bound grows with the elapsed
    time, so after refusals (or dropouts) a true measurement is accepted again.
    """

    def __init__(self, limits: PlausibilityLimits, m: int) -> None:
        self.limits = limits
        self.m = m
        self._own: tuple[float, float, float] | None = None  # t, V, gamma of the last own state used
        self._rows: list[tuple[float, float, float] | None] = [None] * m  # per row: t, rho, lambda

    def check_nav(self, t: float, own: NDArray[np.float64]) -> str:
        """'' when the own state [V (m/s), gamma (rad)] at t [s] is plausible, else its NAV_REASONS code."""
        lim = self.limits
        v, g = float(own[0]), float(own[1])
        if not v >= lim.min_speed:
            return "speed_below_min"
        if v > lim.max_speed:
            return "speed_beyond_max"
        if self._own is not None and t > self._own[0]:
            t0, v0, g0 = self._own
            el = t - t0
            slack = 1e-9 + 1e-6 * el
            if abs(v - v0) > lim.u_max * el * (1.0 + 1e-6) + slack:
                return "speed_jump"
            if _angle_diff(g, g0) > lim.u_max * el / max(min(v, v0), 1e-9) * (1.0 + 1e-6) + slack:
                return "heading_jump"
        return ""

    def describe_nav(self, t: float, own: NDArray[np.float64], reason: str) -> str:
        """One line saying what the own state holds and why it is refused."""
        lim = self.limits
        v, g = float(own[0]), float(own[1])
        if reason == "speed_below_min":
            return f"nav speed {v:.6g} m/s: below min_speed = {lim.min_speed:g} m/s"
        if reason == "speed_beyond_max":
            return f"nav speed {v:.6g} m/s: beyond max_speed_mps = {lim.max_speed:g}"
        assert self._own is not None
        t0, v0, g0 = self._own
        if reason == "speed_jump":
            return (f"nav speed {v:.6g} m/s at t = {t:.2f} s after {v0:.6g} m/s at t = {t0:.2f} s: "
                    f"more than u_max = {lim.u_max:.3g} m/s^2 allows")
        return (f"nav heading {g:.6g} rad at t = {t:.2f} s after {g0:.6g} rad at t = {t0:.2f} s: "
                f"a turn beyond u_max / V")

    def check_rows(self, t: float, polar: NDArray[np.float64]) -> RowCheck:
        """``check_polar`` with the range floor and rate bounds, then each measured row against its last one used."""
        lim = self.limits
        p = np.asarray(polar, dtype=np.float64)
        base = check_polar(p, lim.max_range, lim.min_range, lim.max_closing)
        if p.shape[0] != self.m:
            msg = f"polar measurements of {p.shape[0]} vehicles: the gate was made for {self.m}"
            raise ValueError(msg)
        reasons = list(base.reasons)
        valid = base.valid.copy()
        for j, ok in enumerate(valid.tolist()):
            prev = self._rows[j]
            if not ok or prev is None or not t > prev[0]:
                continue
            t0, r0, l0 = prev
            el = t - t0
            rho, lam = float(p[j, 0]), float(p[j, 1])
            reach = lim.max_closing * el  # two vehicles at V_max, flying apart or together
            if abs(rho - r0) > reach + lim.range_allowance + 1e-9:
                reasons[j] = "range_jump"
            elif min(rho, r0) * _angle_diff(lam, l0) > reach + lim.range_allowance + min(rho, r0) * lim.los_allowance + 1e-9:
                reasons[j] = "los_jump"
            if reasons[j]:
                valid[j] = False
        return RowCheck(valid=valid, reasons=tuple(reasons))

    def describe(self, polar: NDArray[np.float64], j: int, reason: str, vehicle: str) -> str:
        """One line for a refused row (``describe_row``, with the previous value for a jump)."""
        if reason in ("range_jump", "los_jump") and self._rows[j] is not None:
            t0, r0, l0 = self._rows[j]  # type: ignore[misc]
            rho, lam = float(polar[j, 0]), float(polar[j, 1])
            return (f"{vehicle}: range {rho:.6g} m, LOS {lam:.6g} rad after {r0:.6g} m, {l0:.6g} rad at "
                    f"t = {t0:.2f} s: {REASONS[reason]} ({self.limits.max_speed:g} m/s)")
        return describe_row(polar, j, reason, vehicle, self.limits.max_range)

    def commit(self, t: float, own: NDArray[np.float64] | None, polar: NDArray[np.float64],
               valid: NDArray[np.bool_]) -> None:
        """The measurement a step at t was flown with: ``own`` None when it was predicted, rows where valid."""
        if own is not None:
            self._own = (t, float(own[0]), float(own[1]))
        for j in np.flatnonzero(valid):
            self._rows[j] = (t, float(polar[j, 0]), float(polar[j, 1]))
