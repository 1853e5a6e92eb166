"""Invalid versions of every message a follower reads, each made invalid on purpose, and a seeded fuzzer.

A mutation takes a valid message of step k and returns it broken in one named way. ``MALFORMED`` holds the
mutations a follower must refuse from the message alone (NaN, Inf, negative range, wrong frame, wrong
names or lengths, stamps off the time grid or before 0, intents with impossible accelerations or uneven
times); ``CONTEXTUAL`` those that need the follower's own context (stamps out of order or from the
future, absurd but finite ranges and speeds, intents of the wrong length).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Duration, Time
from rosgraph_msgs.msg import Clock

from nmpc_formation.ros import convert

__all__ = ["Mutation", "MALFORMED", "CONTEXTUAL", "Fuzzer", "TOPIC_KINDS", "template_clock"]

TOPIC_KINDS = ("nav", "polar", "intent", "clock")


@dataclass(frozen=True)
class Mutation:
    kind: str
    """nav | polar | intent | clock."""
    name: str
    apply: Callable[[object, int, float, np.random.Generator], object]


def _stamp_ns(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _off_grid(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    msg.header.stamp = _stamp_ns(convert.dt_ns(dt) * k + int(rng.integers(5, 45)) * 1_000_000)
    return msg


def _negative(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    msg.header.stamp = Time(sec=-int(rng.integers(1, 1000)), nanosec=0)
    return msg


def _stamp_steps(delta: Callable[[np.random.Generator], int]):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        msg.header.stamp = convert.stamp_of(max(k + delta(rng), 0), dt)
        return msg
    return f


def _bad(rng: np.random.Generator) -> float:
    return float(rng.choice([math.nan, math.inf, -math.inf]))


def _set(path: str, value: Callable[[np.random.Generator], float]):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        obj = msg
        *head, last = path.split(".")
        for part in head:
            obj = getattr(obj, part)
        setattr(obj, last, value(rng))
        return msg
    return f


def _frame(attr: str):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        obj = msg.header if attr == "frame_id" else msg
        setattr(obj, attr, str(rng.choice(["map", "", "odom", "F9/base_link", "world "])))
        return msg
    return f


# --- nav -----------------------------------------------------------------------------------------------

def _quat_scale(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    o = msg.pose.pose.orientation
    s = float(rng.choice([0.0, 0.5, 2.0, 1.01]))
    o.x, o.y, o.z, o.w = o.x * s, o.y * s, o.z * s, o.w * s
    return msg


NAV_MALFORMED = [
    Mutation("nav", "speed not finite", _set("twist.twist.linear.x", _bad)),
    Mutation("nav", "orientation not finite", _set("pose.pose.orientation.z", _bad)),
    Mutation("nav", "orientation not a unit quaternion", _quat_scale),
    Mutation("nav", "wrong header.frame_id", _frame("frame_id")),
    Mutation("nav", "wrong child_frame_id", _frame("child_frame_id")),
    Mutation("nav", "stamp off the dt grid", _off_grid),
    Mutation("nav", "stamp before 0", _negative),
]
NAV_CONTEXTUAL = [
    Mutation("nav", "stamp out of order", _stamp_steps(lambda r: -int(r.integers(1, 20)))),
    Mutation("nav", "stamp from the future", _stamp_steps(lambda r: int(r.integers(2, 100000)))),
    Mutation("nav", "absurd speed", _set("twist.twist.linear.x", lambda r: float(r.choice([-1, 1]) * r.uniform(1e4, 1e300)))),
]


# --- polar ---------------------------------------------------------------------------------------------

def _polar_value(col: str, value: Callable[[np.random.Generator], float], field: str = "position"):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        names = list(msg.name)
        idx = [i for i, n in enumerate(names) if n.endswith("/" + col)]
        vals = list(getattr(msg, field))
        if not idx or len(vals) != len(names):
            return msg  # already broken (names or lengths)
        vals[int(rng.choice(idx))] = value(rng)
        setattr(msg, field, vals)
        return msg
    return f


def _polar_half_nan(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    pos = list(msg.position)
    if not pos:
        return msg  # already broken (lengths)
    pos[int(rng.integers(0, len(pos)))] = math.nan
    msg.position = pos
    return msg


def _polar_names(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    names = list(msg.name)
    choice = int(rng.integers(0, 4))
    if choice == 0:
        names[int(rng.integers(0, len(names)))] = "F9/range"
    elif choice == 1:
        names[1] = names[0]
    elif choice == 2:
        names = names[:-2]
        msg.position = list(msg.position)[:-2]
        msg.velocity = list(msg.velocity)[:-2]
    else:
        names[0] = names[0].replace("/range", "/bearing")
    msg.name = names
    return msg


def _polar_lengths(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    if rng.random() < 0.5:
        msg.position = list(msg.position)[: int(rng.integers(0, len(msg.position)))]
    else:
        msg.velocity = list(msg.velocity) + [0.0] * int(rng.integers(1, 4))
    return msg


POLAR_MALFORMED = [
    Mutation("polar", "range or LOS alone NaN", _polar_half_nan),
    Mutation("polar", "range infinite", _polar_value("range", lambda r: float(r.choice([math.inf, -math.inf])))),
    Mutation("polar", "LOS infinite", _polar_value("los", lambda r: float(r.choice([math.inf, -math.inf])))),
    Mutation("polar", "rate infinite", _polar_value("range", lambda r: math.inf, "velocity")),
    Mutation("polar", "range <= 0", _polar_value("range", lambda r: -float(r.choice([0.0, 1.0, 1e6])))),
    Mutation("polar", "wrong names", _polar_names),
    Mutation("polar", "lengths do not match the names", _polar_lengths),
    Mutation("polar", "wrong header.frame_id", _frame("frame_id")),
    Mutation("polar", "stamp off the dt grid", _off_grid),
    Mutation("polar", "stamp before 0", _negative),
]
POLAR_CONTEXTUAL = [
    Mutation("polar", "absurd range", _polar_value("range", lambda r: float(r.uniform(1e6, 1e300)))),
    Mutation("polar", "LOS far outside (-pi, pi]", _polar_value("los", lambda r: float(r.uniform(1e3, 1e12)))),
    Mutation("polar", "stamp out of order", _stamp_steps(lambda r: -int(r.integers(1, 20)))),
    Mutation("polar", "stamp from the future", _stamp_steps(lambda r: int(r.integers(2, 100000)))),
]


# --- intent --------------------------------------------------------------------------------------------

def _intent_accel(value: Callable[[np.random.Generator], float]):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        if not msg.points or not msg.points[0].accelerations:
            return msg  # already broken by another mutation
        p = msg.points[0] if not all(q.accelerations for q in msg.points) else msg.points[int(rng.integers(0, len(msg.points)))]
        lin = p.accelerations[0].linear
        if rng.random() < 0.5:
            lin.x = value(rng)
        else:
            lin.y = value(rng)
        return msg
    return f


def _intent_joint(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    options = [[], ["F9"], ["leader", "F1"], [""]]
    msg.joint_names = options[int(rng.integers(0, len(options)))]
    return msg


def _intent_times(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    if len(msg.points) < 2:
        return msg  # already broken (no points)
    i = int(rng.integers(1, len(msg.points)))
    msg.points[i].time_from_start = Duration(sec=int(rng.integers(0, 3)), nanosec=int(rng.integers(1, 999)) * 1_000_000 + 7)
    return msg


def _intent_no_points(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    msg.points = []
    return msg


def _intent_no_accel(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    if not msg.points:
        return msg
    msg.points[int(rng.integers(0, len(msg.points)))].accelerations = []
    return msg


def _intent_length(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    n = int(rng.choice([1, 2, 7, 500]))
    pts = list(msg.points)
    while len(pts) < n:
        p = copy.deepcopy(pts[-1])
        ns = len(pts) * convert.dt_ns(dt)
        p.time_from_start = Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        pts.append(p)
    msg.points = pts[:n]
    return msg


INTENT_MALFORMED = [
    Mutation("intent", "acceleration not finite", _intent_accel(_bad)),
    Mutation("intent", "impossible acceleration (> 3 g)", _intent_accel(lambda r: float(r.choice([-1, 1]) * r.uniform(30.0, 1e12)))),
    Mutation("intent", "wrong header.frame_id", _frame("frame_id")),
    Mutation("intent", "wrong joint_names", _intent_joint),
    Mutation("intent", "no points", _intent_no_points),
    Mutation("intent", "a point without accelerations", _intent_no_accel),
    Mutation("intent", "time_from_start off i dt", _intent_times),
    Mutation("intent", "stamp off the dt grid", _off_grid),
    Mutation("intent", "stamp before 0", _negative),
]
INTENT_CONTEXTUAL = [
    Mutation("intent", "wrong length (not the horizon)", _intent_length),
    Mutation("intent", "stamp from the future", _stamp_steps(lambda r: int(r.integers(2, 100000)))),
]


# --- clock ---------------------------------------------------------------------------------------------

def _clock_off_grid(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    msg.clock = _stamp_ns(convert.dt_ns(dt) * k + int(rng.integers(5, 45)) * 1_000_000)
    return msg


def _clock_negative(msg, k, dt, rng):  # type: ignore[no-untyped-def]
    msg.clock = Time(sec=-int(rng.integers(1, 1000)), nanosec=0)
    return msg


def _clock_jump(delta: Callable[[np.random.Generator], int]):  # type: ignore[no-untyped-def]
    def f(msg, k, dt, rng):  # type: ignore[no-untyped-def]
        msg.clock = convert.stamp_of(max(k + delta(rng), 0), dt)
        return msg
    return f


CLOCK_MALFORMED = [
    Mutation("clock", "stamp off the dt grid", _clock_off_grid),
    Mutation("clock", "stamp before 0", _clock_negative),
]
CLOCK_CONTEXTUAL = [
    Mutation("clock", "time jumps back", _clock_jump(lambda r: -int(r.integers(1, 50)))),
    Mutation("clock", "time from the future", _clock_jump(lambda r: int(r.integers(2, 100000)))),
]

MALFORMED: dict[str, list[Mutation]] = {"nav": NAV_MALFORMED, "polar": POLAR_MALFORMED,
                                        "intent": INTENT_MALFORMED, "clock": CLOCK_MALFORMED}
CONTEXTUAL: dict[str, list[Mutation]] = {"nav": NAV_CONTEXTUAL, "polar": POLAR_CONTEXTUAL,
                                         "intent": INTENT_CONTEXTUAL, "clock": CLOCK_CONTEXTUAL}


class Fuzzer:
    """Seeded random invalid messages: a fresh valid message of step k broken by 1-3 distinct mutations."""

    def __init__(self, catalogue: dict[str, list[Mutation]], seed: int, max_mutations: int = 3) -> None:
        self.catalogue = catalogue
        self.max_mutations = max_mutations
        self.rng = np.random.default_rng(seed)
        self.used: dict[str, int] = {}

    def break_(self, kind: str, make_good: Callable[[], object], k: int, dt: float) -> object:
        """``make_good()`` builds the valid message of step k (a new object: it is changed in place)."""
        msg = make_good()
        muts = self.catalogue[kind]
        size = int(self.rng.integers(1, min(self.max_mutations, len(muts)) + 1))
        for i in self.rng.choice(len(muts), size=size, replace=False):  # distinct: none undoes another
            m = muts[int(i)]
            msg = m.apply(msg, k, dt, self.rng)
            key = f"{kind}: {m.name}"
            self.used[key] = self.used.get(key, 0) + 1
        return msg


def template_clock(k: int, dt: float) -> Clock:
    c = Clock()
    c.clock = convert.stamp_of(k, dt)
    return c

