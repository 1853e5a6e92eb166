"""A radio that delays and loses: the channel model of the intents, per link sender -> receiver.

Each link (sender -> receiver) carries the sender's intent of every step. An intent sent at step j arrives
``delay_steps = ceil(latency_s / dt)`` steps after the step that would use it on an ideal radio
(``core.step_inputs.step_using``: the leader's at j, another follower's at j + 1), or is lost. Losses follow a
Gilbert-Elliott two-state Markov chain, one transition per sent intent: in the good state an intent is lost with
``loss_probability``, in the bad state with ``burst.loss_bad``; good -> bad with ``burst.p_good_to_bad``, bad -> good
with ``burst.p_bad_to_good`` (a bad spell lasts 1 / p_bad_to_good intents on average). Without ``burst`` the chain
stays good: independent losses of ``loss_probability``.

Deterministic: a link's losses are a pure function of (seed, sender, receiver, step), whatever the order in which
steps are asked, so the in-process simulator and the follower nodes draw the same ones.

Across processes in realtime the intents come over DDS whenever they come: ``deliver_buffered`` hands on an intent
of step j once the receiver's step is one that the delay lets it reach (j <= ``arriving(k)``), judged once by its
link (lost or kept), so the same channel sits on top of the real transport's own delay.

A receiver keeps the newest intent that arrived from each sender and uses it, aligned to its own time
(``follower.align_intent``), while its age (receiver time - the intent's stamp t0) is at most ``intent_max_age_s``;
older, the follower flies its estimate (auto) or zero (nmpcf) for that vehicle. In auto the intent's share fades
out over the last ``intent_fade_s`` of that age and back in at the same rate (``FollowerConfig.intent_fade``): no
jump in the command at the switch.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterable, Mapping

import numpy as np

from .follower import Intent
from .scenario.model import Burst, RadioModel
from .step_inputs import intent_step

__all__ = ["Burst", "RadioModel", "Link", "IntentReceiver", "chain", "mean_loss", "delay_steps", "link_seed"]

_CHUNK = 256
"""Steps a link draws at a time (its uniforms come in blocks, so a step's draw does not depend on who asked)."""


def chain(model: RadioModel) -> tuple[float, float, float, float]:
    """(p_good_to_bad, p_bad_to_good, loss in the good state, loss in the bad state) of the chain that draws the
    losses; independent losses are a chain that stays good."""
    b = model.burst
    if b is None:
        return 0.0, 1.0, model.loss_probability, 1.0
    return b.p_good_to_bad, b.p_bad_to_good, model.loss_probability, b.loss_bad


def mean_loss(model: RadioModel) -> float:
    """The stationary loss rate of a link: pi_bad loss_bad + (1 - pi_bad) loss_good."""
    g2b, b2g, lg, lb = chain(model)
    pi_bad = g2b / (g2b + b2g) if g2b > 0.0 else 0.0
    return pi_bad * lb + (1.0 - pi_bad) * lg


def delay_steps(latency_s: float, dt: float) -> int:
    """Whole steps of delay: ceil(latency / dt), a latency within 1e-9 of a whole number of steps being it."""
    return max(int(math.ceil(latency_s / dt - 1e-9)), 0)


def link_seed(seed: int, sender: str, receiver: str) -> list[int]:
    """The seed sequence of one link: the run's seed and a stable hash of the link (not Python's salted hash)."""
    return [int(seed), zlib.crc32(f"intent:{sender}->{receiver}".encode()), 28]


class Link:
    """One link's losses: ``lost(j)`` for the intent sent at step j >= 0, drawn in order by a seeded chain."""

    def __init__(self, model: RadioModel, seed: int, sender: str, receiver: str) -> None:
        self.chain = chain(model)
        self.lossy = mean_loss(model) > 0.0
        self._rng = np.random.default_rng(link_seed(seed, sender, receiver))
        self._lost: list[bool] = []
        self._bad = False  # the chain starts in the good state

    def lost(self, j: int) -> bool:
        """Whether the intent sent at step ``j`` is lost on this link."""
        if not self.lossy or j < 0:
            return False
        g2b, b2g, loss_good, loss_bad = self.chain
        while len(self._lost) <= j:
            u = self._rng.random((_CHUNK, 2))  # [loss, transition] per step
            for lo, tr in u.tolist():
                self._lost.append(lo < (loss_bad if self._bad else loss_good))
                self._bad = tr >= b2g if self._bad else tr < g2b
        return self._lost[j]


class IntentReceiver:
    """What one follower's radio hands it each step: the newest intent that arrived per sender, if young enough.

    ``model``: the channel; ``seed``: the run's; ``receiver``: this follower; ``leader``: the leader's name (whose
    intent of step k is used at k, the others' of k-1); ``dt``: the step [s].
    """

    def __init__(self, model: RadioModel, seed: int, receiver: str, leader: str, dt: float) -> None:
        self.model = model
        self.seed = seed
        self.receiver = receiver
        self.leader = leader
        self.dt = dt
        self.delay = delay_steps(model.latency_s, dt)
        self.max_age = math.inf if model.ideal else model.intent_max_age_s
        """The oldest intent handed on [s] (an ideal radio's are those of the step: no bound, as before)."""
        self.links: dict[str, Link] = {}
        self.held: dict[str, tuple[int, Intent]] = {}
        """Sender -> (step it was sent, the intent): the newest that arrived."""
        self.lost_count: dict[str, int] = {}
        """Sender -> intents of it lost on this link (that would have arrived by now)."""

    def link(self, sender: str) -> Link:
        """The link from ``sender`` (made on first use)."""
        if sender not in self.links:
            self.links[sender] = Link(self.model, self.seed, sender, self.receiver)
        return self.links[sender]

    def arriving(self, k: int, sender: str) -> int:
        """The step of ``sender``'s intent that arrives at step ``k`` (< 0: none), lost or not."""
        return intent_step(k, from_leader=sender == self.leader) - self.delay

    def expected(self, k: int, sender: str) -> int | None:
        """The step of ``sender``'s intent that arrives at step ``k``; None when there is none or the link lost it
        (a receiver does not wait for it)."""
        j = self.arriving(k, sender)
        return None if j < 0 or self.link(sender).lost(j) else j

    def deliver(self, k: int, t: float, senders: Iterable[str], arrived: Mapping[str, Intent]) -> dict[str, Intent]:
        """Step ``k`` at time ``t`` [s]: ``arrived`` holds each sender's intent of step ``arriving(k, sender)`` that
        was sent (and listened to); those the links do not lose become the newest held. Returns the intents the
        follower flies with (``intents``)."""
        senders = tuple(senders)
        for s in senders:
            if s not in arrived or self.arriving(k, s) < 0:
                continue
            j = self.expected(k, s)
            if j is None:
                self.lost_count[s] = self.lost_count.get(s, 0) + 1
            else:
                self.held[s] = (j, arrived[s])
        return self.intents(t, senders)

    def deliver_buffered(self, k: int, t: float, senders: Iterable[str],
                         buffers: Mapping[str, dict[int, Intent]]) -> dict[str, Intent]:
        """Realtime step ``k`` at time ``t`` [s]: ``buffers`` hold every intent that came, by sender and its step.
        Each one of a step j <= ``arriving(k, sender)`` (its latency is over) is judged by its link, once: a lost
        one is counted, a kept one newer than the held becomes the held; judged ones leave the buffer (a later
        one stays for a later step). Returns the intents the follower flies with (``intents``)."""
        senders = tuple(senders)
        for s in senders:
            buf = buffers.get(s)
            if not buf:
                continue
            limit = self.arriving(k, s)
            held = self.held.get(s)
            for j in sorted(x for x in buf if x <= limit):
                intent = buf.pop(j)
                if self.link(s).lost(j):
                    self.lost_count[s] = self.lost_count.get(s, 0) + 1
                elif held is None or j > held[0]:
                    held = self.held[s] = (j, intent)
        return self.intents(t, senders)

    def intents(self, t: float, senders: Iterable[str]) -> dict[str, Intent]:
        """The intents of ``senders`` the follower flies with at its time ``t`` [s]: held and at most
        ``intent_max_age_s`` old."""
        out = {}
        for s in senders:
            held = self.held.get(s)
            if held is not None and t - held[1].t0 <= self.max_age + 1e-9:
                out[s] = held[1]
        return out

    def clear(self) -> None:
        """The radio failed: nothing held is used again."""
        self.held.clear()
