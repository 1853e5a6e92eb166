"""One follower's guidance: passive measurements (+ optional intents) in, acceleration command out.

This is the whole onboard logic, shared by the in-process simulator and the ROS follower node, so
the two fly the same numbers. Information modes (paper Sec. 2-4):

* ``nmpcf``: the others' acceleration over the horizon comes from their intents (radio).
* ``nmpcf-m``: no radio; the acceleration is estimated from the prediction error (Eq. 29-31) and
  held over the horizon (Eq. 32), for the leader and the other followers alike.
* ``nmpcf-zero``: no radio and the others' acceleration is assumed zero (Sec. 4.1).
* ``auto``: an intent when one is fresh, the estimate otherwise (per vehicle, every step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .dynamics import other_motion_from_polar
from .estimator import AccelEstimator, RateEstimator
from .solver import NmpcSolver, Problem, SolveResult, SolverSettings

__all__ = ["Mode", "MODES", "Intent", "Measurement", "FollowerConfig", "FollowerOutput", "FollowerController",
           "align_intent"]

_FAR_AWAY = np.array([1.0e6, 0.0, 0.0, 0.0, 30.0, 0.0])
"""Prediction row of a vehicle that is not seen: far outside every collision radius, not moving."""

Mode = Literal["nmpcf", "nmpcf-m", "nmpcf-zero", "auto"]
MODES: tuple[str, ...] = ("nmpcf", "nmpcf-m", "nmpcf-zero", "auto")


@dataclass(frozen=True)
class Intent:
    """Planned [a_T, a_N] of a vehicle (n, 2) [m/s^2] at t0, t0 + dt, ... [s]."""

    t0: float
    dt: float
    accel: NDArray[np.float64]


def align_intent(intent: Intent, t: float, n: int) -> NDArray[np.float64]:
    """The intent's accelerations (n, 2) for t, t + dt, ...; shifted by its age, padded with its last entry."""
    shift = int(round((t - intent.t0) / intent.dt))
    idx = np.clip(np.arange(n) + max(shift, 0), 0, intent.accel.shape[0] - 1)
    return intent.accel[idx]


@dataclass
class Measurement:
    """What a follower senses at time t: own motion and polar measurements of M other vehicles."""

    t: float
    own: NDArray[np.float64]
    """(2,) [V_F (m/s), gamma_F (rad)] from the onboard navigation sensor."""
    polar: NDArray[np.float64]
    """(M, 4) [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s)]; rates NaN when not measured."""
    valid: NDArray[np.bool_]
    """(M,) which rows were measured this step."""


@dataclass(frozen=True)
class FollowerConfig:
    name: str
    others: tuple[str, ...]
    """Names of the other vehicles, the leader first."""
    mode: Mode = "nmpcf-m"
    solver: SolverSettings = field(default_factory=SolverSettings)
    rates: Literal["measured", "estimated"] = "measured"
    sigma_range: float = 1.0
    """Range noise the rate filter assumes [m] (rates='estimated')."""
    sigma_los: float = math.radians(0.5)
    """LOS noise the rate filter assumes [rad] (rates='estimated')."""
    estimator_gain: float = 1.0
    """Gain of the acceleration estimate (1: the paper's Eq. 30; < 1 low-pass for noisy sensors)."""
    accel_limit: float = 3.0 * 9.81
    """Largest acceleration magnitude an estimate or intent may claim [m/s^2]."""
    robust_intents: bool = True
    """In the collision terms, predict every other follower flown by its intent AND by its estimated
    acceleration (two rows), so that simultaneous replanning cannot make both expect the other to give way."""
    lost_timeout: float = 1.0
    """A vehicle unmeasured for longer than this [s] is lost: dropped from the prediction; a lost leader
    puts the follower in its safe behaviour (no formation term: hold speed and heading, avoid the rest)."""


@dataclass
class FollowerOutput:
    command: NDArray[np.float64]
    """(2,) [a_T, a_N] to apply now [m/s^2]."""
    intent: Intent
    """This follower's own planned inputs over the horizon (for the others in full information)."""
    result: SolveResult
    accel_used: NDArray[np.float64]
    """(M, 2) the others' acceleration assumed at the first horizon step."""
    sources: tuple[str, ...]
    """Per other vehicle: 'intent', 'estimate' or 'zero'."""
    estimate: NDArray[np.float64]
    """(M, 2) the current prediction-error estimate of the others' acceleration."""
    lost: tuple[str, ...] = ()
    """Vehicles unmeasured for longer than the lost timeout (or never measured)."""
    leader_lost: bool = False
    """True while the follower is in its safe behaviour (no leader measurement)."""


class FollowerController:
    """Stateful onboard guidance of one follower; call ``step`` once per sampling time."""

    def __init__(self, config: FollowerConfig) -> None:
        self.config = config
        s = config.solver
        self.solver = NmpcSolver(s)
        m = len(config.others)
        self.estimator = AccelEstimator(m, s.dt, config.accel_limit, config.estimator_gain)
        self.rates = RateEstimator(s.dt, config.sigma_range, config.sigma_los) if config.rates == "estimated" else None
        self._last_pred = np.tile(_FAR_AWAY, (m, 1))  # (M, 6) dead-reckoned states for step k+1
        self._last_seen = np.full(m, -math.inf)  # time [s] each vehicle was last measured
        self._last_cmd_xy = np.zeros(2)

    def _initial_states(self, meas: Measurement) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """(M, 6) prediction initial states, which rows were measured, which vehicles are lost."""
        polar = np.array(meas.polar, dtype=np.float64)
        valid = np.array(meas.valid, dtype=bool)
        if self.rates is not None:
            valid &= np.all(np.isfinite(polar[:, :2]), axis=1)
            polar = self.rates.step(polar[:, 0], polar[:, 1], valid, self._last_cmd_xy)
        valid &= np.all(np.isfinite(polar), axis=1)
        motion = other_motion_from_polar(float(meas.own[0]), float(meas.own[1]), np.where(valid[:, None], polar, 1.0))
        init = np.where(valid[:, None], np.concatenate([polar, motion], axis=1), self._last_pred)
        self._last_seen[valid] = meas.t
        lost = meas.t - self._last_seen > self.config.lost_timeout + 1e-9
        init[lost] = _FAR_AWAY  # out of every collision term
        return init, valid, lost

    def step(self, meas: Measurement, rho_d: float, theta_d: float,
             intents: dict[str, Intent] | None = None) -> FollowerOutput:
        """Solve NMPCF at time meas.t for the slot (rho_d [m], theta_d [rad]); intents by vehicle name."""
        cfg = self.config
        n = cfg.solver.horizon
        init, valid, lost = self._initial_states(meas)
        estimate = self.estimator.update(init[:, :4], valid)
        accel = np.zeros((n, len(cfg.others), 2))
        sources = []
        intents = intents or {}
        for j, name in enumerate(cfg.others):
            intent = intents.get(name)
            if cfg.mode in ("nmpcf", "auto") and intent is not None:
                accel[:, j] = align_intent(intent, meas.t, n)
                sources.append("intent")
            elif cfg.mode in ("nmpcf", "nmpcf-zero"):  # NMPCF without its intent assumes zero (Sec. 4.1)
                sources.append("zero")
            else:
                accel[:, j] = estimate[j]
                sources.append("estimate")
        own = np.asarray(meas.own, dtype=np.float64)
        accel[:, lost] = 0.0
        m = len(cfg.others)
        shadow = [j for j in range(1, m) if sources[j] == "intent" and cfg.robust_intents and not lost[j]]
        others, acc_all = init, accel
        if shadow:  # the same follower once more, flying on as its estimate says: robust to its replanning
            others = np.concatenate([init, init[shadow]])
            acc_all = np.concatenate([accel, np.broadcast_to(estimate[shadow], (n, len(shadow), 2))], axis=1)
        result = self.solver.solve(Problem(own=own, others=others, accel=acc_all, rho_d=rho_d, theta_d=theta_d,
                                           track=not bool(lost[0])))
        pred_next = result.other_states[1, :m]
        self.estimator.record_prediction(init, pred_next, accel[0], valid)
        self._last_pred = np.where(lost[:, None], _FAR_AWAY, pred_next)
        cmd = result.inputs[0].copy()
        g = float(own[1])
        self._last_cmd_xy = np.array([cmd[0] * math.cos(g) - cmd[1] * math.sin(g),
                                      cmd[0] * math.sin(g) + cmd[1] * math.cos(g)])
        return FollowerOutput(command=cmd, intent=Intent(meas.t, cfg.solver.dt, result.inputs.copy()),
                              result=result, accel_used=accel[0].copy(), sources=tuple(sources),
                              estimate=estimate.copy(),
                              lost=tuple(n for n, gone in zip(cfg.others, lost) if gone), leader_lost=bool(lost[0]))
