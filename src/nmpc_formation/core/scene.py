"""The live view's scene as plain arrays (no rclpy): vehicles, slots, R_c circles, predicted paths, radio links.

The viz node (``ros/viz_node.py``) feeds this module what crossed the wire - true states, the followers'
plans (their intents) and their ``/diagnostics`` link state - and turns the ``Scene`` it returns into
visualization_msgs/MarkerArray, nav_msgs/Path and Foxglove SceneUpdates (``interfaces/scene_msgs.py``,
``interfaces/foxglove_scene.py``). Everything here is geometry in the world frame (the paper's I-frame):
positions in metres, angles in radians counter-clockwise from the x axis.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .dynamics import rk4_step, slot_position

__all__ = ["LINK_STATES", "Link", "Scene", "parse_link", "predicted_path", "circle", "slot_points", "output_errors",
           "build_scene", "vehicle_colour", "LINK_COLOURS", "INTRUDER_COLOUR"]

LINK_STATES = ("up", "lost", "off")
"""Radio link of a follower to another vehicle: intents arrive (up), expected but missing (lost), no radio (off)."""

LINK_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "up": (0.10, 0.70, 0.20, 0.9), "lost": (0.90, 0.10, 0.10, 0.9), "off": (0.55, 0.55, 0.55, 0.5)}
"""RGBA of a link line by state: green up, red lost, grey off."""

_PALETTE = ((0.12, 0.47, 0.71), (1.0, 0.50, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16), (0.58, 0.40, 0.74),
            (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.50, 0.50, 0.50), (0.74, 0.74, 0.13), (0.09, 0.75, 0.81))
"""matplotlib's tab10: follower i has the colour the report's figures give it (C{i-1})."""


INTRUDER_COLOUR = (0.85, 0.0, 0.55, 1.0)
"""RGBA of every intruder (magenta: no follower's colour), labelled "<name> (intruder)"."""


def vehicle_colour(index: int) -> tuple[float, float, float, float]:
    """RGBA of vehicle ``index`` (0 = leader: black; follower i: tab10 colour i - 1, as in formation-report)."""
    if index == 0:
        return (0.05, 0.05, 0.05, 1.0)
    r, g, b = _PALETTE[(index - 1) % len(_PALETTE)]
    return (r, g, b, 1.0)


@dataclass(frozen=True)
class Link:
    """One radio link line: ``follower`` receives (or should receive) ``other``'s intent; ``state`` in LINK_STATES."""

    follower: str
    other: str
    state: str


@dataclass(frozen=True)
class Scene:
    """What the live view shows at one step (world frame, metres)."""

    k: int
    """Step of the newest complete truth (t = k dt)."""
    t: float
    """Simulated time [s]."""
    names: tuple[str, ...]
    """Vehicle names, leader first."""
    states: NDArray[np.float64]
    """(V, 4) true [X (m), Y (m), V (m/s), gamma (rad)]."""
    slots: dict[str, NDArray[np.float64]]
    """follower -> (2,) its slot's position [m] in the current mission."""
    collision_radius: float
    """R_c [m]: drawn around every vehicle."""
    circle_points: int = 48
    paths: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    """follower -> (n + 1, 2) positions [m] its latest plan predicts from its true state at the plan's step."""
    links: tuple[Link, ...] = ()
    modes: dict[str, str] = field(default_factory=dict)
    """follower -> active mode (nmpcf, nmpcf-m, nmpcf-zero) from its /diagnostics, '' when not known yet."""
    intruders: tuple[str, ...] = ()
    """The names (last in ``names``) of the vehicles outside the formation (``intruders:``)."""

    def colour(self, index: int) -> tuple[float, float, float, float]:
        """RGBA of vehicle ``index`` of ``names``: ``INTRUDER_COLOUR`` for an intruder, else ``vehicle_colour``."""
        return INTRUDER_COLOUR if self.names[index] in self.intruders else vehicle_colour(index)

    def label(self, index: int) -> str:
        """The text beside vehicle ``index``: its name, with its active mode or "(intruder)"."""
        name = self.names[index]
        if name in self.intruders:
            return f"{name} (intruder)"
        mode = self.modes.get(name, "")
        return f"{name} ({mode})" if mode else name


def parse_link(value: str, senders: Sequence[str]) -> dict[str, str]:
    """A follower's ``link`` diagnostic value ('up', 'off', 'lost: leader,F2') as sender -> state.

    Senders not named lost are up; 'off' (no radio) makes every link off; an unknown value gives {}."""
    v = value.strip()
    if v == "up":
        return {s: "up" for s in senders}
    if v == "off":
        return {s: "off" for s in senders}
    if v.startswith("lost:"):
        lost = {s.strip() for s in v[len("lost:"):].split(",") if s.strip()}
        return {s: "lost" if s in lost else "up" for s in senders}
    return {}


def predicted_path(state: NDArray[np.float64], accel: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Positions (n + 1, 2) [m] of a point mass from ``state`` (4,) [X, Y, V, gamma] flying the planned
    accelerations ``accel`` (n, 2) [a_T, a_N] (m/s^2), each held over dt [s]: the truth's RK4 (one substep),
    so a follower that flies its plan is on this path."""
    a = np.ascontiguousarray(accel, dtype=np.float64).reshape(-1, 2)
    team = np.asarray(state[:4], dtype=np.float64).reshape(1, 4)
    out = np.empty((a.shape[0] + 1, 2))
    out[0] = team[0, :2]
    for i in range(a.shape[0]):
        team = rk4_step(team, a[i:i + 1], dt)  # the simulator's own step (compiled for a team of one)
        out[i + 1] = team[0, :2]
    return out


def circle(center: NDArray[np.float64], radius: float, n: int = 48) -> NDArray[np.float64]:
    """Closed polygon (n + 1, 2) [m] of a circle of ``radius`` [m] around ``center`` (2,): first point repeated."""
    if n < 3:
        msg = f"circle: n = {n}: must be >= 3 points"
        raise ValueError(msg)
    ang = np.linspace(0.0, 2.0 * np.pi, n + 1)
    pts = np.stack([center[0] + radius * np.cos(ang), center[1] + radius * np.sin(ang)], axis=-1)
    pts[-1] = pts[0]
    return pts


def slot_points(leader: NDArray[np.float64],
                slots: Mapping[str, tuple[float, float]]) -> dict[str, NDArray[np.float64]]:
    """follower -> (2,) position [m] of its slot (rho_d [m], theta_d [rad], Table 1) behind the leader state (4,)."""
    return {f: slot_position(leader, rho_d, theta_d) for f, (rho_d, theta_d) in slots.items()}


def output_errors(states: NDArray[np.float64], slots: Mapping[str, tuple[float, float]],
                  followers: Sequence[str]) -> NDArray[np.float64]:
    """(F, 3) per follower [rho_d - rho (m), theta_d - theta (rad, wrapped to [-pi, pi)), slot error (m)].

    ``states`` (V, 4), leader first, followers in the order of ``followers``; theta = gamma_L - lambda (Eq. 1-2)."""
    lead = states[0]
    out = np.empty((len(followers), 3))
    for i, f in enumerate(followers):
        s = states[i + 1]
        dx, dy = lead[0] - s[0], lead[1] - s[1]
        rho, lam = math.hypot(dx, dy), math.atan2(dy, dx)
        rho_d, theta_d = slots[f]
        d_theta = theta_d - (lead[3] - lam)
        slot = slot_position(lead, rho_d, theta_d)
        out[i] = (rho_d - rho, (d_theta + math.pi) % (2.0 * math.pi) - math.pi,
                  math.hypot(s[0] - slot[0], s[1] - slot[1]))
    return out


def build_scene(k: int, dt: float, names: Sequence[str], states: NDArray[np.float64],
                slots: Mapping[str, tuple[float, float]], collision_radius: float, *,
                plans: Mapping[str, tuple[NDArray[np.float64], NDArray[np.float64]]] | None = None,
                links: Mapping[str, Mapping[str, str]] | None = None,
                modes: Mapping[str, str] | None = None, intruders: Sequence[str] = ()) -> Scene:
    """The scene of step k (t = k dt [s]): ``states`` (V, 4) of ``names`` (leader first, any ``intruders``
    last), the mission's ``slots`` (follower -> (rho_d, theta_d)), R_c [m]; ``plans`` follower -> (state (4,) at
    the plan's step, planned accelerations (n, 2)); ``links`` follower -> sender -> state; ``modes`` follower ->
    active mode."""
    st = np.asarray(states, dtype=np.float64)
    if st.shape != (len(names), 4):
        msg = f"build_scene: states of shape {st.shape}: must be ({len(names)}, 4), one row per vehicle"
        raise ValueError(msg)
    paths = {f: predicted_path(s0, acc, dt) for f, (s0, acc) in (plans or {}).items()}
    link_list = tuple(Link(f, o, s) for f, per in sorted((links or {}).items()) for o, s in per.items()
                      if s in LINK_STATES and o in names)
    return Scene(k=k, t=k * dt, names=tuple(names), states=st, slots=slot_points(st[0], slots),
                 collision_radius=float(collision_radius), paths=paths, links=link_list, modes=dict(modes or {}),
                 intruders=tuple(n for n in intruders if n in names))
