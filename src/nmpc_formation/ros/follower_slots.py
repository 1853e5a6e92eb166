"""The slots a follower flies (core ``slot_changes.SlotSchedule``): the scenario's missions, and the slot requests
its leader relayed on ``<leader>/slots`` (topics.slots), read only when it listens to the leader's intent.

A relay is flown only once the leader's own /diagnostics status announced it (core ``RelayCheck``: its step and
digest in ``slot_relays_announced``); one that is never announced is refused (``not_announced``) PATIENCE_STEPS
after its step. (No writer check on the status: rclpy's EventsExecutor hands no MessageInfo to a callback.)"""

from __future__ import annotations

import struct

from ..core.scenario import Scenario
from ..core.slot_changes import MAX_KEPT, RelayCheck, Slots, SlotSchedule, check_size, validate_slots
from . import convert

__all__ = ["SlotRequests", "ANNOUNCED_KEY", "MAX_STATUS_BYTES", "announcement_of"]

MAX_STATUS_BYTES = 65536
"""A /diagnostics array larger than this [bytes] is not read for an announcement (the leader's is about 1 KB)."""

ANNOUNCED_KEY = "slot_relays_announced"
"""The leader's status value that announces its relays (core ``slot_changes.announcement``)."""


class SlotRequests:
    """The relayed requests, kept by the step they are flown from, and the last MAX_KEPT of them for the report."""

    def __init__(self, sc: Scenario, leader: str, leader_status: str) -> None:
        """``leader``: the leader vehicle (its frame); ``leader_status``: its node's name in /diagnostics."""
        self.sc = sc
        self.leader = leader
        self.leader_status = leader_status
        self.schedule = SlotSchedule(sc)
        self.check = RelayCheck()
        self.kept: list[dict[str, int]] = []
        self.accepted = 0
        """Relays flown (the report keeps the last MAX_KEPT)."""

    def offer(self, data: bytes, last_done: int) -> tuple[int, int | None]:
        """A serialized relay: (step it is stamped for, step it is flown from, None while the leader has not
        announced it). Raises FormationError, one bounded line, for an oversized, malformed or impossible one."""
        check_size(self.sc, len(data))
        msg = convert.slots_from_cdr(data, self.leader)
        _, names, rho, theta = convert.slots_from_msg(msg, self.leader)
        k = convert.step_of(msg.header.stamp, self.sc.controller.dt, "slots stamp")
        slots = validate_slots(self.sc, names, rho, theta)
        return k, (self._fly(k, slots, last_done) if self.check.relay(k, slots) else None)

    def on_status(self, raw: bytes, last_done: int) -> list[tuple[int, int]]:
        """A serialized /diagnostics array: the leader's status (by name) confirms pending relays; (step, flown
        from) of each. Any other status (no announcement in it: every other node's, and the leader's before its first
        relay), or one too large, costs a search of its bytes only; the rest is read from the bytes
        (``announcement_of``: no rclpy deserializer, which a SIGINT in it turns into a TypeError traceback)."""
        if len(raw) > MAX_STATUS_BYTES or ANNOUNCED_KEY.encode() not in raw:
            return []
        text = announcement_of(bytes(raw), self.leader_status)
        if text is None:
            return []
        return [(k, self._fly(k, slots, last_done)) for k, slots in self.check.status(text)]

    def expire(self, k: int) -> int:
        """Once step k is solved: the relays never announced in time, dropped (core ``RelayCheck.expire``)."""
        return self.check.expire(k)

    def _fly(self, k: int, slots: Slots, last_done: int) -> int:
        use = max(k, last_done + 1)
        self.schedule.add(use, slots)
        self.accepted += 1
        self.kept = [*self.kept[-(MAX_KEPT - 1):], {"step": k, "from_step": use, "margin_steps": k - last_done}]
        return use


class _Cdr:
    """A little-endian CDR reader over ``data`` (after its 4-byte encapsulation header); IndexError when short."""

    def __init__(self, data: bytes) -> None:
        if data[:2] != b"\x00\x01":
            raise IndexError("not little-endian CDR")
        self.data, self.pos = data, 4

    def u32(self) -> int:
        self.pos += -(self.pos - 4) % 4
        if self.pos + 4 > len(self.data):
            raise IndexError("short")
        (v,) = struct.unpack_from("<I", self.data, self.pos)
        self.pos += 4
        return int(v)

    def string(self) -> bytes:
        n = self.u32()
        if n < 1 or self.pos + n > len(self.data):
            raise IndexError("short")
        self.pos += n
        return self.data[self.pos - n:self.pos - 1]

    def skip_byte(self) -> None:
        self.pos += 1


def announcement_of(data: bytes, status_name: str) -> str | None:
    """The ``slot_relays_announced`` value of the status named ``status_name`` in a serialized
    diagnostic_msgs/DiagnosticArray (None: none such, or bytes that are not one). Reads only lengths and strings,
    each bounded by the data itself."""
    try:
        r = _Cdr(data)
        r.u32()  # header.stamp.sec
        r.u32()  # header.stamp.nanosec
        r.string()  # header.frame_id
        name, key = status_name.encode(), ANNOUNCED_KEY.encode()
        for _ in range(r.u32()):
            r.skip_byte()  # level
            this = r.string()
            r.string()  # message
            r.string()  # hardware_id
            for _ in range(r.u32()):
                k, v = r.string(), r.string()
                if this == name and k == key:
                    return v.decode("ascii")
        return None
    except (IndexError, struct.error, UnicodeDecodeError):
        return None
