"""One follower's guidance: passive measurements (+ optional intents) in, acceleration command out.

This is the whole onboard logic, shared by the in-process simulator and the ROS follower node, so
the two fly the same numbers. Information modes (paper Sec. 2-4):

* ``nmpcf``: the others' acceleration over the horizon comes from their intents (radio).
* ``nmpcf-m``: no radio; the acceleration is estimated from the measurements, for the leader and the
  other followers alike: by default by the tracking filter of ``core.tracker`` (which reproduces
  Eq. 29-31 with ideal sensors), or by Eq. 29-31 as printed (``estimator='paper'``); over the horizon
  it is held (Eq. 32) or decays with the manoeuvre time constant ``maneuver_tau``.
* ``nmpcf-zero``: no radio and the others' acceleration is assumed zero (Sec. 4.1).
* ``auto``: an intent when one is fresh, the estimate otherwise (per vehicle, every step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .dynamics import other_motion_from_polar
from .estimator import AccelEstimator, RateEstimator
from .offset_free import achieved_accel
from .safety_filter import SafetyFilter, SafetyStatus, safety_parts
from .sensing import OwnHistory
from .solver import NmpcSolver, Problem, SolveResult, SolverSettings
from .teammate_monitor import TeammateMonitor
from .tracker import PolarTracker, TrackerSettings
from .tracks import FAR_AWAY as _FAR_AWAY
from .tracks import Tracks

__all__ = ["Mode", "MODES", "Intent", "Measurement", "FollowerConfig", "FollowerOutput", "FollowerController",
           "align_intent"]

Mode = Literal["nmpcf", "nmpcf-m", "nmpcf-zero", "auto"]
MODES: tuple[str, ...] = ("nmpcf", "nmpcf-m", "nmpcf-zero", "auto")
Estimator = Literal["ekf", "paper"]
ESTIMATORS: tuple[str, ...] = ("ekf", "paper")


@dataclass(frozen=True)
class Intent:
    """Planned [a_T, a_N] of a vehicle (n, 2) [m/s^2] at t0, t0 + dt, ... [s]."""

    t0: float
    dt: float
    accel: NDArray[np.float64]


def align_intent(intent: Intent, t: float, n: int) -> NDArray[np.float64]:
    """The intent's accelerations (n, 2) for t, t + dt, ...; shifted by its age, padded with its last entry."""
    shift = max(int(round((t - intent.t0) / intent.dt)), 0)
    a = intent.accel
    part = a[shift:shift + n]  # (slices and a repeat, not clip and fancy indexing: 1-3 us against 12)
    if part.shape[0] == n:
        return part
    return np.concatenate((part, np.repeat(a[-1:], n - part.shape[0], axis=0)))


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
    polar_t: float | None = None
    """Capture time [s] of ``polar`` (its stamp; None: t, captured now): a late measurement (``sensors.latency_s``)."""
    fresh: bool = True
    """False: no polar measurement arrived this step (``sensors.rate_hz``; polar NaN, valid False): predict only."""


@dataclass(frozen=True)
class FollowerConfig:
    name: str
    others: tuple[str, ...]
    """Names of the other vehicles, the leader first."""
    teammates: int | None = None
    """How many of ``others`` fly the formation (the leader and the other followers, first); the rest are
    intruders. None: all of them (the safety filter's ``safety_teammate_accel_max``)."""
    mode: Mode = "nmpcf-m"
    solver: SolverSettings = field(default_factory=SolverSettings)
    rates: Literal["measured", "estimated"] = "measured"
    sigma_range: float = 1.0
    """1-sigma range noise the filters assume [m]: the sensor's (0 for an ideal one, which the EKF then trusts)."""
    sigma_los: float = math.radians(0.5)
    """1-sigma LOS noise the filters assume [rad]."""
    estimator: Estimator = "ekf"
    """'ekf': the tracking filter (core.tracker); 'paper': Eq. 29-31 as printed, with the rate filter
    ``RateEstimator`` when rates are not measured."""
    estimator_gain: float = 1.0
    """Gain of the 'paper' estimate (1: Eq. 30; < 1 low-pass for noisy sensors)."""
    jerk_psd: float = 1.0
    """'ekf': density of the other vehicles' acceleration random walk [m^2/s^5]."""
    maneuver_jerk_psd: float = 30.0
    """'ekf': jerk density of the IMM's manoeuvring model [m^2/s^5] (0: a single filter, core.tracker)."""
    others_maneuver_jerk_psd: float | None = None
    """'ekf': the same for every track but the leader's [m^2/s^5] (None: ``maneuver_jerk_psd``): a teammate or an
    intruder flying bang-bang 2 g at close range outruns a 30 m^2/s^5 model (docs/safety_filter.md)."""
    maneuver_tau: float = 10.0
    """Time constant [s] with which an estimated acceleration decays over the horizon (inf: held, Eq. 32); with the
    solver's ``offset_free`` the estimate is held whatever this is (``core.offset_free``)."""
    others_maneuver_tau: float | None = None
    """The decay time constant [s] of every other vehicle's but the leader's estimated acceleration (None:
    ``maneuver_tau``). Their predictions enter only the collision terms; the leader's is the slot's reference."""
    margin_sigmas: float = 3.0
    """'ekf': the collision radius around each vehicle grows by this many sigma of its position estimate."""
    accel_limit: float = 3.0 * 9.81
    """Largest acceleration magnitude an estimate or intent may claim [m/s^2]."""
    robust_intents: bool = True
    """In the collision terms, predict every other follower flown by its intent AND by its estimated
    acceleration (two rows), so that simultaneous replanning cannot make both expect the other to give way."""
    robust_estimates: bool = True
    """Without intents, predict every other follower flown by its estimated acceleration AND straight on at
    its estimated velocity (two rows): a follower seen turning away may stop turning."""
    lost_timeout: float = 1.0
    """A vehicle unmeasured for longer than this [s] is lost: dropped from the prediction; a lost leader
    puts the follower in its safe behaviour (no formation term: hold speed and heading, avoid the rest)."""
    intent_max_age: float = math.inf
    """The oldest intent [s] (t - its stamp t0) still used (scenario communication.intent_max_age_s)."""
    range_noise_ref: float | None = None
    """'ekf': the range noise the filters assume grows beyond this range [m] as the sensor's
    (``sensors.range_noise_ref_m``: sigma_range max(1, rho / ref)^range_noise_exponent; None: constant)."""
    range_noise_exponent: float = 2.0
    """'ekf': the exponent of that growth (``sensors.range_noise_exponent``)."""
    sensor_period: float = 0.0
    """Capture period of the polar measurements [s] (``sensors.rate_hz``; 0: every step): a vehicle is lost only after
    max(lost_timeout, 3 periods) without a measurement arriving, so that a slow sensor's dropouts do not restart
    tracks that a fast one's would not."""
    latency_compensation: bool = True
    """'ekf': a late measurement (``Measurement.polar_t`` < t) updates the filter at its capture time and the filter
    is predicted forward to t with the own commands flown since (core.sensing); False: used as if taken at t."""
    intent_fade: float = 0.0
    """auto: the intent's share in a vehicle's predicted acceleration falls linearly from 1 (age intent_max_age -
    intent_fade) to 0 (one step past intent_max_age) and rises back at the same rate, dt / (intent_fade + dt) per
    step, the rest being the estimate: the switch between intent and estimate is bumpless both ways (0: a hard
    switch)."""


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
    position_sigma: NDArray[np.float64] | None = None
    """(M,) 1-sigma of each other vehicle's estimated position [m] ('ekf'; None for 'paper')."""
    margin: NDArray[np.float64] | None = None
    """(M,) extra collision radius used for each other vehicle this step [m]."""
    safety: SafetyStatus | None = None
    """What the safety filter did to this step's command (None: the filter is off)."""
    safety_interventions: int = 0
    """Steps so far whose command the safety filter changed."""
    safety_infeasible: int = 0
    """Steps so far where no command kept the filter's barrier (its best effort was flown)."""
    safety_raised: int = 0
    """Steps so far at which a teammate seen flying harder than ``safety_teammate_accel_max`` had the others' bound
    (``core.teammate_monitor``; 0 without a teammate bound)."""


class FollowerController:
    """Stateful onboard guidance of one follower; call ``step`` once per sampling time."""

    def __init__(self, config: FollowerConfig) -> None:
        self.config = config
        s = config.solver
        self.solver = NmpcSolver(s)
        m = len(config.others)
        if config.estimator not in ESTIMATORS:
            msg = f"estimator {config.estimator!r}: must be one of {', '.join(ESTIMATORS)}"
            raise ValueError(msg)
        others_tau = config.maneuver_tau if config.others_maneuver_tau is None else config.others_maneuver_tau
        if not config.maneuver_tau > 0 or not others_tau > 0 or not config.margin_sigmas >= 0:
            msg = (f"maneuver_tau {config.maneuver_tau!r} s and others_maneuver_tau {others_tau!r} s must be > 0 "
                   f"and margin_sigmas {config.margin_sigmas!r} >= 0")
            raise ValueError(msg)
        self.tracker: PolarTracker | None = None
        self._history = OwnHistory(s.dt, int(math.ceil(12.0 / s.dt)) + 2)  # the own inputs over the latest 12 s
        self.tracks: Tracks | None = None
        """'ekf': the others' tracks as the NMPC and the safety filter get them each step (core.tracks)."""
        if config.estimator == "ekf":
            measured = config.rates == "measured"
            self.tracker = PolarTracker(m, TrackerSettings(
                dt=s.dt, sigma_range=config.sigma_range, sigma_los=config.sigma_los, rates_measured=measured,
                jerk_psd=config.jerk_psd, maneuver_jerk_psd=config.maneuver_jerk_psd,
                others_maneuver_jerk_psd=config.others_maneuver_jerk_psd, v_min=s.v_min, rho_min=s.rho_min,
                range_noise_ref=config.range_noise_ref, range_noise_exponent=config.range_noise_exponent))
            self.tracks = Tracks(self.tracker, self._history, config.lost_timeout, config.sensor_period,
                                 config.latency_compensation)
        self.estimator = AccelEstimator(m, s.dt, config.accel_limit, config.estimator_gain)
        paper_rates = config.rates == "estimated" and config.estimator == "paper"  # the EKF estimates its own rates
        self.rates = RateEstimator(s.dt, config.sigma_range, config.sigma_los) if paper_rates else None
        self._last_pred = np.tile(_FAR_AWAY, (m, 1))  # (M, 6) dead-reckoned states for step k+1
        self._last_seen = np.full(m, -math.inf)  # 'paper': time [s] each vehicle was last measured
        self._last_cmd_xy = np.zeros(2)
        self._prev: tuple[float, float, float, NDArray[np.float64]] | None = None  # t, V_F, gamma_F, command
        self._sent: list[list[float]] = []  # the last commands flown, with a command delay (oldest first)
        self._flown: NDArray[np.float64] | None = np.zeros(2) if s.lagged else None
        """With an airframe lag: the acceleration the airframe flies [a_T, a_N] (the lag's state, from the commands
        flown; the tracker's own input)."""
        self._share = np.ones(m)  # auto: each vehicle's intent share of the last step (core.radio's bumpless switch)
        self.safety: SafetyFilter | None = None
        self.safety_bounds: NDArray[np.float64] | None = None
        """(M,) the filter's bound on each other vehicle [m/s^2] (None: all at ``safety_other_accel_max``)."""
        self.monitor: TeammateMonitor | None = None
        """Raises a teammate seen flying harder than its bound to the others' (None without a teammate bound)."""
        if s.safety_filter:
            self.safety, self.safety_bounds, self.monitor = safety_parts(
                s, m, m if config.teammates is None else config.teammates)
        self.safety_interventions = 0
        """Steps whose command the safety filter changed."""
        self.safety_infeasible = 0
        """Steps where no command kept the filter's barrier."""
        decay = [np.exp(-(0.0 if math.isinf(tau) or s.offset_free else s.dt / tau) * np.arange(s.horizon))
                 for tau in (config.maneuver_tau, others_tau)]
        self._decay = np.stack([decay[0]] + [decay[1]] * (m - 1), axis=1)
        """(N, M) each vehicle's estimate's share at step i (the leader's column first)."""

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

    def _track(self, meas: Measurement) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_],
                                                  NDArray[np.float64], NDArray[np.float64]]:
        """'ekf': (M, 6) initial states, rows measured (and not gated), lost vehicles, (M, 2) estimate,
        (M,) position sigma [m]."""
        assert self.tracks is not None
        last = self._history.last()
        if self.config.solver.offset_free and last is not None and meas.t > last[0] + 1e-9:
            t0, v0, g0, u0 = last  # what the airframe flew over the last step, not what was asked (core.offset_free)
            self._history.replace_last_input(achieved_accel(v0, g0, float(meas.own[0]), float(meas.own[1]),
                                                            meas.t - t0, u0))
        return self.tracks.update(meas)

    @property
    def stale_measurements(self) -> int:
        """Measurements whose stamp was not newer than the filter's newest: refused (never reordered)."""
        return 0 if self.tracks is None else self.tracks.stale  # ('paper': no tracks, none refused)

    @property
    def _track_t(self) -> float | None:
        """The capture time [s] the tracker is at (None: no measurement yet, or no tracker)."""
        return None if self.tracks is None else self.tracks.t

    @property
    def _now(self) -> PolarTracker | None:
        """The tracker as the solver saw it this step (a copy predicted on, when late); None without one."""
        return None if self.tracks is None else self.tracks.now

    def _shares(self, t: float, got: Sequence[Intent | None]) -> list[float]:
        """auto: each vehicle's intent share at time ``t`` [s]: (intent_max_age + dt - age) / (intent_fade + dt)
        within [0, 1] (0 without an intent: used while age <= intent_max_age), rising at most dt / (intent_fade + dt)
        per step."""
        cfg = self.config
        dt = cfg.solver.dt
        window = cfg.intent_fade + dt  # share dt / window at age intent_max_age, 0 one step later
        out = []
        for j, g in enumerate(got):
            target = 0.0 if g is None else min(max((cfg.intent_max_age + dt - (t - g.t0)) / window, 0.0), 1.0)
            if target < 1e-9:  # (the rounding of t - t0: an intent one step too old is not used)
                target = 0.0
            out.append(min(target, float(self._share[j]) + dt / window))
        self._share[:] = out
        return out

    def step(self, meas: Measurement, rho_d: float, theta_d: float,
             intents: dict[str, Intent] | None = None) -> FollowerOutput:
        """Solve NMPCF at time meas.t for the slot (rho_d [m], theta_d [rad]); intents by vehicle name."""
        cfg = self.config
        n = cfg.solver.horizon
        sigma: NDArray[np.float64] | None = None
        if self.tracker is not None:
            init, valid, lost, estimate, sigma = self._track(meas)
        else:
            init, valid, lost = self._initial_states(meas)
            estimate = self.estimator.update(init[:, :4], valid)
        m = len(cfg.others)
        accel = np.zeros((n, m, 2))  # a lost vehicle's rows stay 0
        intents = intents or {}
        got = [intents.get(name) for name in cfg.others] if cfg.mode in ("nmpcf", "auto") else [None] * m
        shares = self._shares(meas.t, got) if cfg.mode == "auto" else [0.0 if g is None else 1.0 for g in got]
        got = [g if w > 0.0 else None for g, w in zip(got, shares)]
        without = "zero" if cfg.mode in ("nmpcf", "nmpcf-zero") else "estimate"  # NMPCF assumes zero (Sec. 4.1)
        sources = ["intent" if g is not None else without for g in got]
        lost_rows = lost.tolist()
        for j, intent in enumerate(got):
            if intent is not None and not lost_rows[j]:
                accel[:, j] = align_intent(intent, meas.t, n)
        est = [j for j in range(m) if sources[j] == "estimate" and not lost_rows[j]]
        if est:  # (one product for all of them: 16 vehicles a row at a time took 86 us of a 600 us step)
            accel[:, est] = estimate[est][None] * self._decay[:, est, None]
        fading = [j for j in range(m) if 0.0 < shares[j] < 1.0 and not lost_rows[j]]
        if fading:  # auto, an intent ageing out or coming back: its share, the rest the estimate
            w = np.array([shares[j] for j in fading])[None, :, None]
            accel[:, fading] = w * accel[:, fading] + (1.0 - w) * estimate[fading][None] * self._decay[:, fading, None]
        own = np.asarray(meas.own, dtype=np.float64)
        shadow = [j for j in range(1, m) if sources[j] == "intent" and cfg.robust_intents and not lost_rows[j]]
        steady = [j for j in range(1, m) if sources[j] == "estimate" and cfg.robust_estimates and not lost_rows[j]]
        margin = np.zeros(m) if sigma is None else cfg.margin_sigmas * sigma
        # the same follower once more: flying on as its estimate says (robust to its replanning) or, for an
        # estimated one, straight on (robust to a manoeuvre that stops)
        extra = shadow + steady
        base = list(range(m))
        if self.tracker is not None and any(lost_rows[1:]):  # a lost follower is in no collision term: not solved
            # for (the leader's row stays, the formation's reference); in a large team most are out of sight
            base = [0] + [j for j in range(1, m) if not lost_rows[j]]
        others, acc_all, margin_all = init, accel, margin
        if extra or len(base) < m:  # the rows solved for: the kept vehicles, then the extra ones (never lost)
            rows = base + extra
            others, margin_all = init[rows], margin[rows]
            acc_all = accel[:, base]
            if extra:
                acc_extra = np.zeros((n, len(extra), 2))
                if shadow:
                    acc_extra[:, :len(shadow)] = estimate[shadow][None] * self._decay[:, shadow, None]
                acc_all = np.concatenate([acc_all, acc_extra], axis=1)
        d = self.solver.delay_steps
        past = None
        if d:  # the commands the airframe still flies (settings' command_delay), oldest first; zeros before the start
            sent = self._sent[-d:]
            past = np.array([[0.0, 0.0]] * (d - len(sent)) + sent)
        result = self.solver.solve(Problem(own=own, others=others, accel=acc_all, rho_d=rho_d, theta_d=theta_d,
                                           track=not lost_rows[0], margin=margin_all, past_inputs=past,
                                           flown=self._flown))
        pred_next = result.other_states[1, :m]
        if self.tracker is None:
            self.estimator.record_prediction(init, pred_next, accel[0], valid)
            self._last_pred = np.where(lost[:, None], _FAR_AWAY, pred_next)
        cmd = result.inputs[0].copy()
        safety = None
        if self.safety is not None:
            bounds = self.safety_bounds if self.monitor is None else self.monitor.bounds(
                meas.t, estimate, accel, None if self.tracks is None else self.tracks.maneuvering)
            cmd, safety = self._safe(cmd, own, init, lost, bounds)
        if self._flown is not None:  # the airframe's lag flies this command: what it flies over the coming step
            a_t, a_n = self.solver.lag_coefficients
            self._flown = np.array([a_t * self._flown[0] + (1.0 - a_t) * cmd[0],
                                    a_n * self._flown[1] + (1.0 - a_n) * cmd[1]])
        self._prev = (meas.t, float(own[0]), float(own[1]), cmd.copy() if self._flown is None else self._flown.copy())
        self._history.record(*self._prev)
        if d:
            self._sent = (self._sent + [[float(cmd[0]), float(cmd[1])]])[-d:]
        if self.rates is not None:  # only the paper's rate filter uses the command in x, y
            g = float(own[1])
            self._last_cmd_xy = np.array([cmd[0] * math.cos(g) - cmd[1] * math.sin(g),
                                          cmd[0] * math.sin(g) + cmd[1] * math.cos(g)])
        plan = result.inputs.copy()
        plan[0] = cmd  # what is flown now, also in the intent the others hear
        return FollowerOutput(command=cmd, intent=Intent(meas.t, cfg.solver.dt, plan),
                              result=result, accel_used=accel[0].copy(), sources=tuple(sources),
                              estimate=estimate.copy(),
                              lost=tuple(n for n, gone in zip(cfg.others, lost) if gone), leader_lost=bool(lost[0]),
                              position_sigma=sigma, margin=margin, safety=safety,
                              safety_interventions=self.safety_interventions,
                              safety_infeasible=self.safety_infeasible, safety_raised=self.safety_raised)

    @property
    def safety_raised(self) -> int:
        """Steps at which the filter bounded a teammate at 2 g because it was seen flying harder than its bound."""
        return 0 if self.monitor is None else self.monitor.raised_steps

    def _safe(self, cmd: NDArray[np.float64], own: NDArray[np.float64], init: NDArray[np.float64],
              lost: NDArray[np.bool_], bounds: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], SafetyStatus]:
        """The NMPC's command through the safety filter, against every vehicle not lost (counted)."""
        assert self.safety is not None
        out, status = self.safety.filter_tracks(cmd, own, init, None if self._now is None else self._now.p, lost,
                                                flown=self._flown, accel_max=bounds)
        self.safety_interventions += status.active
        self.safety_infeasible += status.infeasible
        return out, status
