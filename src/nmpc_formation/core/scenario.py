"""Scenario files (YAML): vehicles, leader profile, missions, controller and sensor settings, validated.

Every invalid entry is refused with one ``ScenarioError`` naming the file, the key path, the value
and what is allowed. The schema is documented in ``config/scenarios/README.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml
from numpy.typing import NDArray

from .dynamics import state_from_velocity
from .errors import ScenarioError
from .profiles import AccelProfile, AxisProfile, Constant, DampedSine, PiecewiseConstant
from .solver import SolverSettings

__all__ = ["Scenario", "Vehicle", "Mission", "SensorModel", "EstimatorModel", "load_scenario", "parse_scenario",
           "read_yaml", "G"]

G = 9.81
"""Gravity [m/s^2], as the paper gives it."""

# Upper bounds: what a real mission could need, and no more (config/scenarios/README.md says why).
MAX_DURATION_S = 86400.0
"""A day [s]: the longest run, radio failure time and profile time."""
MAX_STEPS = 1_000_000
"""Steps of one run (a day at dt = 0.1 s is 864,000): the record of the run is kept in memory."""
MAX_FOLLOWER_STEPS = 2_000_000
"""Steps x followers of one run: the solves a run asks for (and its record, which grows with both)."""
MAX_FOLLOWERS = 16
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
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,62}")
_NAME = ("a ROS name token: 1 to 63 letters, digits or '_', not starting with a digit, without '__' "
         "(reserved by ROS, as in __ns)")
"""Vehicle names become ROS namespaces (/F1/...) and node names: refused at load, not in the nodes."""
_ACCEL = f"a number in [-{MAX_ACCEL:g}, {MAX_ACCEL:g}] (m/s^2)"
_REF_MODES = ("nmpcf", "nmpcf-m", "nmpcf-zero")
_REF_METRICS = ("terminal_distance_m", "min_distance_m")


@dataclass(frozen=True)
class Vehicle:
    name: str
    initial: NDArray[np.float64] = field(compare=False)
    """(4,) [X (m), Y (m), V (m/s), gamma (rad)]."""


@dataclass(frozen=True)
class Mission:
    name: str
    start: float
    end: float
    slots: dict[str, tuple[float, float]]
    """follower -> (rho_d [m], theta_d [rad]) in the leader frame (Table 1)."""


@dataclass(frozen=True)
class SensorModel:
    range_noise: float = 0.0
    """1-sigma range noise [m]."""
    los_noise: float = 0.0
    """1-sigma LOS angle noise [rad]."""
    dropout: float = 0.0
    """Probability that one measurement (one follower, one other vehicle, one step) is lost."""
    rates: str = "measured"
    """'measured': rho_dot, lambda_dot come from the sensor (ideal); 'estimated': onboard filter."""
    max_range: float = 10000.0
    """Sensor range [m]: a vehicle measured beyond it is not measured at all (a dropout)."""


@dataclass(frozen=True)
class EstimatorModel:
    """How every follower estimates the other vehicles (``estimator:`` block of a scenario)."""

    kind: str = "ekf"
    """'ekf': the tracking filter of core.tracker (the default); 'paper': Eq. 29-31 as printed."""
    gain: float = 1.0
    """'paper' only: share of Eq. 30's correction taken per step (1: as printed; < 1 low-pass)."""
    jerk_psd: float = 1.0
    """'ekf': density of the other vehicles' acceleration random walk [m^2/s^5]."""
    maneuver_tau: float = 10.0
    """Decay time constant of an estimated acceleration over the horizon [s] (inf: held, Eq. 32)."""
    margin_sigmas: float = 3.0
    """'ekf': collision radius grows by this many sigma of each track's position estimate."""


@dataclass(frozen=True)
class Scenario:
    name: str
    duration: float
    leader: Vehicle
    leader_profile: AccelProfile
    followers: tuple[Vehicle, ...]
    missions: tuple[Mission, ...]
    controller: SolverSettings
    sensors: SensorModel
    seed: int = 0
    comm_failure_at: float | None = None
    """Time [s] from which no intent is delivered (None: never)."""
    truth_substeps: int = 1
    estimator: EstimatorModel = field(default_factory=EstimatorModel)
    """How the followers estimate the others (NMPCF-M), see EstimatorModel."""
    reference: dict[str, Any] = field(default_factory=dict, compare=False)
    """Published results to print beside ours: mode -> mission -> follower -> metric -> value."""
    source: str = "<memory>"

    @property
    def names(self) -> tuple[str, ...]:
        """All vehicle names, leader first."""
        return (self.leader.name,) + tuple(f.name for f in self.followers)

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.controller.dt))

    def mission_at(self, t: float) -> Mission:
        """The mission active at time t [s] (the last one stays active past its end)."""
        for m in self.missions:
            if m.start <= t < m.end:
                return m
        return self.missions[-1] if t >= self.missions[-1].end else self.missions[0]


class _Node:
    """A mapping being read: pops known keys, then refuses whatever is left."""

    def __init__(self, data: Any, path: str, src: str) -> None:
        self.path, self.src = path, src
        if not isinstance(data, dict):
            self.fail(path or "<top>", data, "a mapping of keys")
        self.data = dict(data)

    def fail(self, key: str, value: Any, allowed: str) -> None:
        msg = f"scenario {self.src}: key '{key}' = {value!r}: must be {allowed}"
        raise ScenarioError(msg)

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def get(self, name: str, conv: Callable[[Any], Any], allowed: str, default: Any = ..., check: Callable[[Any], bool] | None = None) -> Any:
        if name not in self.data:
            if default is ...:
                msg = f"scenario {self.src}: key '{self.key(name)}' is missing: it must be {allowed}"
                raise ScenarioError(msg)
            return default
        raw = self.data.pop(name)
        try:
            value = conv(raw)
        except (TypeError, ValueError):
            self.fail(self.key(name), raw, allowed)
        if check is not None and not check(value):
            self.fail(self.key(name), raw, allowed)
        return value

    def child(self, name: str, default: Any = ...) -> _Node:
        if name not in self.data and default is not ...:
            return _Node(default, self.key(name), self.src)
        if name not in self.data:
            msg = f"scenario {self.src}: key '{self.key(name)}' is missing"
            raise ScenarioError(msg)
        return _Node(self.data.pop(name), self.key(name), self.src)

    def done(self, allowed: tuple[str, ...]) -> None:
        if self.data:
            extra = sorted(self.data)[0]
            msg = (f"scenario {self.src}: unknown key '{self.key(str(extra))}' (allowed here: "
                   f"{', '.join(allowed)})")
            raise ScenarioError(msg)


def _num(x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError
    v = float(x)
    if math.isnan(v):
        raise ValueError
    return v


def _int(x: Any) -> int:
    if isinstance(x, bool) or not isinstance(x, int):
        raise TypeError
    return int(x)


def _finite(v: float) -> bool:
    return math.isfinite(v)


def _accel(v: float) -> bool:
    return abs(v) <= MAX_ACCEL


def _text(x: Any) -> str:
    if not isinstance(x, str):
        raise TypeError
    return x


def _mapping(x: Any) -> dict[Any, Any]:
    if not isinstance(x, dict):
        raise TypeError
    return x


def _is_name(x: Any) -> bool:
    """A vehicle name that is a valid ROS name token (node name, namespace)."""
    return isinstance(x, str) and _NAME_RE.fullmatch(x) is not None and "__" not in x


def _controller(cn: _Node, **kw: Any) -> SolverSettings:
    """SolverSettings from the controller keys; their joint conditions refused like a single key."""
    if not kw["speed_min"] < kw["speed_max"]:
        cn.fail(cn.key("speed_min_mps"), kw["speed_min"],
                f"below controller.speed_max_mps ({kw['speed_max']:g} m/s)")
    try:
        return SolverSettings(**kw)
    except ValueError as exc:
        msg = f"scenario {cn.src}: key '{cn.path}': {exc}"
        raise ScenarioError(msg) from None


def _reference(node: _Node, missions: tuple[str, ...], followers: set[str]) -> dict[str, Any]:
    """The published values: mode -> mission -> follower -> {terminal_distance_m, min_distance_m} (m)."""
    out: dict[str, Any] = {}
    for mode in list(node.data):
        if mode not in _REF_MODES:
            node.fail(node.key(str(mode)), mode, f"a mode, one of {', '.join(_REF_MODES)}")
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
                vals = {k: vn.get(k, _num, f"a number in [0, {MAX_REFERENCE:g}] (m) or absent", None,
                                  lambda v: 0 <= v <= MAX_REFERENCE) for k in _REF_METRICS}
                vn.done(_REF_METRICS)
                out[mode][str(mission)][f] = {k: v for k, v in vals.items() if v is not None}
    return out


def _axis(node: _Node) -> AxisProfile:
    kind = node.get("type", str, "one of constant, damped_sine, piecewise_constant",
                    check=lambda s: s in ("constant", "damped_sine", "piecewise_constant"))
    if kind == "constant":
        prof: AxisProfile = Constant(node.get("value", _num, _ACCEL, check=_accel))
        node.done(("type", "value"))
    elif kind == "damped_sine":
        prof = DampedSine(
            c=node.get("c", _num, _ACCEL, 0.0, _accel),
            amplitude=node.get("amplitude", _num, _ACCEL, 0.0, _accel),
            tau=node.get("tau_s", _num, "a number > 0 (s), .inf for no decay", math.inf, lambda v: v > 0),
            omega=node.get("omega_radps", _num, "a number in [-100, 100] (rad/s)", 1.0, lambda v: abs(v) <= 100),
            phi=node.get("phi_rad", _num, "a number in [-2 pi, 2 pi] (rad)", 0.0, lambda v: abs(v) <= math.tau))
        node.done(("type", "c", "amplitude", "tau_s", "omega_radps", "phi_rad"))
    else:
        times = node.get("times_s", lambda v: tuple(_num(x) for x in v), f"a list of at most {MAX_LIST} increasing times from 0 to {MAX_DURATION_S:g} (s)",
                         check=lambda v: 1 <= len(v) <= MAX_LIST and v[0] == 0 and v[-1] <= MAX_DURATION_S
                         and all(b > a for a, b in zip(v, v[1:])))
        values = node.get("values", lambda v: tuple(_num(x) for x in v), f"a list of numbers in [-{MAX_ACCEL}, {MAX_ACCEL}] (m/s^2), one per time",
                          check=lambda v: len(v) == len(times) and all(map(_accel, v)))
        prof = PiecewiseConstant(times, values)
        node.done(("type", "times_s", "values"))
    return prof


def _initial(node: _Node, name: str) -> NDArray[np.float64]:
    v = node.get(name, lambda x: [_num(e) for e in x], f"a list [Vx (m/s), Vy (m/s), X (m), Y (m)] with speed in (0, {MAX_SPEED_MPS:g}] m/s and abs(X), "
                 f"abs(Y) <= {MAX_POSITION_M:g} m",
                 check=lambda x: len(x) == 4 and all(map(_finite, x)) and 0 < math.hypot(x[0], x[1]) <= MAX_SPEED_MPS
                 and abs(x[2]) <= MAX_POSITION_M and abs(x[3]) <= MAX_POSITION_M)
    return state_from_velocity(*v)


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) into a ``Scenario``."""
    top = _Node(data, "", source)
    name = top.get("name", str, "a string", "scenario")
    _ = top.get("description", str, "a string", "")
    duration = top.get("duration_s", _num, f"a number in (0, {MAX_DURATION_S:g}] (s, a day)", check=lambda v: 0 < v <= MAX_DURATION_S)
    seed = top.get("seed", _int, "an integer in [0, 2^32 - 1]", 0, lambda v: 0 <= v < 2**32)

    ln = top.child("leader")
    leader_name = ln.get("name", _text, _NAME, "leader", _is_name)
    leader = Vehicle(leader_name, _initial(ln, "initial"))
    an = ln.child("acceleration")
    profile = AccelProfile(_axis(an.child("tangential")), _axis(an.child("normal")))
    an.done(("tangential", "normal"))
    ln.done(("name", "initial", "acceleration"))

    fn = top.child("followers")
    if not fn.data or len(fn.data) > MAX_FOLLOWERS:
        fn.fail("followers", f"{len(fn.data)} followers", f"a mapping of 1 to {MAX_FOLLOWERS} follower names to their settings")
    followers = []
    for fname in list(fn.data):
        if not _is_name(fname):
            fn.fail(fn.key(str(fname)), fname, f"a follower name that is {_NAME}")
        f = fn.child(fname)
        if fname == leader_name:
            f.fail(f.path, fname, "a name different from the leader's")
        followers.append(Vehicle(str(fname), _initial(f, "initial")))
        f.done(("initial",))
    fnames = {f.name for f in followers}

    cn = top.child("controller", {})
    u_max = cn.get("u_max_g", _num, "a number in (0, 10] (multiples of g = 9.81 m/s^2)", 2.0, lambda v: 0 < v <= 10) * G
    p0 = cn.get("p0_diag", lambda v: tuple(_num(x) for x in v), f"two numbers in [0, {MAX_WEIGHT:g}] [rho weight, theta weight]",
                (1.0, 5000.0), lambda v: len(v) == 2 and all(0 <= x <= MAX_WEIGHT for x in v))
    method = cn.get("method", str, "'gradient' (the paper's), 'bb' (Barzilai-Borwein) or 'lbfgs'", "lbfgs",
                    lambda v: v in ("gradient", "bb", "lbfgs"))
    controller = _controller(
        cn, dt=cn.get("dt_s", _num, "a number in [0.001, 1] (s)", 0.1, lambda v: 1e-3 <= v <= 1),
        horizon=cn.get("horizon_steps", _int, "an integer in [1, 1000]", 50, lambda v: 1 <= v <= 1000),
        u_max=u_max, p0_diag=p0,  # type: ignore[arg-type]
        collision_radius=cn.get("collision_radius_m", _num, f"a number in [0, {MAX_COLLISION_RADIUS_M:g}] (m)", 30.0, lambda v: 0 <= v <= MAX_COLLISION_RADIUS_M),
        collision_buffer=cn.get("collision_buffer_m", _num, "a number in [0, 100] (m)", 5.0, lambda v: 0 <= v <= 100),
        closing_margin=cn.get("closing_margin_s", _num, "a number in [0, 10] (s)", 0.3, lambda v: 0 <= v <= 10),
        mu=cn.get("mu", _num, f"a number in [0, {MAX_WEIGHT:g}]", 1.0e4, lambda v: 0 <= v <= MAX_WEIGHT),
        speed_min=cn.get("speed_min_mps", _num, f"a number in [0, {MAX_SPEED_MPS:g}) (m/s)", 15.0, lambda v: 0 <= v < MAX_SPEED_MPS),
        speed_max=cn.get("speed_max_mps", _num, f"a number in (0, {MAX_SPEED_MPS:g}] (m/s)", 60.0, lambda v: 0 < v <= MAX_SPEED_MPS),
        mu_speed=cn.get("mu_speed", _num, f"a number in [0, {MAX_WEIGHT:g}]", 1.0e4, lambda v: 0 <= v <= MAX_WEIGHT),
        tol=cn.get("tolerance", _num, "a number > 0", 1.0e-7, lambda v: 0 < v < 1),
        max_iter=cn.get("max_iterations", _int, "an integer in [1, 1000]", 200, lambda v: 1 <= v <= 1000),
        method=method)
    cn.done(("dt_s", "horizon_steps", "u_max_g", "p0_diag", "collision_radius_m", "collision_buffer_m",
             "closing_margin_s", "mu", "speed_min_mps", "speed_max_mps", "mu_speed", "tolerance", "max_iterations", "method"))
    en = top.child("estimator", {})
    estimator = EstimatorModel(
        kind=en.get("type", str, "'ekf' (tracking filter) or 'paper' (Eq. 29-31)", "ekf", lambda v: v in ("ekf", "paper")),
        gain=en.get("gain", _num, "a number in (0, 1] (1: the paper's Eq. 30)", 1.0, lambda v: 0 < v <= 1),
        jerk_psd=en.get("jerk_psd_m2ps5", _num, "a number in (0, 1e4] (m^2/s^5)", 1.0, lambda v: 0 < v <= 1e4),
        maneuver_tau=en.get("maneuver_tau_s", _num, "a number > 0 (s), .inf to hold the estimate (Eq. 32)", 10.0,
                            lambda v: v > 0),
        margin_sigmas=en.get("margin_sigmas", _num, "a number in [0, 10]", 3.0, lambda v: 0 <= v <= 10))
    en.done(("type", "gain", "jerk_psd_m2ps5", "maneuver_tau_s", "margin_sigmas"))
    if abs(duration / controller.dt - round(duration / controller.dt)) > 1e-6:
        top.fail("duration_s", duration, f"a whole number of sampling times (controller.dt_s = {controller.dt})")
    steps = round(duration / controller.dt)
    if steps < 1:
        top.fail("duration_s", duration, f"at least one sampling time (controller.dt_s = {controller.dt} s)")
    if steps > MAX_STEPS:
        top.fail("duration_s", duration, f"at most {MAX_STEPS} sampling times (controller.dt_s = {controller.dt} s)"
                 f": this is {steps}")
    if steps * len(followers) > MAX_FOLLOWER_STEPS:
        top.fail("duration_s", duration, f"at most {MAX_FOLLOWER_STEPS} steps x followers: {steps} steps (controller"
                 f".dt_s = {controller.dt} s) x {len(followers)} followers is {steps * len(followers)}")

    sn = top.child("sensors", {})
    sensors = SensorModel(
        range_noise=sn.get("range_noise_m", _num, "a number in [0, 1000] (m)", 0.0, lambda v: 0 <= v <= 1000),
        los_noise=math.radians(sn.get("los_noise_deg", _num, "a number in [0, 30] (deg)", 0.0, lambda v: 0 <= v <= 30)),
        dropout=sn.get("dropout_probability", _num, "a number in [0, 1)", 0.0, lambda v: 0 <= v < 1),
        rates=sn.get("rates", str, "'measured' or 'estimated'", "measured", lambda v: v in ("measured", "estimated")),
        max_range=sn.get("max_range_m", _num, f"a number in (0, {MAX_RANGE_M:g}] (m)", 10000.0, lambda v: 0 < v <= MAX_RANGE_M))
    sn.done(("range_noise_m", "los_noise_deg", "dropout_probability", "rates", "max_range_m"))

    comm = top.child("communication", {})
    failure = comm.get("failure_at_s", lambda v: None if v is None else _num(v), f"a time in [0, {MAX_DURATION_S:g}] (s) or null", None,
                       lambda v: v is None or 0 <= v <= MAX_DURATION_S)
    comm.done(("failure_at_s",))

    mn = top.get("missions", list, f"a list of 1 to {MAX_LIST} missions", check=lambda v: 1 <= len(v) <= MAX_LIST)
    missions = []
    prev_end = 0.0
    for i, raw in enumerate(mn):
        m = _Node(raw, f"missions[{i}]", source)
        mname = m.get("name", str, "a string", f"M{i + 1}")
        start = m.get("start_s", _num, f"the previous mission's end ({prev_end} s)", check=lambda v: v == prev_end)
        end = m.get("end_s", _num, f"a time > start_s and <= duration_s ({duration} s)",
                    check=lambda v: start < v <= duration + 1e-9)
        sl = m.child("slots")
        slots = {}
        for fname in list(sl.data):
            if fname not in fnames:
                sl.fail(sl.key(str(fname)), fname, f"one of the followers {sorted(fnames)}")
            s = sl.child(fname)
            slots[str(fname)] = (s.get("rho_d_m", _num, f"a number in (0, {MAX_RANGE_M:g}] (m)", check=lambda v: 0 < v <= MAX_RANGE_M),
                                 math.radians(s.get("theta_d_deg", _num, "an angle in [-180, 180] (deg)",
                                                    check=lambda v: -180 <= v <= 180)))
            s.done(("rho_d_m", "theta_d_deg"))
        for fname in sorted(fnames - set(slots)):
            sl.fail(sl.key(fname), None, "a slot {rho_d_m, theta_d_deg}: every follower needs one in every mission")
        m.done(("name", "start_s", "end_s", "slots"))
        missions.append(Mission(mname, start, end, slots))
        prev_end = end
    if abs(prev_end - duration) > 1e-9:
        top.fail(f"missions[{len(mn) - 1}].end_s", prev_end, f"equal to duration_s ({duration} s)")
    substeps = top.get("truth_substeps", _int, "an integer in [1, 100]", 1, lambda v: 1 <= v <= 100)
    reference = top.get("reference", _mapping, "a mapping mode -> mission -> follower -> metrics", {})
    reference = _reference(_Node(reference, "reference", source), tuple(m.name for m in missions), fnames)
    top.done(("name", "description", "duration_s", "seed", "leader", "followers", "controller", "estimator",
              "sensors",
              "communication", "missions", "truth_substeps", "reference"))
    return Scenario(name=name, duration=duration, leader=leader, leader_profile=profile, followers=tuple(followers),
                    missions=tuple(missions), controller=controller, sensors=sensors, seed=seed,
                    comm_failure_at=failure, truth_substeps=substeps, estimator=estimator,
                    reference=reference, source=source)


MAX_FILE_BYTES = 1 << 20
"""A scenario file is a few kB; anything above 1 MiB is not one (and /dev/zero would never end)."""

_FLOAT_1_2 = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
"""Floats in exponent form without a dot (1e-3): YAML 1.2 numbers that YAML 1.1 (PyYAML) reads as strings."""


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key: Any, line: int, first: int) -> None:
        super().__init__(f"duplicate key {key!r}")
        self.key, self.line, self.first = key, line, first


class _Loader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses a key given twice in one mapping (PyYAML keeps the last silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class says so
                continue
            line = key_node.start_mark.line + 1
            if first is not None:
                raise _DuplicateKey(key, line, first)
            seen[key] = line
        return super().construct_mapping(node, deep)


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789"))


def read_yaml(path: str | Path) -> Any:
    """The YAML document of a scenario file, or ScenarioError with one line (unreadable, too large, not
    UTF-8, not YAML, a key twice, nested too deeply). Also reads 1e-3 as a number."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        msg = f"scenario {p}: cannot be read ({exc.strerror or exc})"
        raise ScenarioError(msg) from None
    if len(raw) > MAX_FILE_BYTES:
        msg = f"scenario {p}: larger than {MAX_FILE_BYTES} bytes: must be a scenario YAML file (a few kB)"
        raise ScenarioError(msg)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        msg = (f"scenario {p}: byte 0x{raw[exc.start]:02x} at offset {exc.start} is not UTF-8: must be a UTF-8 "
               "text file")
        raise ScenarioError(msg) from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader
    except _DuplicateKey as exc:
        msg = (f"scenario {p}: key '{exc.key}' at line {exc.line} is given twice (first at line {exc.first}): "
               "each key must appear once in its mapping")
        raise ScenarioError(msg) from None
    except yaml.reader.ReaderError as exc:
        msg = f"scenario {p}: character #x{exc.character:04x} at offset {exc.position}: must be a YAML text file"
        raise ScenarioError(msg) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        msg = f"scenario {p}: not valid YAML{where}"
        raise ScenarioError(msg) from None
    except RecursionError:
        msg = f"scenario {p}: nested too deeply to read: must be a scenario mapping a few levels deep"
        raise ScenarioError(msg) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file; raises ScenarioError with a one-line message."""
    return parse_scenario(read_yaml(path), str(Path(path)))
