"""In-process lockstep simulator: the whole team, every follower's NMPC, the truth; deterministic."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .follower import MODES, FollowerConfig, FollowerController, FollowerOutput, Intent, Measurement
from .leader_guard import LeaderGuard
from .measurement_check import MeasurementGate, PlausibilityLimits, wrap_angle
from .metrics import intruder_approach
from .noncooperative import has_failed, uncommanded
from .radio import IntentReceiver, delay_steps
from .scenario import Scenario
from .slot_changes import in_process_schedule
from .step_inputs import listening, listens, step_using
from .truth import make_truth
from .world import LeaderGuidance, SensorEmulator, canonical_states, leader_sensors

__all__ = ["Series", "run_scenario", "make_followers", "plausibility_limits", "screen"]


@dataclass
class Series:
    """Time series of one run; V vehicles (the leader, F followers, then any intruders), M = V - 1 others each."""

    names: tuple[str, ...]
    dt: float
    t: NDArray[np.float64]
    """(K+1,) [s]."""
    states: NDArray[np.float64]
    """(K+1, V, 4) true [X, Y, V, gamma]."""
    commands: NDArray[np.float64]
    """(K, V, 2) applied [a_T, a_N] [m/s^2]."""
    iterations: NDArray[np.int64]
    """(K, F) solver iterations."""
    solve_time: NDArray[np.float64]
    """(K, F) solve wall time [s]."""
    cost: NDArray[np.float64]
    """(K, F) optimal cost."""
    estimate: NDArray[np.float64]
    """(K, F, M, 2) estimated acceleration of the others [m/s^2]."""
    intent_used: NDArray[np.bool_]
    """(K, F) whether the leader's intent was used."""
    meta: dict[str, object] = field(default_factory=dict)
    poses: NDArray[np.float64] | None = None
    """(K+1, V, 10) a 6-DOF truth's pose after each step (``truth.POSE_COLUMNS``: altitude, attitude, body rates,
    ground velocity); None for the point mass."""

    def infeasible_steps(self) -> list[int]:
        """The steps k at which some follower's safety filter found no command that keeps its barrier, once per
        follower and step, in time order ([] with the filter off)."""
        per = self.meta.get("safety_infeasible_steps", {})
        assert isinstance(per, dict)
        return sorted(k for steps in per.values() for k in steps)


def make_followers(sc: Scenario, mode: str, **options: object) -> list[FollowerController]:
    """One controller per follower of the scenario, others ordered leader first then followers.

    ``options`` override FollowerConfig fields (e.g. robust_intents=False) for experiments.
    """
    if mode not in MODES:
        msg = f"mode {mode!r}: must be one of {', '.join(MODES)}"
        raise ValueError(msg)
    est = sc.estimator
    out = []
    for f in sc.followers:
        others = tuple(n for n in sc.all_names if n != f.name)  # the team, then any intruders
        paper = est.kind == "paper"  # the paper's rate filter needs a floor under an ideal sensor; the EKF does not
        settings: dict[str, object] = {
            "estimator": est.kind, "estimator_gain": est.gain, "jerk_psd": est.jerk_psd,
            "maneuver_jerk_psd": est.maneuver_jerk_psd, "others_maneuver_jerk_psd": est.others_maneuver_jerk_psd,
            "maneuver_tau": est.maneuver_tau, "others_maneuver_tau": est.others_maneuver_tau,
            "margin_sigmas": est.margin_sigmas,
            "sigma_range": max(sc.sensors.range_noise, 0.1) if paper else sc.sensors.range_noise,
            "sigma_los": max(sc.sensors.los_noise, math.radians(0.05)) if paper else sc.sensors.los_noise,
            "range_noise_ref": sc.sensors.range_noise_ref, "range_noise_exponent": sc.sensors.range_noise_exponent,
            "latency_compensation": sc.sensors.latency_compensation,  # (core.sensing; defaults: as they always were)
            "sensor_period": 0.0 if sc.sensors.rate_hz is None else 1.0 / sc.sensors.rate_hz}
        if not sc.radio.ideal:  # an ideal radio's intents are those of the step: no age bound (as before)
            settings.update(intent_max_age=sc.radio.intent_max_age_s, intent_fade=sc.radio.intent_fade_s)
        cfg = FollowerConfig(name=f.name, others=others, mode=mode, solver=sc.controller,  # type: ignore[arg-type]
                             teammates=len(sc.followers),  # the leader and the other followers, then intruders
                             rates=sc.sensors.rates,  # type: ignore[arg-type]
                             **{**settings, **options})  # type: ignore[arg-type]
        out.append(FollowerController(cfg))
    return out


def plausibility_limits(sc: Scenario, max_speed: float = 200.0, max_range: float | None = None) -> PlausibilityLimits:
    """The physical plausibility limits of the scenario's followers (``max_speed`` / ``max_range``: the follower
    node's ``max_speed_mps`` / ``max_range_m``, whose defaults these are)."""
    return PlausibilityLimits(max_speed=max_speed, u_max=sc.controller.u_max,
                              max_range=10000.0 if max_range is None else max_range,
                              sigma_range=sc.sensors.range_noise, sigma_los=sc.sensors.los_noise)


def screen(gate: MeasurementGate, meas: Measurement, last: FollowerOutput | None) -> tuple[Measurement, str, list[str]]:
    """``meas`` as a follower may use it: implausible rows unmeasured; an implausible own state replaced by
    the last solution's prediction for this step (as the follower node flies a nav dropout). Commits what
    it returns to the gate. Returns (measurement, nav refusal code or '', refused row codes)."""
    own: NDArray[np.float64] | None = meas.own
    nav = gate.check_nav(meas.t, meas.own)
    if nav and last is not None:
        own = last.result.own_states[min(1, last.result.own_states.shape[0] - 1)].copy()
        own[1] = float(wrap_angle(own[1]))
    check = gate.check_rows(meas.t, meas.polar)
    polar = meas.polar
    if check.refused:
        polar = meas.polar.copy()
        polar[~check.valid] = np.nan
    out = Measurement(t=meas.t, own=meas.own if own is None else own, polar=polar, valid=check.valid & meas.valid,
                      polar_t=meas.polar_t, fresh=meas.fresh)
    gate.commit(meas.t, None if nav else meas.own, out.polar, out.valid)
    return out, nav, [check.reasons[j] for j in check.refused]


def run_scenario(sc: Scenario, mode: str, seed: int | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 slot_requests: Sequence[tuple[float, Mapping[str, tuple[float, float]]]] = (),
                 observe: Callable[[FollowerController, Measurement, FollowerOutput], None] | None = None,
                 **follower_options: object) -> Series:
    """Fly the scenario in lockstep with every follower in ``mode``; returns the full time series.

    ``observe``: called after each follower's step with its controller, the measurement it was given (as screened)
    and its output, to record what a ``Series`` does not keep (benches: a follower's estimates, its tracks); it must
    not change them.

    ``slot_requests``: a ground station's formation changes (t_s, {follower: (rho_d [m], theta_d [rad])}) that
    reach the leader before the flight, flown by the nodes' rule (``core.slot_changes``): relayed while the radio
    is up, used by followers whose mode listens to the leader (nmpcf, auto); invalid ones raise SlotRequestError.

    Step k: the leader commands a_L(t_k) and announces its intent for t_k..; every follower senses,
    receives the leader's intent of step k and the other followers' intents of step k-1 (as in the
    multi-process lockstep, where followers solve in parallel), solves, and the truth advances.
    """
    ctrl = sc.controller
    n_steps = sc.steps
    truth = make_truth(sc, with_intruders=True, seed=seed)  # intruders flown after the team, by their profiles
    leader = LeaderGuidance(sc.leader_profile, ctrl.dt, ctrl.horizon)
    # in wind each follower's own state is its velocity over the steady air mass (core.world.own_states)
    sensors = SensorEmulator(sc.sensors, sc.seed if seed is None else seed, len(sc.followers), ctrl.dt, sc.wind)
    followers = make_followers(sc, mode, **follower_options)
    limits = plausibility_limits(sc)
    gates = [MeasurementGate(limits, len(c.config.others)) for c in followers]
    last: list[FollowerOutput | None] = [None] * len(followers)
    v = len(sc.all_names)
    nf = len(sc.followers)
    states = np.empty((n_steps + 1, v, 4))
    commands = np.empty((n_steps, v, 2))
    iters = np.empty((n_steps, nf), dtype=np.int64)
    solve_t = np.empty((n_steps, nf))
    cost = np.empty((n_steps, nf))
    est = np.empty((n_steps, nf, v - 1, 2))
    infeasible_at: list[list[int]] = [[] for _ in followers]  # per follower: steps its safety filter was infeasible
    used = np.zeros((n_steps, nf), dtype=bool)
    heard = np.zeros((n_steps, nf), dtype=np.int64)  # intents of other followers each step used
    states[0] = truth.states
    pose0 = truth.poses()
    poses = None if pose0 is None else np.empty((n_steps + 1, *pose0.shape))
    if poses is not None:
        poses[0] = pose0
    on_air: dict[tuple[str, int], Intent] = {}  # (sender, step) -> its intent of that step, as the radio carries it
    lead = sc.leader.name
    # as the leader relays them (None: while the radio is up); a follower that does not listen never has them
    schedule = in_process_schedule(sc, slot_requests, on_air=None if listens(True, mode) else False)

    radios = [IntentReceiver(sc.radio, sc.seed if seed is None else seed, c.config.name, lead, ctrl.dt)
              for c in followers]
    delay = delay_steps(sc.radio.latency_s, ctrl.dt)
    # leader.safety_filter: the leader sees (its own sensor draws) and avoids (core.leader_guard)
    guard = LeaderGuard.from_scenario(sc) if sc.leader_safety_filter else None
    eyes = None if guard is None else leader_sensors(sc, seed)
    leader_gate = None if guard is None else MeasurementGate(limits, v - 1)  # screened as the leader node screens
    leader_infeasible: list[int] = []

    def on_air_at(k: int) -> bool:  # the radio still carries what is sent for use at step k (as the nodes send it)
        return sc.comm_failure_at is None or k * ctrl.dt < sc.comm_failure_at

    wall0 = time.perf_counter()
    for k in range(n_steps):
        t = truth.t
        cmd = np.empty((v, 2))
        cmd[0] = leader.command(t)
        seen = canonical_states(truth.states)  # the floats the nodes see
        if guard is not None and eyes is not None and leader_gate is not None:
            (lm,) = eyes.measure_all(t, seen)
            lm, _, _ = screen(leader_gate, lm, None)
            cmd[0], ls = guard.step(lm, cmd[0])
            if ls.infeasible:
                leader_infeasible.append(k)
        if on_air_at(k):
            on_air[(lead, k)] = leader.intent(t) if guard is None else leader.intent(t, cmd[0])
        slots = schedule.slots_at(k)  # the scenario's mission in force, or a later relayed request
        uncommanded(sc, t, cmd, truth.states)  # intruders by their profiles or pursuit, failed followers straight on
        measured = sensors.measure_all(t, seen)
        for i, (ctl, meas) in enumerate(zip(followers, measured)):
            rho_d, theta_d = slots[ctl.config.name]
            # the step-input rule of the nodes (core.step_inputs.intent_step): the leader's of k, the others' of k-1
            # ... from the vehicles it sees (core.step_inputs.listening: the leader, every follower not lost)
            prev = last[i]
            # ... through the radio (core.radio: each link delays and loses; the newest arrived, if young enough)
            senders = listening(ctl.config.others, lead, None if prev is None else prev.lost)
            rx = radios[i]
            if not on_air_at(k):
                rx.clear()  # the radio failed: nothing it carried before is used either
            keys = {s: (s, rx.arriving(k, s)) for s in senders}
            arrived = {s: on_air[key] for s, key in keys.items() if key in on_air}
            mine = rx.deliver(k, t, senders, arrived)
            heard[k, i] += sum(s != lead for s in mine)
            if has_failed(sc.followers[i].fails_at, t):  # failed: its command set above, solves and sends nothing
                iters[k, i], solve_t[k, i], cost[k, i], est[k, i], used[k, i] = 0, 0.0, np.nan, 0.0, False
                continue
            meas, _, _ = screen(gates[i], meas, last[i])  # as the follower node does: implausible input refused
            out = last[i] = ctl.step(meas, rho_d, theta_d, mine)
            if observe is not None:
                observe(ctl, meas, out)
            cmd[i + 1] = out.command
            if out.safety is not None and out.safety.infeasible:
                infeasible_at[i].append(k)
            if on_air_at(step_using(k, from_leader=False)):
                on_air[(ctl.config.name, k)] = out.intent
            iters[k, i] = out.result.iterations
            solve_t[k, i] = out.result.solve_time_s
            cost[k, i] = out.result.cost
            est[k, i] = out.estimate
            used[k, i] = out.sources[0] == "intent"
        for key in [key for key in on_air if key[1] < k - delay]:  # no radio carries them any more
            del on_air[key]
        commands[k] = cmd
        truth.step(cmd)
        states[k + 1] = truth.states
        if poses is not None:
            poses[k + 1] = truth.poses()
        if progress is not None:
            progress(k + 1, n_steps)
    t_axis: NDArray[np.float64] = ctrl.dt * np.arange(n_steps + 1, dtype=np.float64)
    return Series(names=sc.all_names, dt=ctrl.dt, t=t_axis, states=states, commands=commands, iterations=iters,
                  solve_time=solve_t, cost=cost, estimate=est, intent_used=used,
                  meta={"mode": mode, "scenario": sc.name, "wall_time_s": time.perf_counter() - wall0,
                        "truth": truth.summary(),
                        "intents_heard_mean": heard.mean(axis=0).tolist(),  # per follower, other followers'
                        "gate_refusals": {c.config.name: dict(zip(c.config.others, c.tracker.refused.tolist()))
                                          for c in followers if c.tracker is not None},
                        "safety": {c.config.name: {"safety_interventions": c.safety_interventions,
                                                   "safety_infeasible": c.safety_infeasible,
                                                   "safety_raised": c.safety_raised}
                                   for c in followers if c.safety is not None},
                        "safety_infeasible_steps": {c.config.name: infeasible_at[i]  # the steps k of those counts
                                                    for i, c in enumerate(followers) if c.safety is not None},
                        **({} if guard is None else {"leader_safety": {
                            "safety_interventions": guard.interventions, "safety_infeasible": guard.infeasible,
                            "safety_raised": guard.raised, "infeasible_steps": leader_infeasible}}),
                        "intruders": intruder_approach(states, nf, sc.all_names)}, poses=poses)
