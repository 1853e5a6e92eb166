"""The scenario schema: every key of a scenario file with its type, bounds, unit and default, in one table.

The loader (``parse.py``) reads every leaf through its ``Key`` here, so a bound, a default or the words of
what is allowed are written once. Defaults that the core's settings classes already hold (``SolverSettings``,
``SensorModel``, ``EstimatorModel``, ``Scenario``) are read from them, converted to the file's units.
``config/scenarios/README.md`` documents each key of ``documented_keys()`` with its default; a unit test
checks both ways.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

from ..solver import SolverSettings
from .model import Burst, EstimatorModel, G, RadioModel, Scenario, SensorModel, TruthModel, WindModel

__all__ = ["Key", "REQUIRED", "NAME_RULE", "TOP", "LEADER", "FOLLOWER", "INTRUDER", "PURSUIT",
           "AXIS", "PROFILES", "MISSION", "SLOT",
           "CONTROLLER", "ESTIMATOR", "SENSORS", "COMMUNICATION", "BURST", "TRUTH", "WIND", "METRICS", "REF_MODES",
           "documented_keys", "names",
           "MAX_DURATION_S", "MAX_STEPS", "MAX_FOLLOWER_STEPS", "MAX_FOLLOWERS", "MAX_LIST", "MAX_ACCEL",
           "MAX_SPEED_MPS", "MAX_POSITION_M", "MAX_RANGE_M", "MAX_COLLISION_RADIUS_M", "MAX_WEIGHT", "MAX_REFERENCE"]

# Upper bounds: what a real mission could need, and no more (config/scenarios/README.md says why).
MAX_DURATION_S = 86400.0
"""A day [s]: the longest run, radio failure time and profile time."""
MAX_STEPS = 1_000_000
"""Steps of one run (a day at dt = 0.1 s is 864,000): the record of the run is kept in memory."""
MAX_FOLLOWER_STEPS = 2_000_000
"""Steps x followers of one run: the solves a run asks for (and its record, which grows with both)."""
MAX_FOLLOWERS = 64
"""Followers of one scenario: each is one process that predicts every other vehicle."""
MAX_LIST = 10_000
"""Entries of a list (missions, piecewise-constant profile times)."""
MAX_ACCEL = 100.0
"""abs(leader acceleration) [m/s^2], about 10 g."""
MAX_SPEED_MPS = 340.0
"""Speeds [m/s]: the speed of sound at sea level (the point-mass model is subsonic)."""
MAX_POSITION_M = 1.0e5
"""abs(X), abs(Y) of a start point [m]: 100 km."""
MAX_RANGE_M = 1.0e4
"""A slot's distance rho_d [m]: the followers' sensor range (config/ros/follower.yaml max_range_m)."""
MAX_COLLISION_RADIUS_M = 1000.0
"""R_c [m]."""
MAX_WEIGHT = 1.0e8
"""Cost weights (mu, mu_speed, p0_diag): 1e4 times the paper's largest (5000 for theta)."""
MAX_REFERENCE = 1.0e6
"""A published reference value [m]."""

REQUIRED: Any = ...
"""The default of a key that must be given."""

Kind = Literal["number", "integer", "boolean", "label", "choice", "pair", "number_or_null", "name", "state",
               "times", "values", "section"]


@dataclass(frozen=True)
class Key:
    """One key of a scenario mapping: how its value is read, what is allowed, its default (in file units)."""

    name: str
    kind: Kind
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    """True: lo itself is refused."""
    hi_open: bool = False
    unit: str = ""
    """Printed after the bounds, in parentheses."""
    default: Any = REQUIRED
    scale: float = 1.0
    """File value x scale = the value the core gets (g to m/s^2, deg to rad)."""
    choices: tuple[str, ...] = ()
    text: str = ""
    """What is allowed, when the bounds alone do not say it well."""
    attr: str = ""
    """The field of the core's settings class this key fills."""
    shown: str = ""
    """The default as the README shows it, when it is not a value (a derived one)."""

    @property
    def allowed(self) -> str:
        """What the error message says the value must be."""
        if self.text:
            return self.text
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "label":
            return "a string"
        if self.kind == "boolean":
            return "true or false"
        what = "an integer" if self.kind == "integer" else "a number"
        if math.isinf(self.lo) and math.isinf(self.hi):
            out = what
        elif math.isinf(self.hi):
            out = f"{what} {'>' if self.lo_open else '>='} {self.lo:g}"
        else:
            out = f"{what} in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}"
        return f"{out} ({self.unit})" if self.unit else out

    def within(self, v: float) -> bool:
        """v inside [lo, hi] with the open ends refused (NaN never is)."""
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below


def _default(cls: type, name: str) -> Any:
    """The default of a field of a settings dataclass: the one place it is written."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            if f.default is dataclasses.MISSING:
                msg = f"{cls.__name__}.{name} has no default"
                raise TypeError(msg)
            return f.default
    msg = f"{cls.__name__} has no field {name}"
    raise TypeError(msg)


def _solver(key: str, attr: str, kind: Kind, **kw: Any) -> Key:
    """A controller key whose default is SolverSettings', in file units."""
    scale = kw.get("scale", 1.0)
    default = _default(SolverSettings, attr)
    return Key(key, kind, attr=attr, default=default if scale == 1.0 else default / scale, **kw)


_RAD = math.pi / 180.0  # math.radians(x) is x * (pi / 180)


def _accel(name: str, default: Any = REQUIRED) -> Key:
    """A leader acceleration [m/s^2], about 10 g at most either way."""
    return Key(name, "number", -MAX_ACCEL, MAX_ACCEL, unit="m/s^2", default=default)


NAME_RULE = ("a ROS name token: 1 to 63 letters, digits or '_', not starting with a digit, without '__' "
         "(reserved by ROS, as in __ns)")
"""Vehicle names become ROS namespaces (/F1/...) and node names: refused at load, not in the nodes."""

TOP = (
    Key("name", "label", default="scenario"),
    Key("description", "label", default=""),
    Key("duration_s", "number", 0.0, MAX_DURATION_S, lo_open=True, unit="s, a day"),
    Key("seed", "integer", 0, 2**32 - 1, text="an integer in [0, 2^32 - 1]", default=_default(Scenario, "seed")),
    Key("leader", "section"),
    Key("followers", "section"),
    Key("controller", "section"),
    Key("estimator", "section"),
    Key("sensors", "section"),
    Key("communication", "section"),
    Key("missions", "section"),
    Key("truth_substeps", "integer", 1, 100, default=_default(Scenario, "truth_substeps")),
    Key("reference", "section"),
    Key("truth", "section"),
    Key("intruders", "section"),
    Key("wind", "section"),
)
_STATE = (f"a list [Vx (m/s), Vy (m/s), X (m), Y (m)] with speed in (0, {MAX_SPEED_MPS:g}] m/s and abs(X), "
          f"abs(Y) <= {MAX_POSITION_M:g} m")
LEADER = (
    Key("name", "name", text=NAME_RULE, default="leader"),
    Key("initial", "state", text=_STATE),
    Key("acceleration", "section"),
    Key("safety_filter", "boolean", default=False),
)
"""leader.safety_filter: the leader sees and avoids (core.leader_guard): its profile through the followers' filter."""
FOLLOWER = (Key("initial", "state", text=_STATE),
            Key("fails_at_s", "number_or_null", 0.0, MAX_DURATION_S, default=None,
                text=f"a time in [0, {MAX_DURATION_S:g}] (s) or null"))
PURSUIT_TARGETS = ("followers", "leader", "everyone")
"""What a pursuer steers at: the nearest follower, the leader, or the nearest of the leader and the followers."""
INTRUDER = (Key("initial", "state", text=_STATE), Key("acceleration", "section"), Key("pursuit", "section"))
"""intruders.<name>: its start and its acceleration profile (as the leader's; absent: none), or its pursuit."""
PURSUIT = (Key("accel_mps2", "number", 0.0, MAX_ACCEL, lo_open=True, unit="m/s^2", default=2.0 * G),
           Key("gain", "number", 0.0, 100.0, lo_open=True, default=4.0),
           Key("target", "choice", choices=PURSUIT_TARGETS, default="followers"))
"""intruders.<name>.pursuit: proportional navigation at the nearest of its targets (core noncooperative)."""
AXIS = (Key("type", "choice", choices=("constant", "damped_sine", "piecewise_constant")),)
"""The first key of a profile (leader.acceleration.tangential, .normal); PROFILES[type] are its others."""
PROFILES: dict[str, tuple[Key, ...]] = {
    "constant": (_accel("value"),),
    "damped_sine": (
        _accel("c", 0.0),
        _accel("amplitude", 0.0),
        Key("tau_s", "number", 0.0, lo_open=True, text="a number > 0 (s), .inf for no decay", default=math.inf),
        Key("omega_radps", "number", -100.0, 100.0, unit="rad/s", default=1.0),
        Key("phi_rad", "number", -math.tau, math.tau, text="a number in [-2 pi, 2 pi] (rad)", default=0.0)),
    "piecewise_constant": (
        Key("times_s", "times", 0.0, MAX_DURATION_S,
            text=f"a list of at most {MAX_LIST} increasing times from 0 to {MAX_DURATION_S:g} (s)"),
        Key("values", "values", -MAX_ACCEL, MAX_ACCEL,
            text=f"a list of numbers in [-{MAX_ACCEL}, {MAX_ACCEL}] (m/s^2), one per time")),
}
MISSION = (
    Key("name", "label", default=None, shown="M1, M2, ... (by position)"),
    Key("start_s", "number", text="the previous mission's end"),
    Key("end_s", "number", text="a time > start_s and <= duration_s"),
    Key("slots", "section"),
)
"""start_s and end_s are checked against their neighbours by the loader, which says which value it wants."""
SLOT = (
    Key("rho_d_m", "number", 0.0, MAX_RANGE_M, lo_open=True, unit="m"),
    Key("theta_d_deg", "number", -180.0, 180.0, text="an angle in [-180, 180] (deg)", scale=_RAD),
)
CONTROLLER = (
    _solver("dt_s", "dt", "number", lo=1e-3, hi=1.0, unit="s"),
    _solver("horizon_steps", "horizon", "integer", lo=1, hi=1000),
    _solver("u_max_g", "u_max", "number", lo=0.0, hi=10.0, lo_open=True, unit="multiples of g = 9.81 m/s^2",
            scale=G),
    _solver("a_t_min_mps2", "a_t_min", "number_or_null", lo=-10.0 * G, hi=0.0, hi_open=True,
            text="a number in [-u_max, 0) (m/s^2) or null (-u_max)"),
    _solver("a_t_max_mps2", "a_t_max", "number_or_null", lo=0.0, hi=10.0 * G, lo_open=True,
            text="a number in (0, u_max] (m/s^2) or null (u_max)"),
    _solver("a_n_max_mps2", "a_n_max", "number_or_null", lo=0.0, hi=10.0 * G, lo_open=True,
            text="a number in (0, u_max] (m/s^2) or null (u_max)"),
    _solver("p0_diag", "p0_diag", "pair", lo=0.0, hi=MAX_WEIGHT,
            text=f"two numbers in [0, {MAX_WEIGHT:g}] [rho weight, theta weight]"),
    _solver("collision_radius_m", "collision_radius", "number", lo=0.0, hi=MAX_COLLISION_RADIUS_M, unit="m"),
    _solver("collision_buffer_m", "collision_buffer", "number", lo=0.0, hi=100.0, unit="m"),
    _solver("closing_margin_s", "closing_margin", "number", lo=0.0, hi=10.0, unit="s"),
    _solver("mu", "mu", "number", lo=0.0, hi=MAX_WEIGHT),
    _solver("speed_min_mps", "speed_min", "number", lo=0.0, hi=MAX_SPEED_MPS, hi_open=True, unit="m/s"),
    _solver("speed_max_mps", "speed_max", "number", lo=0.0, hi=MAX_SPEED_MPS, lo_open=True, unit="m/s"),
    _solver("mu_speed", "mu_speed", "number", lo=0.0, hi=MAX_WEIGHT),
    _solver("tolerance", "tol", "number", lo=0.0, hi=1.0, lo_open=True, hi_open=True),
    _solver("max_iterations", "max_iter", "integer", lo=1, hi=1000),
    _solver("method", "method", "choice", choices=("gradient", "bb", "lbfgs"),
            text="'gradient' (the paper's), 'bb' (Barzilai-Borwein) or 'lbfgs'"),
    _solver("safety_filter", "safety_filter", "boolean"),
    _solver("offset_free", "offset_free", "boolean"),
    _solver("terminal_braking_weight", "terminal_braking_weight", "number", lo=0.0, hi=MAX_WEIGHT),
    _solver("command_delay_s", "command_delay", "number", lo=0.0, hi=5.0, unit="s"),
    _solver("airframe_lag_t_s", "airframe_lag_t", "number", lo=0.0, hi=10.0, unit="s"),
    _solver("airframe_lag_n_s", "airframe_lag_n", "number", lo=0.0, hi=10.0, unit="s"),
    _solver("safety_horizon_s", "safety_horizon", "number", lo=0.0, hi=60.0, lo_open=True, unit="s"),
    _solver("safety_sigma_k", "safety_sigma_k", "number", lo=0.0, hi=10.0),
    _solver("safety_other_accel_max_mps2", "safety_other_accel_max", "number", lo=0.0, hi=MAX_ACCEL, unit="m/s^2"),
    _solver("safety_teammate_accel_max_mps2", "safety_teammate_accel_max", "number_or_null", lo=0.0, hi=MAX_ACCEL,
            text="a number in [0, safety_other_accel_max_mps2] (m/s^2) or null (as any other vehicle)"),
    _solver("safety_teammate_envelope_residual_mps2", "safety_teammate_envelope_residual", "number_or_null",
            lo=0.0, hi=MAX_ACCEL, text="a number in [0, 100] (m/s^2) or null (the disc alone)"),
    _solver("safety_best_effort", "safety_best_effort", "choice", choices=("longest_clear", "command"),
            text="'longest_clear' (the worst case's longest-clear backup) or 'command' (the NMPC's, in the envelope)"),
    _solver("safety_teammate_horizon_s", "safety_teammate_horizon", "number_or_null", lo=0.0, hi=60.0, lo_open=True,
            text="a number in (0, safety_horizon_s] (s) or null (safety_horizon_s)"),
    _solver("safety_teammate_maneuver_probability", "safety_teammate_maneuver_probability", "number_or_null",
            lo=0.0, hi=1.0, lo_open=True, text="a probability in (0, 1] or null (the estimate and intent only)"),
)
ESTIMATOR = (
    Key("type", "choice", choices=("ekf", "paper"), text="'ekf' (tracking filter) or 'paper' (Eq. 29-31)",
        attr="kind", default=_default(EstimatorModel, "kind")),
    Key("gain", "number", 0.0, 1.0, lo_open=True, unit="1: the paper's Eq. 30", attr="gain",
        default=_default(EstimatorModel, "gain")),
    Key("jerk_psd_m2ps5", "number", 0.0, 1e4, lo_open=True, unit="m^2/s^5", attr="jerk_psd",
        default=_default(EstimatorModel, "jerk_psd")),
    Key("maneuver_jerk_psd_m2ps5", "number", 0.0, 1e4, unit="m^2/s^5, 0: a single filter", attr="maneuver_jerk_psd",
        default=_default(EstimatorModel, "maneuver_jerk_psd")),
    Key("others_maneuver_jerk_psd_m2ps5", "number_or_null", 0.0, 1e4, lo_open=True,
        text="a number in (0, 1e4] (m^2/s^5), or null (as maneuver_jerk_psd_m2ps5)", attr="others_maneuver_jerk_psd",
        default=_default(EstimatorModel, "others_maneuver_jerk_psd")),
    Key("maneuver_tau_s", "number", 0.0, lo_open=True, text="a number > 0 (s), .inf to hold the estimate (Eq. 32)",
        attr="maneuver_tau", default=_default(EstimatorModel, "maneuver_tau")),
    Key("others_maneuver_tau_s", "number_or_null", 0.0, lo_open=True,
        text="a number > 0 (s), .inf to hold, or null (as maneuver_tau_s)", attr="others_maneuver_tau",
        default=_default(EstimatorModel, "others_maneuver_tau")),
    Key("margin_sigmas", "number", 0.0, 10.0, attr="margin_sigmas", default=_default(EstimatorModel, "margin_sigmas")),
)
SENSORS = (
    Key("range_noise_m", "number", 0.0, 1000.0, unit="m", attr="range_noise",
        default=_default(SensorModel, "range_noise")),
    Key("los_noise_deg", "number", 0.0, 30.0, unit="deg", attr="los_noise", scale=_RAD,
        default=_default(SensorModel, "los_noise") / _RAD),
    Key("dropout_probability", "number", 0.0, 1.0, hi_open=True, attr="dropout",
        default=_default(SensorModel, "dropout")),
    Key("rates", "choice", choices=("measured", "estimated"), text="'measured' or 'estimated'", attr="rates",
        default=_default(SensorModel, "rates")),
    Key("max_range_m", "number", 0.0, MAX_RANGE_M, lo_open=True, unit="m", attr="max_range",
        default=_default(SensorModel, "max_range")),
    Key("follower_range_m", "number", 0.0, MAX_RANGE_M, lo_open=True, unit="m", attr="follower_range",
        default=_default(SensorModel, "follower_range")),
    Key("fov_deg", "number", 0.0, 360.0, lo_open=True, unit="deg", attr="fov", scale=_RAD,
        default=_default(SensorModel, "fov") / _RAD),
    Key("latency_s", "number", 0.0, 10.0, unit="s", attr="latency_s", default=_default(SensorModel, "latency_s")),
    Key("rate_hz", "number_or_null", 0.0, 1000.0, lo_open=True,
        text="a rate in (0, 1000] (Hz) or null (every step)", attr="rate_hz", default=_default(SensorModel, "rate_hz")),
    Key("range_noise_ref_m", "number_or_null", 0.0, MAX_RANGE_M, lo_open=True,
        text=f"a range in (0, {MAX_RANGE_M:g}] (m) or null (constant noise)", attr="range_noise_ref",
        default=_default(SensorModel, "range_noise_ref")),
    Key("range_noise_exponent", "number", 0.0, 4.0, attr="range_noise_exponent",
        default=_default(SensorModel, "range_noise_exponent")),
    Key("latency_compensation", "boolean", attr="latency_compensation",
        default=_default(SensorModel, "latency_compensation")),
)
COMMUNICATION = (
    Key("failure_at_s", "number_or_null", 0.0, MAX_DURATION_S, text=f"a time in [0, {MAX_DURATION_S:g}] (s) or null",
        default=_default(Scenario, "comm_failure_at")),
    Key("latency_s", "number", 0.0, 60.0, unit="s", attr="latency_s", default=_default(RadioModel, "latency_s")),
    Key("loss_probability", "number", 0.0, 1.0, attr="loss_probability",
        default=_default(RadioModel, "loss_probability")),
    Key("intent_max_age_s", "number", 0.0, 60.0, unit="s", attr="intent_max_age_s",
        default=_default(RadioModel, "intent_max_age_s")),
    Key("intent_fade_s", "number", 0.0, 60.0, unit="s", attr="intent_fade_s",
        default=_default(RadioModel, "intent_fade_s")),
    Key("burst", "section"),
)
"""failure_at_s fills Scenario.comm_failure_at, the others RadioModel (burst: BURST, absent: independent losses)."""
BURST = (
    Key("p_good_to_bad", "number", 0.0, 1.0, attr="p_good_to_bad", default=_default(Burst, "p_good_to_bad")),
    Key("p_bad_to_good", "number", 0.0, 1.0, lo_open=True, attr="p_bad_to_good",
        default=_default(Burst, "p_bad_to_good")),
    Key("loss_bad", "number", 0.0, 1.0, attr="loss_bad", default=_default(Burst, "loss_bad")),
)
TRUTH = (
    Key("model", "choice", choices=("point_mass", "jsbsim"), attr="model", default=_default(TruthModel, "model"),
        text="'point_mass' (the controller's own model) or 'jsbsim' (a 6-DOF aircraft behind an autopilot)"),
    Key("aircraft", "label", attr="aircraft", default=_default(TruthModel, "aircraft")),
    Key("altitude_m", "number", 0.0, 20000.0, lo_open=True, unit="m above the ground", attr="altitude",
        default=_default(TruthModel, "altitude")),
    Key("energy_band_m", "number", 0.0, 500.0, unit="m, 0: off", attr="energy_band",
        default=_default(TruthModel, "energy_band")),
)
MAX_WIND_MPS = 50.0
"""abs(steady wind component) [m/s]: about 100 kt, beyond what a light aircraft flies in."""
WIND = (
    Key("north_mps", "number", -MAX_WIND_MPS, MAX_WIND_MPS, unit="m/s, > 0: the air moves north", attr="north",
        default=_default(WindModel, "north")),
    Key("east_mps", "number", -MAX_WIND_MPS, MAX_WIND_MPS, unit="m/s, > 0: the air moves east", attr="east",
        default=_default(WindModel, "east")),
    Key("turbulence", "choice", choices=("none", "light", "moderate", "severe"), attr="turbulence",
        text="'none', 'light', 'moderate' or 'severe' (MIL-F-8785C)", default=_default(WindModel, "turbulence")),
)
"""wind: the steady wind (north, east components of the air's velocity) and the Dryden turbulence level."""
REF_MODES = ("nmpcf", "nmpcf-m", "nmpcf-zero")
METRICS = tuple(Key(k, "number", 0.0, MAX_REFERENCE, text=f"a number in [0, {MAX_REFERENCE:g}] (m) or absent",
                    default=None, shown="none") for k in ("terminal_distance_m", "min_distance_m"))
"""reference.<mode>.<mission>.<follower>: published values printed beside ours."""


def names(keys: tuple[Key, ...]) -> tuple[str, ...]:
    """The keys allowed in a mapping, in the order the errors list them."""
    return tuple(k.name for k in keys)


def documented_keys() -> dict[str, Key]:
    """Every leaf key as config/scenarios/README.md spells its path (<...>: a name chosen in the file)."""
    groups: list[tuple[str, tuple[Key, ...]]] = [
        ("", TOP), ("leader.", LEADER), ("followers.<name>.", FOLLOWER), ("intruders.<name>.", INTRUDER),
        ("intruders.<name>.pursuit.", PURSUIT),
        ("leader.acceleration.<axis>.", AXIS),
        *[("leader.acceleration.<axis>.", keys) for keys in PROFILES.values()],
        ("missions[].", MISSION), ("missions[].slots.<follower>.", SLOT), ("controller.", CONTROLLER),
        ("estimator.", ESTIMATOR), ("sensors.", SENSORS), ("communication.", COMMUNICATION),
        ("communication.burst.", BURST), ("truth.", TRUTH), ("wind.", WIND),
        ("reference.<mode>.<mission>.<follower>.", METRICS)]
    return {prefix + k.name: k for prefix, keys in groups for k in keys if k.kind != "section"}
