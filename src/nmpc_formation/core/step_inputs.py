"""Which inputs make a follower's step k, and how long it waits for them: the rule of the follower node, its test
harness and the bag replay (``core.simulator.run_scenario`` hands out the same steps in-process).

Sensors (``SensorInbox``): step k needs its own state (nav) and its polar rows of step k; a polar message with refused
rows does not replace a clean one, and does not make the step complete on its own. Sensors of step k that are not
complete ``grace_s`` of wall time after the first sensor of step k came make the step a dropout: what is missing is
filled with the prediction (nav: the own state the last solve predicted; polar: every row unmeasured).

Intents (``IntentInbox``):
step k uses the leader's intent of step k (the leader announces before the followers solve) and every other
follower's intent of step k-1 (the followers solve step k at the same time). Lockstep: an expected intent whose link
is up is waited for ``grace_s`` of wall time after the step could otherwise be solved; one that has not come by then
marks its link lost, and a lost link is not waited for again (it is up again as soon as its intent of a step is
there). Realtime: the newest intent of each sender, if no older than ``timeout_s``.

Whom it listens to (``listening``): the leader always; another follower unless the follower's last solve had lost it
(unmeasured for longer than the controller's ``lost_timeout``: beyond ``sensors.follower_range_m``, outside the field
of view, or dropped out). A follower seen again is listened to from the next step on. The node subscribes to exactly
these intents, so a large team's message load grows with the neighbours a follower sees, not with the team.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
from numpy.typing import NDArray

from .follower import Intent

__all__ = ["LISTENING_MODES", "EARLY_STEPS", "EARLY_PER_STEP", "listens", "listening", "intent_step", "step_using",
           "IntentInbox", "SensorInbox", "EarlyMessages"]

EARLY_STEPS = 20
"""How far past /clock (steps) a sensor or intent is kept until /clock gets there (2 s at dt = 0.1 s)."""
EARLY_PER_STEP = 8
"""Messages kept per early step (a step brings nav, polar and one intent per sender)."""

Polar = tuple[NDArray[np.float64], NDArray[np.bool_], bool]
"""A step's polar rows (m, 4), which rows are valid (m,), and whether no row was refused."""

LISTENING_MODES = ("nmpcf", "auto")
"""Follower modes that use the others' intents (NMPCF, and auto while the link is up)."""


def listens(communication: bool, mode: str) -> bool:
    """Whether a follower takes the others' intents at all: the radio is on and its mode uses them."""
    return communication and mode in LISTENING_MODES


def listening(others: Iterable[str], leader: str, lost: Iterable[str] | None) -> tuple[str, ...]:
    """The senders (in the order of ``others``) whose intents the next step takes: every one before the first solve
    (``lost`` None), then the leader and every follower not in ``lost`` (``FollowerOutput.lost`` of the last solve)."""
    gone = set(lost or ())
    return tuple(s for s in others if s == leader or s not in gone)


def intent_step(k: int, from_leader: bool) -> int:
    """The step of a sender's intent that step ``k`` uses: the leader's of k, another follower's of k-1."""
    return k if from_leader else k - 1


def step_using(k_intent: int, from_leader: bool) -> int:
    """The step that uses a sender's intent of step ``k_intent`` (the inverse of ``intent_step``)."""
    return k_intent if from_leader else k_intent + 1


class IntentInbox:
    """The intents one follower listens to, by sender and step, and which links are up.

    ``senders``: the vehicles it listens to (empty: none, ``listens`` is False); ``leader``: the leader's name;
    ``lockstep``: keep every step's intent (else only the newest per sender); ``grace_s``: lockstep wait for a
    missing intent [s, wall]; ``timeout_s``: realtime, the oldest intent still used [s, simulated].
    ``arriving``: a radio that delays and loses (``core.radio.IntentReceiver.expected``): the step of a sender's
    intent that step k takes, None when its link lost it (not waited for); ``keep``: its delay [steps].
    ``buffered``: realtime with such a radio: keep every intent by step (``IntentReceiver.deliver_buffered`` takes
    them out), at most ``MAX_BUFFERED`` a sender (beyond, the oldest goes and ``overflow`` counts it).
    """

    MAX_BUFFERED = 1024
    """Intents held per sender for a realtime radio: 100 s of delay at dt = 0.1 s (the keys allow 60 s)."""

    def __init__(self, senders: Iterable[str], leader: str, lockstep: bool, grace_s: float, timeout_s: float,
                 arriving: Callable[[int, str], int | None] | None = None, keep: int = 0,
                 buffered: bool = False) -> None:
        self.arriving = arriving
        self.buffered = buffered and not lockstep
        self.overflow = 0
        """Intents dropped unjudged because a sender's buffer was full (``buffered``)."""
        self.keep = keep
        self.senders = tuple(senders)
        self.leader = leader
        self.lockstep = lockstep
        self.grace_s = grace_s
        self.timeout_s = timeout_s
        self.buffers: dict[str, dict[int, Intent]] = {s: {} for s in self.senders}
        self.link = dict.fromkeys(self.senders, True)
        """Sender -> its link is up (its intent came for the last step that wanted one)."""
        self.grace_until: float | None = None
        """Wall time [s] the lockstep wait for a missing intent ends (None: not waiting)."""

    def listen(self, senders: Iterable[str]) -> tuple[list[str], list[str]]:
        """Listen to ``senders`` from now on (core ``listening``): (added, dropped). An added sender's link starts up;
        a dropped one's intents and link are forgotten (it is out of sight, not a radio failure)."""
        new = tuple(senders)
        added = [s for s in new if s not in self.buffers]
        dropped = [s for s in self.senders if s not in new]
        for s in added:
            self.buffers[s], self.link[s] = {}, True
        for s in dropped:
            del self.buffers[s], self.link[s]
        self.senders = new
        return added, dropped

    def wanted(self, k: int) -> list[tuple[str, int]]:
        """(sender, step of its intent) that step ``k`` uses; none of a step before 0 (nor one the radio lost)."""
        if self.arriving is not None:
            steps = [(s, self.arriving(k, s)) for s in self.senders]
            return [(s, kk) for s, kk in steps if kk is not None]
        out = [(s, intent_step(k, s == self.leader)) for s in self.senders]
        return [(s, kk) for s, kk in out if kk >= 0]

    def offer(self, sender: str, k: int, intent: Intent) -> None:
        """``sender``'s intent of step ``k`` (checked already): lockstep kept by step; realtime kept if it is the
        newest of that sender."""
        buf = self.buffers[sender]
        if self.lockstep:
            buf[k] = intent
        elif self.buffered:
            buf[k] = intent
            if len(buf) > self.MAX_BUFFERED:
                del buf[min(buf)]
                self.overflow += 1
        elif not buf or k >= max(buf):
            buf.clear()
            buf[k] = intent

    def lockstep_intents(self, k: int, now: float) -> dict[str, Intent] | None:
        """The intents step ``k`` flies with, or None to wait: an intent it expects (link up) is missing and the
        grace, started by the first call that found it missing, is not over at wall time ``now``."""
        wanted = self.wanted(k)
        if any(self.link[s] and kk not in self.buffers[s] for s, kk in wanted):
            if self.grace_until is None:
                self.grace_until = now + self.grace_s
                return None
            if now < self.grace_until:
                return None
        self.grace_until = None
        return {s: self.buffers[s][kk] for s, kk in wanted if kk in self.buffers[s]}

    def grace_over(self, now: float) -> bool:
        """A lockstep wait for an intent is running and over at wall time ``now`` (try the step again)."""
        return self.grace_until is not None and now >= self.grace_until

    def realtime_intents(self, t: float) -> dict[str, Intent]:
        """The newest intent of each sender whose start is within ``timeout_s`` of the step's time ``t`` [s]."""
        out = {}
        for s in self.senders:
            for intent in self.buffers[s].values():
                if abs(t - intent.t0) <= self.timeout_s + 1e-9:
                    out[s] = intent
        return out

    def update_links(self, k: int, intents: dict[str, Intent]) -> list[tuple[str, bool]]:
        """Step ``k`` flew with ``intents``: each wanted sender's link is up iff its intent was there; returns the
        links that changed, (sender, up)."""
        changed = []
        for s, _ in self.wanted(k):
            up = s in intents
            if up != self.link[s]:
                self.link[s] = up
                changed.append((s, up))
        return changed

    def forget_before(self, k: int) -> None:
        """Drop the intents of steps before ``k`` (lockstep, after step k was solved: no later step uses them; with
        a radio's delay, before k - keep)."""
        for buf in self.buffers.values():
            for old in [kk for kk in buf if kk < k - self.keep]:
                del buf[old]

    @property
    def lost(self) -> list[str]:
        """Senders whose link is lost."""
        return [s for s, up in self.link.items() if not up]


class SensorInbox:
    """The own state (nav) and polar rows each step got, and the lockstep dropout rule; ``n_others`` rows per polar,
    ``grace_s`` the wall time [s] a step's sensors may take after its first one came."""

    def __init__(self, n_others: int, grace_s: float) -> None:
        self.n_others = n_others
        self.grace_s = grace_s
        self.nav: dict[int, NDArray[np.float64]] = {}
        self.polar: dict[int, Polar] = {}
        self.due: dict[int, float] = {}
        """Step -> wall time [s] its first sensor came (lockstep)."""
        self.predicted: set[int] = set()
        """Steps whose own state is the prediction (a nav dropout)."""

    def offer_nav(self, k: int, own: NDArray[np.float64]) -> None:
        """The own state of step ``k`` (checked already)."""
        self.nav[k] = own

    def offer_polar(self, k: int, polar: NDArray[np.float64], valid: NDArray[np.bool_], clean: bool) -> None:
        """The polar rows of step ``k`` (refused rows NaN and not ``valid``; ``clean``: none refused). A copy with
        refused rows never replaces a clean one (another writer's garbage must not take a step's rows)."""
        held = self.polar.get(k)
        if held is None or clean or not held[2]:
            self.polar[k] = (polar, valid, clean)

    def mark_due(self, k: int, now: float) -> None:
        """A sensor of step ``k`` came at wall time ``now``: the others of the step are due within ``grace_s``."""
        self.due.setdefault(k, now)

    def complete(self, k: int) -> bool:
        """Step ``k`` has its own state and a clean polar message."""
        return k in self.nav and k in self.polar and self.polar[k][2]

    def first_after(self, k: int) -> int | None:
        """The first step after ``k`` with both sensors in (clean or not): where a late lockstep follower catches up."""
        later = [kk for kk in self.nav if kk in self.polar and kk > k]
        return min(later) if later else None

    def newest_complete_after(self, k: int) -> int | None:
        """The newest complete step after ``k`` (realtime: solve the latest, never an old one)."""
        ready = [kk for kk in self.nav if kk > k and self.complete(kk)]
        return max(ready) if ready else None

    def grace_over(self, k: int, now: float) -> bool:
        """The first sensor of step ``k`` came ``grace_s`` or more before wall time ``now``."""
        due = self.due.get(k)
        return due is not None and now >= due + self.grace_s

    def dropout(self, k: int, now: float, predict: Callable[[int], NDArray[np.float64] | None]) -> list[str] | None:
        """Step ``k`` once its grace is over: fill what is missing and return it (``["nav", "polar"]``, a part, or
        ``[]``: both in, a polar with refused rows is flown as it is); None: wait (grace not over, or no nav and
        ``predict(k)``, the own state predicted for step k, has none yet)."""
        if not self.grace_over(k, now):
            return None
        missing = []
        if k not in self.nav:
            own = predict(k)
            if own is None:
                return None
            self.nav[k] = own
            self.predicted.add(k)
            missing.append("nav")
        if k not in self.polar:
            m = self.n_others
            self.polar[k] = (np.full((m, 4), np.nan), np.zeros(m, dtype=bool), True)
            missing.append("polar")
        return missing

    def take(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], bool]:
        """Step ``k``'s (own state, polar, valid rows, own state predicted), removed from the inbox."""
        own = self.nav.pop(k)
        polar, valid, _ = self.polar.pop(k)
        predicted = k in self.predicted
        self.predicted = {kk for kk in self.predicted if kk > k}
        return own, polar, valid, predicted

    def forget_through(self, k: int) -> None:
        """Drop every sensor of step ``k`` and before (solved: a later message of them is refused as old)."""
        for buf in (self.nav, self.polar, self.due):
            for old in [kk for kk in buf if kk <= k]:
                del buf[old]


class EarlyMessages:
    """Messages of a step that came before the /clock of the step before it, kept until /clock gets there.

    /clock and the sensors come from different writers, and an executor takes one message per topic in turn: a
    /clock queue filled by another writer used to delay the true /clock behind the sensors, which were refused as
    "more than one step past /clock" and the lockstep follower stalled for good. Bounded: at most ``steps`` steps
    ahead, ``per_step`` messages per step; beyond, the message is not kept (and the node refuses it).
    """

    def __init__(self, steps: int = EARLY_STEPS, per_step: int = EARLY_PER_STEP) -> None:
        self.steps = steps
        self.per_step = per_step
        self.kept: dict[int, list[Callable[[], None]]] = {}
        """Step -> the retries of its messages, in arrival order."""

    def keep(self, k: int, clock_k: int, retry: Callable[[], None]) -> bool:
        """A message of step ``k`` with /clock at ``clock_k``: True if kept (``retry`` runs it once /clock is at
        k-1 or later); False if it is not early (k <= clock_k + 1) or beyond the bounds."""
        if k <= clock_k + 1 or k > clock_k + 1 + self.steps:
            return False
        kept = self.kept.setdefault(k, [])
        if len(kept) >= self.per_step:
            return False
        kept.append(retry)
        return True

    def release(self, clock_k: int) -> list[Callable[[], None]]:
        """/clock is at ``clock_k``: the retries of every kept step up to clock_k + 1, by step and arrival."""
        out: list[Callable[[], None]] = []
        for kk in sorted(kk for kk in self.kept if kk <= clock_k + 1):
            out.extend(self.kept.pop(kk))
        return out
