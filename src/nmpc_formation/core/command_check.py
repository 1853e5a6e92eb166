"""Which command drives a vehicle's truth at step k: the simulator's accept / refuse rule and the hold rule.

The simulator stands in for the aircraft, so it takes only commands an aircraft could fly and only the one
made for the step it waits for (issue 10, item 3). A command is refused when it is not finite, when
abs(a_T) or abs(a_N) is beyond u_max (per axis: Eq. 17 of the paper, abs(u_1), abs(u_2) <= u_max, which is
what the solver's projection enforces), when it is stamped for a step not yet reached (a burst pre-stamped
for future steps), for a step already flown, or when the step already has one (a second writer on the
topic). Each refusal is counted per vehicle and reason.

Which writer's commands count (``CommandWriter``, issue 25): DDS authenticates no writer, and rclpy's message info
names none, but each writer numbers what it writes (the publication sequence number, 1, 2, ...) and a vehicle's
node writes one command per step it answers. So a command whose number is beyond the step count (``step + 1``) is
no vehicle's (``beyond_count``); while the vehicle's own node is its topic's only writer (the graph says so:
``sole``) every command is its node's and fixes the line of numbers; while another writer is matched only a
command that continues that line (its number the last one + 1) is the node's, any other is refused
(``not_the_source``) and the vehicle flies its last command, then the hold rule. A line that has not gone on for the
hold (``stale_steps``) is given up: a node restarted after SIGKILL writes from 1 again while its dead writer is still
matched (DDS forgets it only when its lease ends, up to 20 s), and is taken again from its first flyable command.
Not closed: a writer that matches the vehicle's count exactly (one more than the node's last, sent before the
node's own) takes the step, and keeps the vehicle while it keeps pace; one that is there before the vehicle's node
wrote its first command, or once the node's line went quiet for the hold, may take the next flyable one (the line
is then its).

Which command is fresh at step k: lockstep the one stamped k, realtime the newest accepted since the last
step; without one, core ``hold.CommandHold`` says what is flown (the last fresh command for ``hold_s`` from
the step it was applied at, then zero acceleration).

Which vehicles are silent (``Silence``): lockstep, a vehicle with no command of the step ``command_timeout_s`` after
the step was published is no longer waited for the full timeout, until its next command is accepted; realtime, a
vehicle flown straight is silent until a fresh command is applied again. Lockstep advances once every vehicle has
its command of the step or is silent, but a silent vehicle that may still be alive (any command on its topic,
accepted or not, within ``alive_s``, or a writer still matched on its command topic) is waited for ``wait_s`` per
step: a follower that fell one step behind (its sensors of a step lost in a flood) answers late, every answer
refused as ``past_step``, and one busy reading a flood's backlog sends nothing for seconds; without that short
wait the simulator raced ahead of either for ever. A dead vehicle (no sign, no writer) costs nothing.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence

import numpy as np
from numpy.typing import NDArray

from .hold import FRESH, HELD, STRAIGHT, CommandHold

__all__ = ["COMMAND_REASONS", "FRESH", "HELD", "STRAIGHT", "CommandInbox", "CommandWriter", "Silence",
           "beyond_u_max"]

COMMAND_REASONS: dict[str, str] = {
    "malformed": "not a readable command (frame, stamp off the step grid, a value not finite)",
    "not_finite": "a value not finite",
    "beyond_u_max": "abs(a_T) or abs(a_N) beyond u_max (per axis, Eq. 17)",
    "future_step": "stamped for a step the simulator has not reached",
    "past_step": "stamped for a step already flown",
    "second_for_step": "a second command for a step that already has one",
    "beyond_count": "its writer has written more commands than there were steps: not the vehicle's node",
    "not_the_source": "another writer is on the topic and this one does not continue the vehicle's numbers",
}
"""Why a command is refused: code -> a few words (the code is what /diagnostics and the report count)."""


def beyond_u_max(cmd: NDArray[np.float64], u_max: float) -> NDArray[np.bool_]:
    """Per command [a_T, a_N] (..., 2) [m/s^2]: beyond ``u_max`` on either axis (Eq. 17, the rule of ``offer``;
    the scenario loader refuses a leader profile by it)."""
    over: NDArray[np.bool_] = np.any(np.abs(np.asarray(cmd, dtype=np.float64)) > u_max * (1.0 + 1e-12), axis=-1)
    return over


class CommandWriter:
    """Whose commands a vehicle's topic carries, from each command's publication sequence number (module doc)."""

    def __init__(self, stale_steps: int = 5) -> None:
        self.stale_steps = max(int(stale_steps), 1)
        self.last_seq: int | None = None
        """The number of the last command attributed to the vehicle's node (None: none yet)."""
        self.last_step = 0
        """The simulator's step when the line last went on."""

    def bound(self, step: int) -> bool:
        """Whether there is a line, and it went on within ``stale_steps`` of ``step``."""
        return self.last_seq is not None and step - self.last_step < self.stale_steps

    def check(self, seq: int | None, step: int, sole: bool) -> str:
        """'' when a command numbered ``seq`` (None: the rmw gives no numbers, no rule) may be the vehicle node's at
        ``step`` (the step the simulator waits for or applies next), else the reason code."""
        if seq is None:
            return ""
        if seq > step + 1:
            return "beyond_count"
        if sole or not self.bound(step) or seq == (self.last_seq or 0) + 1:
            return ""
        return "not_the_source"

    def advance(self, seq: int | None, step: int, sole: bool, accepted: bool) -> None:
        """After ``check`` said '' of a command the node itself may send (flyable, or a late answer): the line goes
        on with ``seq`` (sole: always; bound: one that continues it; not bound yet: the first accepted one). What no
        node sends (not finite, beyond u_max, for a future step) never moves it: another writer's such command,
        numbered as the node's next, would lock the node out."""
        if seq is not None and (sole or self.bound(step) or accepted):
            self.last_seq, self.last_step = seq, step


class CommandInbox:
    """Commands of every vehicle between their arrival and the step that applies them."""

    def __init__(self, names: Sequence[str], u_max: float, dt: float, hold_s: float, lockstep: bool) -> None:
        if not (u_max > 0 and math.isfinite(u_max)):
            msg = f"u_max = {u_max}: must be finite and > 0 m/s^2"
            raise ValueError(msg)
        self.names = tuple(names)
        self.u_max, self.dt, self.hold_s, self.lockstep = float(u_max), float(dt), float(hold_s), lockstep
        self.pending: dict[str, dict[int, NDArray[np.float64]]] = {n: {} for n in self.names}
        """Accepted commands not applied yet, per vehicle by step."""
        self.hold = {n: CommandHold(dt, hold_s) for n in self.names}
        """Per vehicle what is flown without a fresh command."""
        self.last_stamp: dict[str, int] = {}
        """Per vehicle the stamp of the last fresh command applied (realtime: older ones are past)."""
        self.refused: dict[str, dict[str, int]] = {n: {} for n in self.names}
        """Per vehicle, per COMMAND_REASONS code, how many were refused."""
        self.writers = {n: CommandWriter(max(round(hold_s / dt), 1)) for n in self.names}
        """Per vehicle whose numbers are its node's (``CommandWriter``)."""

    @property
    def refused_total(self) -> int:
        return sum(sum(r.values()) for r in self.refused.values())

    def refuse(self, vehicle: str, reason: str) -> None:
        """Count a refusal made elsewhere (a message that could not be read: 'malformed')."""
        per = self.refused[vehicle]
        per[reason] = per.get(reason, 0) + 1

    def offer(self, vehicle: str, k: int, cmd: NDArray[np.float64], step: int, seq: int | None = None,
              sole: bool = True) -> str:
        """Offer ``vehicle``'s command [a_T, a_N] (m/s^2) stamped for step k while the simulator is at ``step``
        (lockstep: the step it waits for; realtime: the next step it applies), its writer's publication sequence
        number ``seq`` (None: unknown) and whether the vehicle's node is the topic's only writer (``sole``). '' when
        accepted (pending), else the COMMAND_REASONS code it was refused for (and counted): what the command says
        first, then whose it is (``CommandWriter``), then a second one for the step."""
        c = np.asarray(cmd, dtype=np.float64)
        writer = self.writers[vehicle]
        whose = writer.check(seq, step, sole)
        reason = ""
        if not np.all(np.isfinite(c)):
            reason = "not_finite"
        elif np.any(beyond_u_max(c, self.u_max)):
            reason = "beyond_u_max"
        elif k > step:
            reason = "future_step"
        elif k < step and (self.lockstep or k <= self.last_stamp.get(vehicle, -1)):
            reason = "past_step"
        elif whose:
            reason = whose
        elif k in self.pending[vehicle]:
            reason = "second_for_step"
        if not whose and reason in ("", "past_step"):  # (what the node itself may send: a late answer included)
            writer.advance(seq, step, sole, accepted=not reason)
        if reason:
            self.refuse(vehicle, reason)
            return reason
        self.pending[vehicle][k] = c
        return ""

    def describe(self, vehicle: str, k: int, cmd: NDArray[np.float64], step: int, reason: str) -> str:
        """One line: which command was refused and why."""
        a_t, a_n = (float(x) for x in np.asarray(cmd, dtype=np.float64))
        what = f"cmd_accel of {vehicle} for step {k} (a_T {a_t:.6g}, a_N {a_n:.6g} m/s^2)"
        if reason == "beyond_u_max":
            return f"{what}: beyond u_max = {self.u_max:.4g} m/s^2 per axis"
        if reason in ("future_step", "past_step"):
            return f"{what}: the simulator {'waits for' if self.lockstep else 'is at'} step {step}"
        return f"{what}: {COMMAND_REASONS.get(reason, reason)}"

    def has(self, vehicle: str, k: int) -> bool:
        """Whether the command of step k of ``vehicle`` is in (lockstep waits for it)."""
        return k in self.pending[vehicle]

    def take(self, vehicle: str, k: int) -> tuple[NDArray[np.float64], int]:
        """Command applied to ``vehicle`` at step k and its source: FRESH, HELD (its last one, within hold_s of
        the step it was applied at) or STRAIGHT (zero). Lockstep takes the command made for step k; realtime
        the newest accepted."""
        pend = self.pending[vehicle]
        fresh_k = None
        cmd = None
        if pend:
            fresh_k = (k if k in pend else None) if self.lockstep else max(pend)
            cmd = None if fresh_k is None else pend[fresh_k]
            upto = k if fresh_k is None else max(k, fresh_k)
            for kk in [kk for kk in pend if kk <= upto]:
                del pend[kk]
        if fresh_k is not None and cmd is not None:
            self.last_stamp[vehicle] = fresh_k
            return self.hold[vehicle].fresh(k, cmd)
        return self.hold[vehicle].without(k)


class Silence:
    """The vehicles whose commands stopped: waited for in lockstep only ``wait_s`` per step while they show signs
    of life (a command on their topic within ``alive_s``), not at all when dead; reported until they command
    again. Times are wall seconds, given by the caller."""

    def __init__(self, wait_s: float = 0.0, alive_s: float = 0.0) -> None:
        if not (0.0 <= wait_s < math.inf and 0.0 <= alive_s < math.inf):
            msg = f"Silence(wait_s={wait_s}, alive_s={alive_s}): both must be finite and >= 0 s"
            raise ValueError(msg)
        self.vehicles: set[str] = set()
        self.wait_s, self.alive_s = float(wait_s), float(alive_s)
        self.last_sign: dict[str, float] = {}
        """Per vehicle the wall time of its last command message, accepted or refused."""

    def sign_of_life(self, vehicle: str, now: float) -> None:
        """A command message of ``vehicle`` arrived at wall time ``now`` (whatever became of it)."""
        self.last_sign[vehicle] = now

    def waited_for(self, vehicle: str, now: float, step_wall: float, connected: Collection[str] = ()) -> bool:
        """Whether silent ``vehicle`` is still waited for at ``now``, the step published at ``step_wall``: it may
        be alive (it showed life within ``alive_s``, or it is in ``connected``: its command topic still has a
        writer) and the step's ``wait_s`` is not over."""
        sign = self.last_sign.get(vehicle)
        alive = vehicle in connected or (sign is not None and now - sign <= self.alive_s)
        return alive and now - step_wall < self.wait_s

    def lockstep_ready(self, inbox: CommandInbox, k: int, now: float = 0.0, step_wall: float = -math.inf,
                       connected: Collection[str] = ()) -> bool:
        """Every vehicle has its command of step ``k`` in ``inbox`` or is silent and no longer waited for (the
        step published at wall ``step_wall``, now ``now``; ``connected``: the vehicles whose command topic has a
        writer): the step can be flown."""
        return all(inbox.has(n, k) or (n in self.vehicles and not self.waited_for(n, now, step_wall, connected))
                   for n in inbox.names)

    def timed_out(self, inbox: CommandInbox, k: int) -> list[str]:
        """Lockstep, ``command_timeout_s`` after step ``k`` was published: the vehicles without a command of step k
        that were not silent yet, now silent (the step is flown without waiting for them)."""
        new = [n for n in inbox.names if not inbox.has(n, k) and n not in self.vehicles]
        self.vehicles.update(new)
        return new

    def heard(self, vehicle: str) -> bool:
        """A command of ``vehicle`` was accepted: True if it was silent (it is not any more)."""
        was = vehicle in self.vehicles
        self.vehicles.discard(vehicle)
        return was

    def applied(self, vehicle: str, source: int) -> str:
        """Realtime, the command applied to ``vehicle`` came from ``source``: 'back' when a silent vehicle is
        FRESH again, 'straight' when a vehicle not yet silent is flown STRAIGHT (now silent), else ''."""
        if source == FRESH and vehicle in self.vehicles:
            self.vehicles.discard(vehicle)
            return "back"
        if source == STRAIGHT and vehicle not in self.vehicles:
            self.vehicles.add(vehicle)
            return "straight"
        return ""
