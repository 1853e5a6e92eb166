"""The truth and what sensors make of it: team state, leader guidance, passive measurements.

These pieces are shared by the in-process simulator and the ROS simulator, leader and sensor
emulator nodes, so that both ways of flying consume random numbers and floats in the same order.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator, Sequence

import numpy as np
from numpy.typing import NDArray

from .dynamics import relative_polar
from .follower import Intent, Measurement
from .measurement_check import wrap_angle
from .profiles import AccelProfile
from .scenario import Scenario, SensorModel
from .scenario.model import WindModel
from .sensing import SensorSchedule, range_sigma
from .truth.point_mass import PointMassTruth

__all__ = ["TeamTruth", "LeaderGuidance", "SensorEmulator", "yaw_to_quaternion", "quaternion_to_yaw",
           "canonical_states", "euler_to_quaternion", "quaternion_to_euler", "canonical_yaw", "air_mass_velocity",
           "own_states", "nav_orientation", "leader_sensors", "LEADER_SENSOR_STREAM"]


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation by ``yaw`` [rad] about z (how Odometry carries gamma)."""
    half = 0.5 * float(yaw)
    return (0.0, 0.0, math.sin(half), math.cos(half))


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] in (-pi, pi] of a unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def canonical_yaw(yaw: float) -> float:
    """``yaw`` [rad] as it comes back from its quaternion (``yaw_to_quaternion``), in (-pi, pi]."""
    return quaternion_to_yaw(*yaw_to_quaternion(yaw))


def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of the Z-Y-X rotation yaw, then pitch, then roll [rad] (REP 103: the body's
    attitude in the world frame, x east, y north, z up; body x forward, y left, z up)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def quaternion_to_euler(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad] of a unit quaternion, Z-Y-X as ``euler_to_quaternion``; pitch in [-pi/2, pi/2]."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch, quaternion_to_yaw(x, y, z, w)


def canonical_states(states: NDArray[np.float64]) -> NDArray[np.float64]:
    """States (V, 4) with gamma as it comes back from a quaternion, so that the sensors see the same
    floats in-process and across ROS (where the truth travels as nav_msgs/Odometry)."""
    out = np.array(states, dtype=np.float64)
    for i in range(out.shape[0]):
        out[i, 3] = canonical_yaw(out[i, 3])
    return out


def air_mass_velocity(states: NDArray[np.float64], wind: WindModel) -> list[tuple[float, float]]:
    """Per vehicle (speed [m/s], direction [rad] in (-pi, pi], math.atan2) of its velocity over the steady air mass:
    its ground track ``states`` (V, 4) [X, Y, V, gamma] (as the sensors see it: ``canonical_states``) minus the
    scenario's steady wind, the autopilot's wind estimate taken as converged (docs/wind.md). Python floats, row by
    row: the same floats in every process that has the same states."""
    out = []
    for v, g in np.asarray(states, dtype=np.float64)[:, 2:4].tolist():
        ve, vn = v * math.cos(g) - wind.east, v * math.sin(g) - wind.north
        out.append((math.hypot(ve, vn), math.atan2(vn, ve)))
    return out


def own_states(states: NDArray[np.float64], wind: WindModel | None) -> NDArray[np.float64] | None:
    """(V, 2) [V, gamma] what each vehicle's navigation gives it of itself, or None in still air (its ground track
    ``states[:, 2:4]``, as before wind). In wind its velocity over the steady air mass (``air_mass_velocity``),
    gamma as it comes back from the quaternion its nav message carries (``nav_orientation``): the floats a follower
    node decodes."""
    if wind is None:
        return None
    return np.array([(v, canonical_yaw(g)) for v, g in air_mass_velocity(states, wind)], dtype=np.float64)


def nav_orientation(track: tuple[float, float, float, float], state: NDArray[np.float64],
                    wind: WindModel | None) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) a follower's nav message carries as its heading: in still air ``track``, the
    yaw quaternion of its truth message's ground track (as before wind); in wind that of the direction of its
    velocity over the steady air mass (its own ``state`` (4,) as the sensors see it), whose yaw ``own_states`` has."""
    if wind is None:
        return track
    return yaw_to_quaternion(air_mass_velocity(np.asarray(state, dtype=np.float64)[None, :], wind)[0][1])


TeamTruth = PointMassTruth
"""The point-mass truth under its first name (``core.truth.point_mass``); ``core.truth.make_truth`` chooses."""


class LeaderGuidance:
    """The leader flies its scripted acceleration profile and announces it over the horizon."""

    def __init__(self, profile: AccelProfile, dt: float, horizon: int) -> None:
        self.profile, self.dt, self.horizon = profile, dt, horizon

    def command(self, t: float) -> NDArray[np.float64]:
        return self.profile.at(t)

    def intent(self, t: float, now: NDArray[np.float64] | None = None) -> Intent:
        """Its intent at ``t`` [s]: the profile over the horizon, with ``now`` (2,) [m/s^2] as its first entry
        when given (what the leader flies instead: its see-and-avoid, core.leader_guard)."""
        accel = self.profile.horizon(t, self.dt, self.horizon)
        if now is not None:
            accel = np.array(accel, dtype=np.float64)
            accel[0] = now
        return Intent(t, self.dt, accel)


LEADER_SENSOR_STREAM = 1
"""The leader's own sensor draws come from ``default_rng([seed, LEADER_SENSOR_STREAM])``: the followers' (from
``default_rng(seed)``) stay as they were without it."""


def leader_sensors(sc: Scenario, seed: int | None = None) -> SensorEmulator:
    """The leader's passive sensor (``leader.safety_filter``): the followers' model, its own random stream."""
    base = sc.seed if seed is None else seed
    return SensorEmulator(sc.sensors, [base, LEADER_SENSOR_STREAM], len(sc.followers),
                          sc.controller.dt, sc.wind, observers=(0,))


def seen_at_start(sc: Scenario) -> dict[str, tuple[str, ...]]:
    """Per follower, the other vehicles its sensor sees at the scenario's start (true states, no noise): the leader
    within ``max_range``, other followers within ``follower_range``, each inside the field of view. The follower
    node subscribes to these vehicles' intents before its first step (core ``step_inputs.listening`` says which
    from then on): a team of 32 started with 32 x 32 intent subscriptions to match, and took over 30 s to be ready."""
    states = TeamTruth.from_scenario(sc).states
    m = sc.sensors
    out = {}
    for f in range(1, states.shape[0]):
        others = [j for j in range(states.shape[0]) if j != f]
        dx, dy = (states[others, i] - states[f, i] for i in (0, 1))  # range and bearing only: no rate divides by rho
        rho, lam = np.hypot(dx, dy), np.arctan2(dy, dx)
        limit = np.where(np.array(others) == 0, m.max_range, min(m.follower_range, m.max_range))
        seen = rho <= limit
        if m.fov < 2.0 * math.pi:
            seen &= np.abs(wrap_angle(lam - states[f, 3])) <= 0.5 * m.fov
        out[sc.names[f]] = tuple(sc.names[j] for j, s in zip(others, seen.tolist()) if s)
    return out


class SensorEmulator:
    """Passive measurements of every other vehicle for every follower, with the scenario's noise.

    Random numbers are drawn in a fixed order per step (followers in order; per follower M range
    noises, M LOS noises, M dropout draws), so a seed fixes the whole sequence; the draws are made for
    every row, also for a vehicle that is not measured. As a sensor does it, the noisy LOS is an angle
    in (-pi, pi], and a vehicle whose measured range is beyond ``model.max_range`` (or not > 0), another
    follower beyond ``model.follower_range``, or a vehicle outside the field of view ``model.fov`` about the
    own heading, is not measured (valid False, NaN), like a dropout. In ``wind`` a follower's own state is its
    velocity over the steady air mass (``own_states``), and its field of view is centred on that heading.
    """

    def __init__(self, model: SensorModel, seed: int | Sequence[int], followers: int | None = None,
                 dt: float | None = None, wind: WindModel | None = None,
                 observers: Sequence[int] | None = None) -> None:
        self.model = model
        self.wind = wind
        """The scenario's air (None: still air): what each follower takes off its ground velocity (``own_states``)."""
        self.rng = np.random.default_rng(seed)
        self.followers = followers
        """F: vehicles 1..F are the followers (None: every vehicle but the leader); those after them are intruders,
        measured by every observer (as the leader, to ``max_range``), measuring nothing."""
        self.observers = None if observers is None else tuple(int(o) for o in observers)
        """The vehicles that measure, in draw order (None: the followers 1..F). The leader's see-and-avoid
        (core.leader_guard) has an emulator of its own with (0,) and its own seed: the followers' draws stay."""
        self.schedule = None if dt is None else SensorSchedule(model, dt)
        """Capture rate and latency in steps of dt (core.sensing); None (no dt): every step, delivered at once."""
        if self.schedule is None and (model.latency_s > 0.0 or model.rate_hz is not None):
            msg = "sensors.latency_s and rate_hz need the sampling time: SensorEmulator(..., dt=...)"
            raise ValueError(msg)
        self.pending: list[deque[tuple[int, Measurement]]] = []
        """Per follower, the captured measurements on their way: (delivery step, measurement stamped at capture)."""

    def measure_all(self, t: float, states: NDArray[np.float64],
                    own: NDArray[np.float64] | None = None) -> list[Measurement]:
        """One Measurement per follower (vehicles 1..F) from true states (V, 4); ``own`` (V, 2): what each vehicle
        measures of itself, None: ``own_states`` of the emulator's wind (in still air its ground track
        ``states[:, 2:4]``)."""
        return [m for _, m in self.measure_each(t, states, own=own)]

    def measure_each(self, t: float, states: NDArray[np.float64],
                     order: Sequence[int] | None = None,
                     own: NDArray[np.float64] | None = None) -> Iterator[tuple[int, Measurement]]:
        """(i, Measurement of observer i) for i in ``order`` (0-based among the observers: the followers unless
        ``observers`` says otherwise; default 0, 1, ...),
        each computed when asked for: a node can publish a follower's sensors before it measures the next one.

        The noise of every follower is drawn here, at once and in the fixed order, so any order (and measure_all)
        gives the very same numbers."""
        if own is None:
            own = own_states(states, self.wind)
        v = states.shape[0]
        m = v - 1
        nf = m if self.followers is None else self.followers
        obs = tuple(range(1, nf + 1)) if self.observers is None else self.observers
        n_obs = len(obs)
        if order is None:
            order = range(n_obs)
        elif sorted(order) != list(range(n_obs)):
            who = "follower" if self.observers is None else "observer"
            msg = f"measurement order {list(order)}: must be every {who} index 0..{n_obs - 1} once"
            raise ValueError(msg)
        if self.schedule is not None and not self.schedule.ideal:
            return self._delivered(t, states, order, nf, own, obs)
        noise = [(self.rng.standard_normal(m), self.rng.standard_normal(m), self.rng.random(m)) for _ in obs]
        return ((i, self._measure(t, states, obs[i], *noise[i], nf, own)) for i in order)

    def _delivered(self, t: float, states: NDArray[np.float64], order: Sequence[int], nf: int,
                   own_all: NDArray[np.float64] | None = None,
                   obs: Sequence[int] | None = None) -> Iterator[tuple[int, Measurement]]:
        """``sensors.latency_s`` / ``rate_hz``: at a capture step every follower's polar is measured (noise drawn as
        at every step without them) and sent on its way; each follower gets the own nav of now and every measurement
        due by now, in capture order, stamped with its capture time (``polar_t``), or one that is not ``fresh``."""
        assert self.schedule is not None
        sch = self.schedule
        k = int(round(t / sch.dt))
        m = states.shape[0] - 1
        if obs is None:
            obs = tuple(range(1, nf + 1))
        if not self.pending:
            self.pending = [deque() for _ in obs]
        if sch.captures(k):
            noise = [(self.rng.standard_normal(m), self.rng.standard_normal(m), self.rng.random(m)) for _ in obs]
            for i, f in enumerate(obs):
                self.pending[i].append((k + sch.delay, self._measure(t, states, f, *noise[i], nf, own_all)))
        out = []
        for i in order:
            f = obs[i]
            own = states[f, 2:4].copy() if own_all is None else np.array(own_all[f], dtype=np.float64)
            q = self.pending[i]
            due = []
            while q and q[0][0] <= k:
                due.append(q.popleft()[1])
            if not due:
                out.append((i, Measurement(t=t, own=own, polar=np.full((m, 4), np.nan), valid=np.zeros(m, dtype=bool),
                                           fresh=False)))
            out.extend((i, Measurement(t=t, own=own, polar=c.polar, valid=c.valid, polar_t=c.t)) for c in due)
        return iter(out)

    def _measure(self, t: float, states: NDArray[np.float64], f: int, nr: NDArray[np.float64],
                 nl: NDArray[np.float64], drop: NDArray[np.float64], followers: int,
                 own: NDArray[np.float64] | None = None) -> Measurement:
        """Vehicle f's polar measurements of every other vehicle with the drawn range and LOS noise and dropouts
        (the followers other than f to ``follower_range``: for a follower rows 1 .. followers - 1, for the leader
        rows 0 .. followers - 1; intruders after them, and the leader, to ``max_range``)."""
        v = states.shape[0]
        others = [j for j in range(v) if j != f]
        polar = relative_polar(states[f], states[others])
        m = len(others)
        polar[:, 0] += range_sigma(self.model, polar[:, 0]) * nr  # (constant noise: the float, as it always was)
        polar[:, 1] = wrap_angle(polar[:, 1] + self.model.los_noise * nl)
        valid = (drop >= self.model.dropout) & (polar[:, 0] > 0.0) & (polar[:, 0] <= self.model.max_range)
        if self.model.follower_range < self.model.max_range and m > 1:  # the rows of the other followers
            team = slice(1, followers) if f > 0 else slice(0, followers)
            valid[team] &= polar[team, 0] <= self.model.follower_range
        if self.model.fov < 2.0 * math.pi:  # about the heading: in wind over the air mass, else the ground track
            heading = states[f, 3] if own is None else own[f, 1]
            valid &= np.abs(wrap_angle(polar[:, 1] - heading)) <= 0.5 * self.model.fov
        if self.model.rates == "estimated":
            polar[:, 2:] = np.nan
        polar[~valid] = np.nan
        mine = states[f, 2:4].copy() if own is None else np.array(own[f], dtype=np.float64)
        return Measurement(t=t, own=mine, polar=polar, valid=valid)
