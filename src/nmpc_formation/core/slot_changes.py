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

Hardening (issue 25): a request is bounded before it is read (``check_size``: at most ``max_request_bytes``
serialized, ``validate_slots``: at most one entry per follower, then linear checks; a refusal is one bounded sentence
that never repeats the request); the leader accepts formation changes at most one per ``min_interval_s`` of simulated
time (``ChangeRate``); a follower flies a relay only once the leader's own /diagnostics status announced it
(``RelayCheck``, ``relay_digest``).

Which slots step k flies (``SlotSchedule.slots_at``): the latest by effective time of (a) the scenario's mission in
force at t_k (``Scenario.mission_at``) and (b) the relayed request with the largest effective step <= k; a request
and a mission that start at the same time: the request. A later mission of the scenario therefore replaces a request
when it starts. Without radio no request is relayed, and the scenario's missions stay in force.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .errors import FormationError
from .scenario import MAX_RANGE_M, Scenario
from .templates import min_pair_distance

__all__ = ["RELAY_LEAD_STEPS", "MAX_KEPT", "BASE_BYTES", "BYTES_PER_FOLLOWER", "MESSAGE_NAMES", "MIN_CHANGE_INTERVAL_S",
           "ANNOUNCED", "ANNOUNCED_CHARS", "PATIENCE_STEPS", "Slots", "SlotRequestError", "max_request_bytes",
           "check_size", "validate_slots", "ChangeRate", "relay_digest", "announcement", "parse_announcement",
           "RelayCheck", "step_at_or_after", "requested_step", "relay_step", "effective_step", "SlotSchedule",
           "mission_slots", "parse_slot_change", "in_process_schedule"]

RELAY_LEAD_STEPS = 2
"""The earliest step a request relayed after the leader flew step j applies from: j + 2 (see the module text)."""
MAX_KEPT = 64
"""Relayed requests a follower keeps, and the relays a leader's report lists (the last ones; the counts are whole)."""
BASE_BYTES = 512
"""Serialized request [bytes] besides its entries: CDR header, stamp, frame id (a leader name up to 63 characters)."""
BYTES_PER_FOLLOWER = 96
"""Serialized request [bytes] per entry: a name of up to 63 characters (68 in CDR), rho_d and theta_d (8 each)."""
MESSAGE_NAMES = 8
"""Names a refusal lists at most (the scenario's; a refusal never repeats the request's)."""
MIN_CHANGE_INTERVAL_S = 10.0
"""Default minimum interval [s of simulated time] between accepted formation changes (``ChangeRate``)."""
ANNOUNCED = 8
"""Relays the leader's status announces (its last ones) and a follower keeps pending at most."""
ANNOUNCED_CHARS = 8 * 19
"""Characters of an announcement at most: ANNOUNCED entries of ``STEP:DIGEST`` (9 + 1 + 8) and a space."""
PATIENCE_STEPS = 50
"""Steps after its effective step that a relay may wait for the leader's announcement before it is refused."""

Slots = dict[str, tuple[float, float]]
"""follower -> (rho_d [m], theta_d [rad]) in the leader frame (theta = gamma_L - lambda, as Table 1)."""


class SlotRequestError(FormationError, ValueError):
    """A slot request that cannot be flown; ``reason`` is the code it is counted under."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


def _fail(reason: str, message: str) -> None:
    raise SlotRequestError(reason, message)


def max_request_bytes(n_followers: int) -> int:
    """The largest serialized slot request or relay [bytes] for ``n_followers`` followers: BASE_BYTES for the header
    and the frame, and BYTES_PER_FOLLOWER per entry (a name of up to 63 characters, rho_d and theta_d). Checked
    before the message is decoded (a 2.4 MB request of 100,000 names used to stop the leader, issue 25)."""
    return BASE_BYTES + BYTES_PER_FOLLOWER * max(int(n_followers), 0)


def check_size(sc: Scenario, n_bytes: int) -> None:
    """SlotRequestError ``too_large`` when a serialized request of ``n_bytes`` [bytes] exceeds
    ``max_request_bytes`` of the scenario's followers (before any decoding or other check)."""
    limit = max_request_bytes(len(sc.followers))
    if n_bytes > limit:
        _fail("too_large", f"slot request of {n_bytes} bytes: at most {limit} bytes for {len(sc.followers)} followers")


def _few(names: Sequence[str]) -> str:
    """Scenario names for a message: at most MESSAGE_NAMES of them, then how many in all (bounded)."""
    shown = list(names[:MESSAGE_NAMES])
    return f"{shown}" + (f" and {len(names) - MESSAGE_NAMES} more" if len(names) > MESSAGE_NAMES else "")


def validate_slots(sc: Scenario, names: Sequence[str], rho: Sequence[float], theta: Sequence[float]) -> Slots:
    """The slots of a request (names with rho_d [m] and theta_d [rad], in one order), checked against the scenario;
    SlotRequestError with one bounded sentence (it never repeats what the request says, only counts, the
    scenario's names and numbers) and a reason code otherwise (``too_large``, ``shape``, ``names``, ``not_finite``,
    ``rho_out_of_range``, ``theta_out_of_range``, ``too_close``; ``requested_step``: ``after_the_end``).

    The entries are counted first (at most the scenario's followers), then every check is linear in them."""
    followers = [f.name for f in sc.followers]
    n = len(followers)
    if max(len(names), len(rho), len(theta)) > n:
        _fail("too_large", f"slot request of {max(len(names), len(rho), len(theta))} entries: at most {n}, one per "
              "follower of the scenario")
    if not len(names) == len(rho) == len(theta):
        _fail("shape", f"{len(names)} names, {len(rho)} ranges, {len(theta)} angles: need one of each per follower")
    known = set(followers)
    seen: dict[str, int] = {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
    if len(seen) != len(names) or set(seen) != known:
        extra = sum(1 for name in seen if name not in known)
        twice = [f for f in followers if seen.get(f, 0) > 1]
        missing = [f for f in followers if f not in seen]
        why = (f"{extra} of the names are not followers of the scenario" if extra else
               f"given twice: {_few(twice)}" if twice else f"missing: {_few(missing)}")
        _fail("names", f"slot request: must name every follower of the scenario once, {_few(followers)} ({why})")
    out: Slots = {}
    for name, r, a in zip(names, rho, theta):
        r, a = float(r), float(a)
        if not (math.isfinite(r) and math.isfinite(a)):
            _fail("not_finite", f"slot of {name}: rho_d = {r!r} m, theta_d = {a!r} rad: must be finite")
        if not 0.0 < r <= MAX_RANGE_M:
            _fail("rho_out_of_range", f"slot of {name}: rho_d = {r:g} m: must be in (0, {MAX_RANGE_M:g}] m")
        if not -math.pi <= a <= math.pi:
            _fail("theta_out_of_range", f"slot of {name}: theta_d = {a:g} rad: must be in [-pi, pi] rad")
        out[str(name)] = (r, a)
    rc = sc.controller.collision_radius
    pts = np.array([[0.0, 0.0]] + [[r * math.cos(a), r * math.sin(a)] for r, a in out.values()])
    sep = min_pair_distance(pts)
    if not sep >= rc:
        _fail("too_close", f"slot request: two slots (or a slot and the leader) {sep:.1f} m apart: must be at "
              f"least R_c = {rc:g} m")
    return {f: out[f] for f in followers}


class ChangeRate:
    """The rate limit on formation changes: a change is accepted only at least ``min_interval_s`` [s of simulated
    time] after the effective time of the last accepted one (and never before it); ``too_soon`` otherwise.

    A formation change takes time to fly: in the paper's scenario a side swap's slot errors are below 10 m about 12 s
    after it; swaps every 0.1 s were accepted and flown until issue 25 (default MIN_CHANGE_INTERVAL_S)."""

    def __init__(self, dt: float, min_interval_s: float = 0.0) -> None:
        self.min_steps = max(0, math.ceil(min_interval_s / dt - 1e-9))
        """The interval in steps (dt [s] each)."""
        self.dt = dt
        self.last: int | None = None
        """Effective step of the last accepted change (None: none yet)."""

    def check(self, step: int) -> None:
        """SlotRequestError ``too_soon`` when a change effective at ``step`` would come too soon; nothing else."""
        if self.last is not None and step < self.last + self.min_steps:
            _fail("too_soon", f"slot request effective at t = {step * self.dt:.1f} s: formation changes at least "
                  f"{self.min_steps * self.dt:g} s apart, the last one at t = {self.last * self.dt:.1f} s")

    def accept(self, step: int) -> None:
        """Count a change effective at ``step`` as accepted (after ``check``)."""
        self.last = int(step)


def relay_digest(step: int, slots: Mapping[str, tuple[float, float]]) -> str:
    """A short fingerprint (8 hex digits) of a relay: its effective step and slots, exactly (not a signature:
    anyone can compute it; it ties a relay on ``<leader>/slots`` to the leader's own /diagnostics status)."""
    text = f"{int(step)};" + ";".join(f"{n}={float(r).hex()},{float(a).hex()}" for n, (r, a) in sorted(slots.items()))
    return hashlib.blake2s(text.encode(), digest_size=4).hexdigest()


def announcement(relays: Iterable[tuple[int, str]]) -> str:
    """The leader's status value that announces its last ANNOUNCED relays: ``step:digest`` separated by spaces."""
    return " ".join(f"{k}:{d}" for k, d in list(relays)[-ANNOUNCED:])


def parse_announcement(text: str) -> dict[int, str]:
    """step -> digest of an ``announcement`` (bounded: more than ANNOUNCED_CHARS characters or a malformed entry:
    SlotRequestError ``announcement``)."""
    if len(text) > ANNOUNCED_CHARS:
        _fail("announcement", f"slot announcement of {len(text)} characters: at most {ANNOUNCED_CHARS}")
    out: dict[int, str] = {}
    for item in text.split():
        k, colon, d = item.partition(":")
        if not (colon and k.isdigit() and len(k) <= 9 and len(d) == 8 and all(c in "0123456789abcdef" for c in d)):
            _fail("announcement", "slot announcement: must be STEP:DIGEST entries (8 hex digits)")
        out[int(k)] = d
    return out


class RelayCheck:
    """What a follower believes of ``<leader>/slots``: a relay only once the leader's own status announced it
    (``relay_digest`` of its step and slots in ``announcement``). A relay not announced within PATIENCE_STEPS of its
    step is refused (``not_announced``).

    Not authentication: the digest is no secret and /diagnostics is anyone's to write, so a rogue that forges both
    the relay and a leader status announcing it is believed (docs/security.md); a rogue that writes only
    ``<leader>/slots`` (issue 25) is not."""

    def __init__(self) -> None:
        self.announced: dict[int, str] = {}
        """step -> digest, the last ANNOUNCED ones the last leader status listed."""
        self.pending: dict[int, tuple[str, Slots]] = {}
        """step -> (digest, slots) of relays not announced yet (at most ANNOUNCED)."""
        self.statuses_refused = 0
        """Leader statuses whose announcement was malformed or too long (counted, not believed)."""
        self._evicted = 0  # pending relays pushed out by later ones, not yet reported by ``expire``

    def status(self, text: str) -> list[tuple[int, Slots]]:
        """A leader status announcing ``text``: the pending relays it confirms (step, slots), by step."""
        try:
            said = parse_announcement(text)
        except SlotRequestError:
            self.statuses_refused += 1
            return []
        self.announced = said
        done = [k for k, (d, _) in self.pending.items() if said.get(k) == d]
        return [(k, self.pending.pop(k)[1]) for k in sorted(done)]

    def relay(self, step: int, slots: Slots) -> bool:
        """A validated relay effective at ``step``: True when already announced (fly it now), else kept pending."""
        d = relay_digest(step, slots)
        if self.announced.get(step) == d:
            return True
        if step in self.pending:  # a second unannounced relay for the step replaces the first: that one is dropped
            self._evicted += 1
        self.pending[step] = (d, slots)
        while len(self.pending) > ANNOUNCED:
            del self.pending[min(self.pending)]
            self._evicted += 1
        return False

    def expire(self, k: int) -> int:
        """Drop the relays still not announced PATIENCE_STEPS after their step, once step ``k`` is solved; how many
        were dropped, with those that later pending ones pushed out (more than ANNOUNCED, or the same step) since the
        last call."""
        old = [s for s in self.pending if s + PATIENCE_STEPS <= k]
        for s in old:
            del self.pending[s]
        n, self._evicted = len(old) + self._evicted, 0
        return n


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


def effective_step(sc: Scenario, t: float, leader_step: int) -> int:
    """The step the leader relays a request stamped ``t`` [s] from, ``relay_step(requested_step(sc, t),
    leader_step)``; SlotRequestError ``after_the_end`` when that is past the flight's last step."""
    e = relay_step(requested_step(sc, t), leader_step)
    if e >= sc.steps:
        msg = f"slot request: the leader could relay it from step {e} only, after the flight's end ({sc.duration:g} s)"
        raise SlotRequestError("after_the_end", msg)
    return e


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
                        on_air: bool | None = None,
                        min_interval_s: float = MIN_CHANGE_INTERVAL_S) -> SlotSchedule:
    """The schedule an in-process run flies for ground-station ``requests`` (t_s, slots) that reach the leader
    before the flight, in this order: each validated (SlotRequestError), relayed at
    ``relay_step(step_at_or_after(t_s), -1)`` when the leader's intent is on the air at that step (``on_air``: None =
    the scenario's radio failure decides), at least ``min_interval_s`` [s] after the last relayed one (``ChangeRate``:
    SlotRequestError ``too_soon``, as the leader node refuses it)."""
    sched = SlotSchedule(sc)
    rate = ChangeRate(sched.dt, min_interval_s)
    for t, slots in requests:
        names = list(slots)
        ok = validate_slots(sc, names, [slots[n][0] for n in names], [slots[n][1] for n in names])
        e = relay_step(requested_step(sc, t), -1)
        rate.check(e)
        air = (sc.comm_failure_at is None or e * sched.dt < sc.comm_failure_at) if on_air is None else on_air
        if air:
            sched.add(e, ok)
            rate.accept(e)
    return sched
