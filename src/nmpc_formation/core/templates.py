"""Formation templates for N followers: V, echelon and line-abreast slots, collision-free start states, missions.

A slot is (rho_d [m], theta_d [rad]) in the leader frame with theta = gamma_L - lambda, as in Table 1 and every
scenario file: theta_d = 0 is straight behind the leader, negative to its right, positive to its left, +-pi/2
beside it. Every shape is a set of rays from the leader with slots ``spacing`` apart along each ray:

- ``v``: two rays at theta = -angle (odd followers F1, F3, ..., right) and +angle (even, left); rank k of a
  side at rho = k spacing (F1, F2 at spacing; F3, F4 at 2 spacing; ...), as ``eight_followers.yaml``;
- ``echelon-right`` / ``echelon-left``: one ray at theta = -angle / +angle, follower i at rho = i spacing;
- ``line`` (line abreast): the V with angle 90 deg, every follower beside the leader.

With angle in [30, 90] deg no two slots (nor a slot and the leader) are closer than ``spacing``. The start
states are mission 1's slots moved ``start_behind`` metres back along the leader's heading, at the leader's
velocity: pair distances stay those of the slots, and no follower comes closer to the leader than its slot is.
At a mission change each follower takes the new slot that minimises the sum of squared moves over the team
(an assignment, solved exactly): with synchronised straight moves that keeps every pair apart by at least the
slot spacing / sqrt(2) (Turpin, Michael, Kumar, "CAPT", IJRR 2014), so a change needs spacing >= sqrt(2)
(R_c + margin). Pure: no rclpy, no yaml; ``scenario_document`` builds the scenario mapping a YAML file holds.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .scenario.schema import MAX_DURATION_S, MAX_POSITION_M, MAX_RANGE_M, MAX_SPEED_MPS

__all__ = ["SHAPES", "MAX_TEMPLATE_FOLLOWERS", "ANGLE_RANGE_DEG", "Slot", "TemplateMission", "FormationTemplate",
           "parse_shape", "shape_slots", "slot_offsets", "assign_slots", "make_template", "min_pair_distance",
           "scenario_document"]

SHAPES = ("v", "echelon-right", "echelon-left", "line")
"""The shapes a template can fly; ``parse_shape`` also takes ``echelon`` (right) and ``line-abreast``."""
_ALIASES = {"echelon": "echelon-right", "line-abreast": "line", "V": "v"}
_TITLES = {"v": "V", "echelon-right": "echelon right", "echelon-left": "echelon left", "line": "line abreast"}
MAX_TEMPLATE_FOLLOWERS = 64
"""The largest team a template makes (the scenario loader's own limit, MAX_FOLLOWERS, may be lower)."""
ANGLE_RANGE_DEG = (30.0, 90.0)
"""Ray angle from straight behind [deg]: below 30 deg the two arms of a V come closer than the spacing."""


@dataclass(frozen=True)
class Slot:
    """One follower's place in the leader frame (theta = gamma_L - lambda, Table 1)."""

    rho_d: float
    """Desired range to the leader [m]."""
    theta_d: float
    """Desired theta [rad]: 0 straight behind, < 0 right of the leader, > 0 left."""


@dataclass(frozen=True)
class TemplateMission:
    """One mission of a template: its shape from ``start`` [s] on, a slot per follower (F1 first)."""

    name: str
    start: float
    """[s]; the mission lasts until the next one starts (the last until the scenario's end)."""
    shape: str
    slots: tuple[Slot, ...]


@dataclass(frozen=True)
class FormationTemplate:
    """Followers, their start states and missions; ``initial`` in the scenario file's Table 2 form."""

    names: tuple[str, ...]
    """Follower names F1..FN."""
    initial: NDArray[np.float64]
    """(N, 4) start states [Vx (m/s), Vy (m/s), X (m), Y (m)]."""
    missions: tuple[TemplateMission, ...]
    spacing: float
    """Slot spacing along each ray [m]; also the smallest distance between two slots of a mission."""
    collision_radius: float
    """R_c [m] the template was checked against."""
    margin: float
    """Every pair of start positions (leader included) is at least R_c + margin apart [m]."""
    min_start_separation: float
    """The smallest distance between two vehicles at t = 0 [m] (leader included)."""


def _fail(arg: str, value: object, allowed: str) -> None:
    msg = f"{arg} {value!r}: must be {allowed}"
    raise ValueError(msg)


def _number(arg: str, value: object, lo: float, hi: float, unit: str) -> float:
    """A finite float in [lo, hi], else ValueError naming the argument and the range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not lo <= value <= hi:
        where = f">= {lo:g}" if math.isinf(hi) else f"in [{lo:g}, {hi:g}]"
        _fail(arg, value, f"a number {where} {unit}".rstrip())
    return float(value)  # type: ignore[arg-type]


def parse_shape(shape: str) -> str:
    """The canonical name of a shape (``echelon`` is ``echelon-right``), else ValueError listing them."""
    s = _ALIASES.get(shape, shape)
    if s not in SHAPES:
        _fail("shape", shape, f"one of {', '.join(SHAPES)} (or echelon = echelon-right, line-abreast = line)")
    return s


def shape_slots(n: int, shape: str, spacing: float, angle: float = math.pi / 4) -> tuple[Slot, ...]:
    """The n slots of a shape, F1 first; spacing [m] along each ray, angle [rad] of the rays from behind."""
    shape = parse_shape(shape)
    if shape in ("echelon-right", "echelon-left"):
        side = -1.0 if shape == "echelon-right" else 1.0
        return tuple(Slot(i * spacing, side * angle) for i in range(1, n + 1))
    a = math.pi / 2 if shape == "line" else angle
    return tuple(Slot(((i + 2) // 2) * spacing, -a if i % 2 == 0 else a) for i in range(n))


def slot_offsets(slots: tuple[Slot, ...]) -> NDArray[np.float64]:
    """(N, 2) leader-frame positions [behind (m), left (m)] of the slots: rho_d (cos theta_d, sin theta_d)."""
    return np.array([[s.rho_d * math.cos(s.theta_d), s.rho_d * math.sin(s.theta_d)] for s in slots]).reshape(-1, 2)


def min_pair_distance(points: NDArray[np.float64]) -> float:
    """The smallest distance between two of the points (P, 2) [m]; inf for fewer than two."""
    if points.shape[0] < 2:
        return math.inf
    d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=-1)
    d[np.arange(points.shape[0]), np.arange(points.shape[0])] = np.inf
    return float(d.min())


def assign_slots(current: NDArray[np.float64], targets: NDArray[np.float64]) -> NDArray[np.int64]:
    """perm (N,) such that follower i at current[i] goes to targets[perm[i]] (both (N, 2) [m]) with the least
    sum of squared distances: the Hungarian method (Kuhn-Munkres, shortest augmenting paths, O(N^3)).

    Equal sums are common (a V's arm that crosses to the other side costs the same in any order): among them
    the least sum of distances wins (a term 1e-6 of the squares' scale), which keeps such moves in rank order.
    """
    n = current.shape[0]
    d2 = ((current[:, None, :] - targets[None, :, :]) ** 2).sum(axis=-1)
    cost = d2 + 1e-6 * math.sqrt(float(d2.mean())) * np.sqrt(d2)
    u = np.zeros(n + 1)
    v = np.zeros(n + 1)
    owner = np.zeros(n + 1, dtype=np.int64)  # owner[j]: the row (1-based) holding column j; 0: free
    for i in range(1, n + 1):
        owner[0] = i
        j0 = 0
        minv = np.full(n + 1, np.inf)
        used = np.zeros(n + 1, dtype=bool)
        way = np.zeros(n + 1, dtype=np.int64)
        while owner[j0] != 0:
            used[j0] = True
            i0 = owner[j0]
            reduced = cost[i0 - 1] - u[i0] - v[1:]
            free = ~used[1:]
            better = free & (reduced < minv[1:])
            minv[1:][better] = reduced[better]
            way[1:][better] = j0
            cand = np.where(free, minv[1:], np.inf)
            j1 = int(np.argmin(cand)) + 1
            delta = cand[j1 - 1]
            u[owner[used]] += delta
            v[used] -= delta
            minv[1:][free] -= delta
            j0 = j1
        while j0:
            j1 = int(way[j0])
            owner[j0] = owner[j1]
            j0 = j1
    perm = np.empty(n, dtype=np.int64)
    perm[owner[1:] - 1] = np.arange(n)
    return perm


def _leader_frame(leader_initial: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                                 NDArray[np.float64]]:
    """(position (2,) [m], forward unit (2,), left unit (2,)) of a leader state [Vx, Vy, X, Y]."""
    vx, vy, x, y = (float(c) for c in leader_initial)
    g = math.atan2(vy, vx)
    return np.array([x, y]), np.array([math.cos(g), math.sin(g)]), np.array([-math.sin(g), math.cos(g)])


def _leader(leader_initial: object) -> NDArray[np.float64]:
    arr = np.asarray(leader_initial, dtype=np.float64) if isinstance(leader_initial, (list, tuple, np.ndarray)) \
        else np.zeros(0)
    ok = arr.shape == (4,) and bool(np.isfinite(arr).all())
    speed = math.hypot(arr[0], arr[1]) if ok else 0.0
    if not ok or not 0.0 < speed <= MAX_SPEED_MPS or max(abs(arr[2]), abs(arr[3])) > MAX_POSITION_M:
        _fail("leader_initial", leader_initial, f"[Vx (m/s), Vy (m/s), X (m), Y (m)] with speed in (0, "
              f"{MAX_SPEED_MPS:g}] m/s and abs(X), abs(Y) <= {MAX_POSITION_M:g} m")
    return arr


def _title(k: int, shape: str, numbered: bool) -> str:
    """A mission's name: its shape's title, numbered (M2 echelon right) when the shape changes in flight."""
    return f"M{k} {_TITLES[shape]}" if numbered else _TITLES[shape]


def make_template(n: int, shape: str, spacing: float, leader_initial: object, *, collision_radius: float = 30.0,
                  margin: float = 10.0, angle_deg: float = 45.0, start_behind: float | None = None,
                  changes: tuple[tuple[str, float], ...] = (), duration: float = math.inf) -> FormationTemplate:
    """A template of n followers flying ``shape`` from t = 0 and then each (shape, start time [s]) of ``changes``.

    spacing [m] between slots along a ray, at least collision_radius + margin (R_c and margin [m]) and, with
    changes, sqrt(2) times that; angle_deg the rays' angle from behind (V and echelon; line is 90 deg);
    start_behind [m] (default: spacing) how far behind mission 1's slots the followers start; duration [s]
    bounds the change times. Raises ValueError with one sentence naming the argument and what is allowed.
    """
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_TEMPLATE_FOLLOWERS:
        _fail("followers", n, f"an integer in [1, {MAX_TEMPLATE_FOLLOWERS}]")
    shapes = [parse_shape(shape)] + [parse_shape(s) for s, _ in changes]
    rc = _number("collision_radius", collision_radius, 0.0, 1000.0, "(m)")
    mg = _number("margin", margin, 0.0, 1000.0, "(m)")
    angle = math.radians(_number("angle_deg", angle_deg, *ANGLE_RANGE_DEG, "(deg)"))
    ranks = max(math.ceil(n / 2) if s in ("v", "line") else n for s in shapes)
    need = (math.sqrt(2.0) if changes else 1.0) * (rc + mg)
    why = "sqrt(2) (R_c + margin) with mission changes" if changes else "R_c + margin"
    sp = _number("spacing", spacing, need, math.inf, f"(m): at least {why} = {need:g} m")
    if sp * ranks > MAX_RANGE_M:
        _fail("spacing", spacing, f"at most {MAX_RANGE_M:g} m / {ranks} ranks = {MAX_RANGE_M / ranks:g} m: the "
              f"farthest slot must lie within the sensors' range ({MAX_RANGE_M:g} m)")
    behind = _number("start_behind", sp if start_behind is None else start_behind, 0.0, MAX_RANGE_M, "(m)")
    lead = _leader(leader_initial)
    prev = 0.0
    for i, (_, t) in enumerate(changes):
        t = _number(f"changes[{i}] time", t, 0.0, MAX_DURATION_S, "(s)")
        if not prev < t < duration:
            _fail(f"changes[{i}] time", t, f"after the previous mission's start ({prev:g} s) and before the "
                  f"end ({duration:g} s)")
        prev = t
    numbered = bool(changes)
    missions = [TemplateMission(_title(1, shapes[0], numbered), 0.0, shapes[0], shape_slots(n, shapes[0], sp, angle))]
    for k, (s, (_, t)) in enumerate(zip(shapes[1:], changes), start=2):
        targets = shape_slots(n, s, sp, angle)
        perm = assign_slots(slot_offsets(missions[-1].slots), slot_offsets(targets))
        missions.append(TemplateMission(_title(k, s, numbered), float(t), s, tuple(targets[j] for j in perm)))
    pos, fwd, left = _leader_frame(lead)
    off = slot_offsets(missions[0].slots)
    xy = pos + np.outer(-(off[:, 0] + behind), fwd) + np.outer(off[:, 1], left)
    if np.abs(xy).max() > MAX_POSITION_M:
        _fail("leader_initial", lead.tolist(), "a start point from which every follower's start lies within "
              f"abs(X), abs(Y) <= {MAX_POSITION_M:g} m")
    initial = np.column_stack([np.full(n, lead[0]), np.full(n, lead[1]), xy])
    sep = min_pair_distance(np.vstack([pos, xy]))
    if not sep >= rc + mg - 1e-9:  # by construction (slots >= spacing apart, shifted alike): a guard, not a rule
        msg = f"start positions {sep:.3f} m apart: below R_c + margin = {rc + mg:g} m (a bug of the template)"
        raise AssertionError(msg)
    return FormationTemplate(names=tuple(f"F{i}" for i in range(1, n + 1)), initial=initial,
                             missions=tuple(missions), spacing=sp, collision_radius=rc, margin=mg,
                             min_start_separation=sep)


def _num(x: float) -> float:
    """A float for the file: rounded to 1e-9 so 45 deg reads 45.0, not 45.00000000000001."""
    r = round(float(x), 9)
    return 0.0 if r == 0.0 else r


def scenario_document(base: dict[str, Any], template: FormationTemplate, *, name: str, description: str,
                      duration: float | None = None) -> dict[str, Any]:
    """A scenario mapping (as ``core.scenario.parse_scenario`` reads it): ``base``'s leader, controller,
    estimator, sensors, communication, seed and truth substeps; the template's followers and missions;
    ``duration`` [s] (default: base's duration_s). Base's followers, missions and published reference go."""
    doc = {k: copy.deepcopy(v) for k, v in base.items() if k not in ("followers", "missions", "reference")}
    end = float(base.get("duration_s", 0.0) if duration is None else duration)
    doc["name"], doc["description"], doc["duration_s"] = name, description, end
    doc["followers"] = {f: {"initial": [_num(c) for c in row]} for f, row in zip(template.names, template.initial)}
    missions = []
    for i, m in enumerate(template.missions):
        stop = template.missions[i + 1].start if i + 1 < len(template.missions) else end
        slots = {f: {"rho_d_m": _num(s.rho_d), "theta_d_deg": _num(math.degrees(s.theta_d))}
                 for f, s in zip(template.names, m.slots)}
        missions.append({"name": m.name, "start_s": float(m.start), "end_s": float(stop), "slots": slots})
    doc["missions"] = missions
    order = ["name", "description", "duration_s", "seed", "truth_substeps", "leader", "followers", "missions"]
    return {k: doc[k] for k in order if k in doc} | {k: v for k, v in doc.items() if k not in order}
