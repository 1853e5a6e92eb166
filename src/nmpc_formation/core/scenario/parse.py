"""A scenario mapping (as read from YAML) into a ``Scenario``: the structure here, every leaf through ``schema``.

What the table cannot say lives here: checks across keys (missions back to back from 0 to duration_s, a slot
for every follower, speed_min below speed_max, duration a whole number of steps within the step budget); what
no vehicle could fly (``physics``) is checked last, on the parsed scenario.
"""

from __future__ import annotations

import operator
from functools import partial
from pathlib import Path
from typing import Any

from ..dynamics import state_from_velocity
from ..errors import ScenarioError
from ..profiles import AccelProfile, AxisProfile, Constant, DampedSine, PiecewiseConstant
from ..solver import SolverSettings
from . import schema as S
from .aircraft import find_aircraft, jsbsim_root, shipped_aircraft
from .model import (
    Burst,
    EstimatorModel,
    G,
    Intruder,
    Mission,
    RadioModel,
    Scenario,
    SensorModel,
    TruthModel,
    Vehicle,
    WindModel,
)
from .physics import check_physics
from .reader import Node, is_name

__all__ = ["parse_scenario"]

_REF_METRICS = S.names(S.METRICS)


def _controller(cn: Node) -> SolverSettings:
    """SolverSettings from the controller keys; their joint conditions refused like a single key."""
    kw = cn.read_all(S.CONTROLLER)
    if not kw["speed_min"] < kw["speed_max"]:
        cn.fail(cn.key("speed_min_mps"), kw["speed_min"],
                f"below controller.speed_max_mps ({kw['speed_max']:g} m/s)")
    if round(kw["command_delay"] / kw["dt"]) >= kw["horizon"]:
        cn.fail(cn.key("command_delay_s"), kw["command_delay"],
                f"shorter than the horizon (controller.horizon_steps x dt_s = {kw['horizon'] * kw['dt']:g} s)")
    u_max = kw["u_max"]
    for key, attr, sign in (("a_t_min_mps2", "a_t_min", -1.0), ("a_t_max_mps2", "a_t_max", 1.0),
                            ("a_n_max_mps2", "a_n_max", 1.0)):
        v = kw[attr]
        if v is not None and abs(v) > u_max:
            side = f"[{-u_max:.4g}, 0)" if sign < 0 else f"(0, {u_max:.4g}]"
            cn.fail(cn.key(key), v, f"within u_max (controller.u_max_g = {u_max / G:g}): a number in {side} (m/s^2)")
    team = kw["safety_teammate_accel_max"]
    if team is not None and team > kw["safety_other_accel_max"]:
        cn.fail(cn.key("safety_teammate_accel_max_mps2"), team,
                f"at most controller.safety_other_accel_max_mps2 ({kw['safety_other_accel_max']:g} m/s^2)")
    if kw["safety_teammate_horizon"] is not None and kw["safety_teammate_horizon"] > kw["safety_horizon"]:
        cn.fail(cn.key("safety_teammate_horizon_s"), kw["safety_teammate_horizon"],
                f"at most controller.safety_horizon_s ({kw['safety_horizon']:g} s)")
    if kw["safety_teammate_maneuver_probability"] is not None and team is None:
        cn.fail(cn.key("safety_teammate_maneuver_probability"), kw["safety_teammate_maneuver_probability"],
                "null without a teammate bound (controller.safety_teammate_accel_max_mps2): it watches that bound")
    try:
        return SolverSettings(**kw)
    except ValueError as exc:
        msg = f"scenario {cn.src}: key '{cn.path}': {exc}"
        raise ScenarioError(msg) from None


def _communication(cn: Node) -> tuple[float | None, RadioModel]:
    """communication: the radio failure time [s] (None: never) and how the radio delays and loses."""
    failure_key, *radio_keys, burst_key = S.COMMUNICATION
    failure = cn.read(failure_key)
    kw = {k.attr: cn.read(k) for k in radio_keys}
    burst = Burst(**cn.child(burst_key.name).read_all(S.BURST)) if burst_key.name in cn.data else None
    cn.done(S.names(S.COMMUNICATION))
    if kw["intent_fade_s"] > kw["intent_max_age_s"]:
        cn.fail(cn.key("intent_fade_s"), kw["intent_fade_s"],
                f"at most communication.intent_max_age_s ({kw['intent_max_age_s']:g} s)")
    return failure, RadioModel(**kw, burst=burst)


def _sensors(sn: Node, dt: float) -> SensorModel:
    """sensors: the model; a capture rate whose period is a whole number of steps, at most the control rate."""
    kw = sn.read_all(S.SENSORS)
    rate = kw["rate_hz"]
    if rate is not None:
        period = 1.0 / (rate * dt)
        if period < 1.0 - 1e-9 or abs(period - round(period)) > 1e-6:
            rates = ", ".join(f"{1.0 / (n * dt):g}" for n in (1, 2, 3, 4, 5))
            sn.fail(sn.key("rate_hz"), rate, f"a rate whose period 1/rate_hz is a whole number of sampling times "
                    f"(controller.dt_s = {dt:g} s): {rates}, ... Hz, or null (every step)")
    return SensorModel(**kw)


def _reference(node: Node, missions: tuple[str, ...], followers: set[str]) -> dict[str, Any]:
    """The published values: mode -> mission -> follower -> {terminal_distance_m, min_distance_m} (m)."""
    out: dict[str, Any] = {}
    for mode in list(node.data):
        if mode not in S.REF_MODES:
            node.fail(node.key(str(mode)), mode, f"a mode, one of {', '.join(S.REF_MODES)}")
        mn = node.child(mode)
        out[mode] = {}
        for mission in list(mn.data):
            if str(mission) not in missions:
                mn.fail(mn.key(str(mission)), mission, f"a mission name, one of {', '.join(missions)}")
            fn = mn.child(mission)
            out[mode][str(mission)] = {}
            for f in list(fn.data):
                if f not in followers:
                    fn.fail(fn.key(str(f)), f, f"a follower name, one of {', '.join(sorted(followers))}")
                vn = fn.child(f)
                vals = {k.name: vn.read(k) for k in S.METRICS}
                vn.done(_REF_METRICS)
                out[mode][str(mission)][f] = {k: v for k, v in vals.items() if v is not None}
    return out


def _axis(node: Node) -> AxisProfile:
    kind = node.read(S.AXIS[0])
    prof: AxisProfile
    if kind == "constant":
        (value,) = S.PROFILES[kind]
        prof = Constant(node.read(value))
    elif kind == "damped_sine":
        c, amplitude, tau, omega, phi = S.PROFILES[kind]
        prof = DampedSine(c=node.read(c), amplitude=node.read(amplitude), tau=node.read(tau),
                          omega=node.read(omega), phi=node.read(phi))
    else:
        times_key, values_key = S.PROFILES[kind]
        times = node.read(times_key)
        prof = PiecewiseConstant(times, node.read(values_key, check=lambda v: len(v) == len(times)))
    node.done(S.names(S.AXIS + S.PROFILES[kind]))
    return prof


def _intruders(top: Node, taken: set[str]) -> tuple[Intruder, ...]:
    """intruders: a mapping name -> {initial, acceleration (as the leader's; absent: none) or pursuit}."""
    from .model import Pursuit  # (issue 27: an intruder that steers at the nearest follower)

    if "intruders" not in top.data:
        return ()
    xn = top.child("intruders")
    if len(xn.data) > S.MAX_FOLLOWERS:
        xn.fail("intruders", f"{len(xn.data)} intruders", f"a mapping of at most {S.MAX_FOLLOWERS} names")
    out = []
    for name in list(xn.data):
        if not is_name(name):
            xn.fail(xn.key(str(name)), name, f"an intruder name that is {S.NAME_RULE}")
        if name in taken:
            xn.fail(xn.key(str(name)), name, "a name no other vehicle has")
        x = xn.child(name)
        initial = state_from_velocity(*x.read(S.INTRUDER[0]))
        profile = AccelProfile(Constant(0.0), Constant(0.0))
        had_profile = "acceleration" in x.data
        if had_profile:
            an = x.child("acceleration")
            axes = {a: _axis(an.child(a)) if a in an.data else Constant(0.0) for a in ("tangential", "normal")}
            an.done(("tangential", "normal"))
            profile = AccelProfile(axes["tangential"], axes["normal"])
        pursuit = None
        if "pursuit" in x.data:  # adversarial: steers at its target (core.noncooperative)
            if had_profile:
                x.fail(x.key("pursuit"), x.data["pursuit"], "absent when acceleration is given (one guidance)")
            pn = x.child("pursuit")
            pursuit = Pursuit(accel=pn.read(S.PURSUIT[0]), gain=pn.read(S.PURSUIT[1]), target=pn.read(S.PURSUIT[2]))
            pn.done(S.names(S.PURSUIT))
        x.done(S.names(S.INTRUDER))
        out.append(Intruder(str(name), initial, profile, pursuit))
    return tuple(out)


def _top(name: str) -> S.Key:
    return next(k for k in S.TOP if k.name == name)


def _vehicle(node: Node, name: str, initial: S.Key) -> Vehicle:
    return Vehicle(name, state_from_velocity(*node.read(initial)))


def _duration(top: Node, duration: float, dt: float, followers: int) -> None:
    """duration_s against the controller's dt: whole steps, at least one, within the step budgets."""
    if abs(duration / dt - round(duration / dt)) > 1e-6:
        top.fail("duration_s", duration, f"a whole number of sampling times (controller.dt_s = {dt})")
    steps = round(duration / dt)
    if steps < 1:
        top.fail("duration_s", duration, f"at least one sampling time (controller.dt_s = {dt} s)")
    if steps > S.MAX_STEPS:
        top.fail("duration_s", duration, f"at most {S.MAX_STEPS} sampling times (controller.dt_s = {dt} s)"
                 f": this is {steps}")
    if steps * followers > S.MAX_FOLLOWER_STEPS:
        top.fail("duration_s", duration, f"at most {S.MAX_FOLLOWER_STEPS} steps x followers: {steps} steps "
                 f"(controller.dt_s = {dt} s) x {followers} followers is {steps * followers}")


def _after(start: float, end: float, v: float) -> bool:
    return start < v <= end


def _missions(top: Node, source: str, duration: float, fnames: set[str]) -> tuple[Mission, ...]:
    """missions[]: back to back from 0 to duration_s, each with a slot for every follower."""
    raws = top.read(_top("missions"), check=lambda v: isinstance(v, list) and 1 <= len(v) <= S.MAX_LIST,
                    allowed=f"a list of 1 to {S.MAX_LIST} missions")
    name_key, start_key, end_key, _ = S.MISSION
    missions = []
    prev_end = 0.0
    for i, raw in enumerate(raws):
        m = Node(raw, f"missions[{i}]", source)
        mname = m.read(name_key)
        start: float = m.read(start_key, check=partial(operator.eq, prev_end),
                              allowed=f"the previous mission's end ({prev_end} s)")
        end: float = m.read(end_key, check=partial(_after, start, duration + 1e-9),
                            allowed=f"a time > start_s and <= duration_s ({duration} s)")
        sl = m.child("slots")
        slots = {}
        for fname in list(sl.data):
            if fname not in fnames:
                sl.fail(sl.key(str(fname)), fname, f"one of the followers {sorted(fnames)}")
            s = sl.child(fname)
            rho, theta = (s.read(k) for k in S.SLOT)
            slots[str(fname)] = (rho, theta)
            s.done(S.names(S.SLOT))
        for fname in sorted(fnames - set(slots)):
            sl.fail(sl.key(fname), None, "a slot {rho_d_m, theta_d_deg}: every follower needs one in every mission")
        m.done(S.names(S.MISSION))
        missions.append(Mission(f"M{i + 1}" if mname is None else mname, start, end, slots))
        prev_end = end
    if abs(prev_end - duration) > 1e-9:
        top.fail(f"missions[{len(raws) - 1}].end_s", prev_end, f"equal to duration_s ({duration} s)")
    return tuple(missions)


def _truth(node: Node) -> TruthModel:
    """truth: the model, and with jsbsim an aircraft that exists (a shipped one, or a folder of one's own)."""
    truth = TruthModel(**node.read_all(S.TRUTH))
    base = None if node.src == "<memory>" else Path(node.src).parent
    if truth.model == "jsbsim" and find_aircraft(truth.aircraft, base) is None:
        if jsbsim_root() is None:
            node.fail(node.key("aircraft"), truth.aircraft, "an aircraft of the jsbsim package, which is not "
                      "installed (pip install -r requirements.txt)")
        shipped = shipped_aircraft()
        some = ", ".join(n for n in ("J3Cub", "c172p") if n in shipped)
        node.fail(node.key("aircraft"), truth.aircraft, f"a JSBSim aircraft: one the jsbsim package ships ({some}, "
                  f"... {len(shipped)} in all) or a directory <name> holding <name>.xml")
    return truth


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) into a ``Scenario``."""
    top = Node(data, "", source)
    name = top.read(_top("name"))
    top.read(_top("description"))
    duration = top.read(_top("duration_s"))
    seed = top.read(_top("seed"))

    ln = top.child("leader")
    leader_name = ln.read(S.LEADER[0])
    leader = _vehicle(ln, leader_name, S.LEADER[1])
    an = ln.child("acceleration")
    profile = AccelProfile(_axis(an.child("tangential")), _axis(an.child("normal")))
    an.done(("tangential", "normal"))
    leader_avoids = ln.read(S.LEADER[3])
    ln.done(S.names(S.LEADER))

    fn = top.child("followers")
    if not fn.data or len(fn.data) > S.MAX_FOLLOWERS:
        fn.fail("followers", f"{len(fn.data)} followers",
                f"a mapping of 1 to {S.MAX_FOLLOWERS} follower names to their settings")
    followers = []
    for fname in list(fn.data):
        if not is_name(fname):
            fn.fail(fn.key(str(fname)), fname, f"a follower name that is {S.NAME_RULE}")
        f = fn.child(fname)
        if fname == leader_name:
            f.fail(f.path, fname, "a name different from the leader's")
        initial, fails_at = S.FOLLOWER
        followers.append(Vehicle(str(fname), state_from_velocity(*f.read(initial)), f.read(fails_at)))
        f.done(S.names(S.FOLLOWER))
    fnames = {f.name for f in followers}

    controller = _controller(top.child("controller", {}))
    en = top.child("estimator", {})
    estimator = EstimatorModel(**en.read_all(S.ESTIMATOR))
    if estimator.others_maneuver_jerk_psd is not None and not estimator.maneuver_jerk_psd > 0:
        en.fail(en.key("others_maneuver_jerk_psd_m2ps5"), estimator.others_maneuver_jerk_psd,
                "null with a single filter per track (estimator.maneuver_jerk_psd_m2ps5 0): it sets the IMM's "
                "manoeuvring model")
    if controller.safety_teammate_maneuver_probability is not None and not estimator.maneuver_jerk_psd > 0:
        en.fail("controller.safety_teammate_maneuver_probability", controller.safety_teammate_maneuver_probability,
                "null with a single filter per track (estimator.maneuver_jerk_psd_m2ps5 0): it reads the IMM's "
                "manoeuvring model")
    _duration(top, duration, controller.dt, len(followers))
    sensors = _sensors(top.child("sensors", {}), controller.dt)
    failure, radio = _communication(top.child("communication", {}))
    missions = _missions(top, source, duration, fnames)
    substeps = top.read(_top("truth_substeps"))
    reference = top.read(_top("reference"), check=lambda v: isinstance(v, dict),
                         allowed="a mapping mode -> mission -> follower -> metrics") if "reference" in top.data else {}
    reference = _reference(Node(reference, "reference", source), tuple(m.name for m in missions), fnames)
    truth = _truth(top.child("truth", {}))
    intruders = _intruders(top, fnames | {leader_name})
    if "wind" in top.data and top.data["wind"] is None:  # wind: null, still air as when absent (a campaign's calm)
        del top.data["wind"]
    wind = WindModel(**top.child("wind").read_all(S.WIND)) if "wind" in top.data else None
    top.done(S.names(S.TOP))
    sc = Scenario(name=name, duration=duration, leader=leader, leader_profile=profile, followers=tuple(followers),
                  missions=missions, controller=controller, sensors=sensors, seed=seed,
                  comm_failure_at=failure, truth_substeps=substeps, estimator=estimator, truth=truth,
                  radio=radio, reference=reference, source=source, intruders=intruders, wind=wind,
                  leader_safety_filter=leader_avoids)
    check_physics(sc)
    return sc
