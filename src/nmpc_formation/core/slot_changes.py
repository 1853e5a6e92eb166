"""Formation changes in flight: a ground station's slot requests, their validation, and which slots a follower
flies at step k (issue 14, item 4). Pure: no rclpy; the leader node, the follower node and ``run_scenario`` use it.

A request is (effective step, {follower: (rho_d [m], theta_d [rad])}) naming every follower of the scenario (a
whole formation, as a mission's slots). It is valid when every name is a follower of the scenario and each one is
named once, every value is finite, rho_d in (0, MAX_RANGE_M] m, theta_d in [-pi, pi] rad (the scenario loader's
slot bounds, ``scenario.schema.SLOT``), and no two slots, nor a slot and the leader, are closer than R_c
(``controller.collision_radius_m``; ``templates.min_pair_distance``).

The leader relays a valid request while its intent is on the air, with the effective step
``relay_step(requested, leader_step) = max(requested, leader_step + RELAY_LEAD_STEPS)`` (leader_step: the last step
it flew, -1 before the first): lockstep, the relay is then written at least one whole step (a round of /clock,
intents and commands) before the first intent that the followers solve the request's step with.

Which slots step k flies (``SlotSchedule.slots_at``): the latest by effective time of (a) the scenario's mission in
force at t_k (``Scenario.mission_at``) and (b) the relayed request with the largest effective step <= k; a request
and a mission that start at the same time: the request. A later mission of the scenario therefore replaces a request
when it starts. Without radio no request is relayed, and the scenario's missions stay in force.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .errors import FormationError
from .scenario import MAX_RANGE_M, Scenario
from .templates import min_pair_distance

__all__ = ["RELAY_LEAD_STEPS", "MAX_KEPT", "Slots", "SlotRequestError", "validate_slots", "step_at_or_after",
           "requested_step", "relay_step", "SlotSchedule", "mission_slots", "parse_slot_change", "in_process_schedule"]

RELAY_LEAD_STEPS = 2
"""The earliest step a request relayed after the leader flew step j applies from: j + 2 (see the module text)."""
MAX_KEPT = 64
"""Relayed requests a follower keeps; older ones that a later one already replaced are dropped first."""

Slots = dict[str, tuple[float, float]]
"""follower -> (rho_d [m], theta_d [rad]) in the leader frame (theta = gamma_L - lambda, as Table 1)."""


class SlotRequestError(FormationError, ValueError):
    """A slot request that cannot be flown; ``reason`` is the code it is counted under."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


def _fail(reason: str, message: str) -> None:
    raise SlotRequestError(reason, message)


def validate_slots(sc: Scenario, names: Sequence[str], rho: Sequence[float], theta: Sequence[float]) -> Slots:
    """The slots of a request (names with rho_d [m] and theta_d [rad], in one order), checked against the scenario;
    SlotRequestError with one sentence and a reason code otherwise (``shape``, ``names``, ``not_finite``,
    ``rho_out_of_range``, ``theta_out_of_range``, ``too_close``; ``requested_step``: ``after_the_end``)."""
    followers = [f.name for f in sc.followers]
    if not len(names) == len(rho) == len(theta):
        _fail("shape", f"{len(names)} names, {len(rho)} ranges, {len(theta)} angles: need one of each per follower")
    if len(set(names)) != len(names) or set(names) != set(followers):
        extra = sorted(set(names) - set(followers))
        missing = sorted(set(followers) - set(names))
        twice = sorted({n for n in names if list(names).count(n) > 1})
        why = (f"not followers of the scenario: {extra}" if extra else
               f"given twice: {twice}" if twice else f"missing: {missing}")
        _fail("names", f"slot request names {list(names)}: must be every follower of the scenario once, "
              f"{followers} ({why})")
    out: Slots = {}
    for n, r, a in zip(names, rho, theta):
        r, a = float(r), float(a)
        if not (math.isfinite(r) and math.isfinite(a)):
            _fail("not_finite", f"slot of {n}: rho_d = {r!r} m, theta_d = {a!r} rad: must be finite")
        if not 0.0 < r <= MAX_RANGE_M:
            _fail("rho_out_of_range", f"slot of {n}: rho_d = {r:g} m: must be in (0, {MAX_RANGE_M:g}] m")
        if not -math.pi <= a <= math.pi:
            _fail("theta_out_of_range", f"slot of {n}: theta_d = {a:g} rad: must be in [-pi, pi] rad")
        out[str(n)] = (r, a)
    rc = sc.controller.collision_radius
    pts = np.array([[0.0, 0.0]] + [[r * math.cos(a), r * math.sin(a)] for r, a in out.values()])
    sep = min_pair_distance(pts)
    if not sep >= rc:
        _fail("too_close", f"slot request: two slots (or a slot and the leader) {sep:.1f} m apart: must be at "
              f"least R_c = {rc:g} m")
    return {f: out[f] for f in followers}


def step_at_or_after(t: float, dt: float) -> int:
    """The first step k >= 0 with k dt >= t - 1 ms (a stamp on the grid is its own step; 0 or the past: 0)."""
    if not math.isfinite(t):
        msg = f"time {t!r} s: must be finite"
        raise SlotRequestError("not_finite", msg)
    return max(0, math.ceil((t - 1e-3) / dt))


def requested_step(sc: Scenario, t: float) -> int:
    """The step a request stamped ``t`` [s of simulated time] asks for (``step_at_or_after``); SlotRequestError
    ``after_the_end`` when the flight is over by then (a stamp of wall time instead of simulated time, say)."""
    k = step_at_or_after(t, sc.controller.dt)
    if k >= sc.steps:
        msg = (f"slot request for t = {t:.3f} s: the flight ends at {sc.duration:g} s (the stamp is simulated time, "
               "0 for as soon as possible)")
        raise SlotRequestError("after_the_end", msg)
    return k


def relay_step(requested: int, leader_step: int) -> int:
    """The effective step the leader relays a request with: max(requested, leader_step + RELAY_LEAD_STEPS)."""
    return max(requested, leader_step + RELAY_LEAD_STEPS)


def mission_slots(sc: Scenario, name: str) -> Slots:
    """The slots of the scenario's mission ``name`` (what the ground station sends for ``--mission``)."""
    for m in sc.missions:
        if m.name == name:
            return dict(m.slots)
    msg = f"mission {name!r}: must be one of the scenario's missions {[m.name for m in sc.missions]}"
    raise SlotRequestError("mission", msg)


def parse_slot_change(sc: Scenario, text: str, option: str = "--slot-change") -> tuple[float, str, Slots]:
    """``T:MISSION`` (e.g. ``30:M2 echelon right``) as (T [s], MISSION, its slots); ValueError with one sentence."""
    t, colon, mission = text.partition(":")
    try:
        at = float(t) if colon else math.nan
    except ValueError:
        at = math.nan
    if not (math.isfinite(at) and at >= 0.0):
        msg = f"{option} {text!r}: must be T:MISSION with T a time >= 0 s and MISSION a mission of the scenario"
        raise ValueError(msg)
    return at, mission, mission_slots(sc, mission)


class SlotSchedule:
    """The relayed requests one follower (or the in-process run) holds, by effective step, and the rule above."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        self.dt = sc.controller.dt
        self.requests: dict[int, Slots] = {}
        """effective step -> slots (a second request for the same step replaces the first)."""

    def add(self, step: int, slots: Mapping[str, tuple[float, float]]) -> None:
        """Keep a relayed request (already validated) from ``step`` on; at most MAX_KEPT are kept."""
        self.requests[int(step)] = dict(slots)
        while len(self.requests) > MAX_KEPT:
            del self.requests[min(self.requests)]

    def request_at(self, k: int) -> int | None:
        """The effective step of the request in force at step k (None: none yet)."""
        steps = [s for s in self.requests if s <= k]
        return max(steps) if steps else None

    def slots_at(self, k: int) -> Slots:
        """Every follower's slot at step k: the later of the mission in force and the request in force."""
        t = k * self.dt
        mission = self.sc.mission_at(t)
        s = self.request_at(k)
        if s is not None and s * self.dt >= mission.start - 1e-9:
            return self.requests[s]
        return mission.slots

    def slot(self, k: int, follower: str) -> tuple[float, float]:
        """(rho_d [m], theta_d [rad]) of one follower's slot at step k."""
        return self.slots_at(k)[follower]

    def forget_before(self, k: int) -> None:
        """Drop the requests a later one replaced by step k (they can never be in force again)."""
        s = self.request_at(k)
        for old in [o for o in self.requests if s is not None and o < s]:
            del self.requests[old]


def in_process_schedule(sc: Scenario, requests: Iterable[tuple[float, Mapping[str, tuple[float, float]]]],
                        on_air: bool | None = None) -> SlotSchedule:
    """The schedule an in-process run flies for ground-station ``requests`` (t_s, slots) that reach the leader
    before the flight: each validated (SlotRequestError), relayed at ``relay_step(step_at_or_after(t_s), -1)`` when
    the leader's intent is on the air at that step (``on_air``: None = the scenario's radio failure decides)."""
    sched = SlotSchedule(sc)
    for t, slots in requests:
        names = list(slots)
        ok = validate_slots(sc, names, [slots[n][0] for n in names], [slots[n][1] for n in names])
        e = relay_step(requested_step(sc, t), -1)
        air = (sc.comm_failure_at is None or e * sched.dt < sc.comm_failure_at) if on_air is None else on_air
        if air:
            sched.add(e, ok)
    return sched
