"""The attacks of ``faults.hostile``: what one ``--attack`` says and its parser.

Each ``--attack TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S`` sends from simulated time FROM_S to TO_S (the true
/clock, believed by the core StepClock rule as every node does, so the attacker's own forgeries do not
move its schedule). TOPIC is one of ``TOPICS`` (VEHICLE ``*`` for /clock and /diagnostics); RATE is in
messages per wall second, or with a trailing ``x`` a multiple of the topic's own rate (the true /clock's
steps per wall second, measured over the last second: realtime 10 Hz, lockstep what the run does):
``flood`` at ``10x`` is the issue's "10x its own message rate", at ``1000`` a 1 kHz flood. KIND:

* ``malformed``: a valid message of the current step broken by 1-3 ``faults.mutate`` MALFORMED mutations
  (for truth and cmd_accel the ones below): refusable from the message alone;
* ``contextual``: a ``mutate`` CONTEXTUAL mutation (stamps out of order or from the future, absurd but
  finite values, intents of the wrong length; commands beyond u_max or for another step);
* ``plausible``: garbage every per-message check lets pass (``faults.garbage`` from the true flight, and
  ``rogue --mode sensors``'s random in-range values); for truth: a state 50-500 m off stamped for the next
  step; for /clock and the others: as ``contextual``;
* ``forged_clock``: /clock (or a vehicle's truth) of a later step and its "confirmation" (k+j, k+j+1), j random;
* ``future``: stamped 2..1000 steps ahead of the true step;
* ``flood``: the four kinds above in turn, at RATE times the topic's own rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from nmpc_formation.interfaces import topics

__all__ = ["TOPICS", "KINDS", "FLOOD_MIX", "AHEAD", "AHEAD_KINDS", "Attack", "parse_attack", "topic_name"]

TOPICS = ("clock", "truth", "cmd_accel", "intent", "nav", "polar", "diagnostics")
"""Every topic a node of the system reads (ros/topics.py): /clock (every node, the launcher), the truth (the
sensor emulator), cmd_accel (the simulator), intents and sensors (the followers), /diagnostics (the simulator
before step 0, the launcher)."""
KINDS = ("malformed", "contextual", "plausible", "forged_clock", "future", "flood")
FLOOD_MIX = ("malformed", "contextual", "plausible", "future")
"""What a ``flood`` sends, in turn."""
AHEAD = "#ahead"
"""Suffix of the key of the capped writer of a topic (/clock, a truth): claims of a later step only."""
AHEAD_KINDS = {"clock": ("forged_clock", "future"), "truth": ("forged_clock", "future", "plausible")}
"""Kinds that claim a later step, per topic: sent by the capped writer (``AHEAD``)."""


@dataclass
class Attack:
    """One ``--attack``, and what the hostile process keeps of it while it runs (schedule, count, message pool)."""

    topic: str
    vehicle: str
    kind: str
    rate: float
    from_s: float
    to_s: float
    relative: bool = False
    """RATE is a multiple of the topic's own rate (the true steps per wall second), not Hz."""
    next_wall: float = 0.0
    sent: int = 0
    pool: dict[str, list[list[bytes]]] = field(default_factory=dict)
    pool_k: int = -1

    @property
    def key(self) -> str:
        """The topic's name as it is counted: ``/clock``, ``/F1/sensors/nav``, ..."""
        return topic_name(self.topic, self.vehicle)


def topic_name(topic: str, vehicle: str) -> str:
    """The ROS name of an attack's TOPIC for VEHICLE (``nav``, ``F1`` -> ``/F1/sensors/nav``)."""
    return {"clock": topics.CLOCK, "diagnostics": topics.DIAGNOSTICS, "truth": topics.truth(vehicle),
            "cmd_accel": topics.cmd_accel(vehicle), "intent": topics.intent(vehicle), "nav": topics.nav(vehicle),
            "polar": topics.polar(vehicle)}[topic]


def parse_attack(text: str, vehicles: tuple[str, ...], followers: tuple[str, ...]) -> Attack:
    """``TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S`` -> Attack; ValueError naming what is wrong."""
    parts = text.split(":")
    if len(parts) != 6:
        msg = f"--attack {text!r}: must be TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S"
        raise ValueError(msg)
    topic, vehicle, kind = parts[:3]
    if topic not in TOPICS:
        msg = f"--attack {text!r}: topic {topic!r} must be one of {', '.join(TOPICS)}"
        raise ValueError(msg)
    if kind not in KINDS:
        msg = f"--attack {text!r}: kind {kind!r} must be one of {', '.join(KINDS)}"
        raise ValueError(msg)
    allowed = ("*",) if topic in ("clock", "diagnostics") else followers if topic in ("nav", "polar") else vehicles
    if vehicle not in allowed:
        msg = f"--attack {text!r}: vehicle {vehicle!r} must be one of {', '.join(allowed)} for {topic}"
        raise ValueError(msg)
    relative = parts[3].endswith("x")
    try:
        rate, from_s, to_s = float(parts[3].rstrip("x")), float(parts[4]), float(parts[5])
    except ValueError:
        rate = from_s = to_s = math.nan
    if not (0 < rate <= 5000 and 0 <= from_s <= to_s < math.inf):
        msg = (f"--attack {text!r}: RATE must be in (0, 5000] Hz or a multiple of the own rate ('10x'), "
               "0 <= FROM_S <= TO_S (s, simulated)")
        raise ValueError(msg)
    return Attack(topic, vehicle, kind, rate, from_s, to_s, relative=relative)
