"""ros.clock_share: one /clock reader for a process's followers: every member gets every message, oldest first,
even when a member's callback drains again (its step publishes, another member's input comes in)."""

from __future__ import annotations

from typing import Any

import pytest

pytest.importorskip("rclpy")

from nmpc_formation.ros.clock_share import ClockShare  # noqa: E402


class FakeReader:
    def __init__(self) -> None:
        self.queue: list[Any] = []

    def take(self) -> list[Any]:
        out, self.queue = self.queue, []
        return out


def _share(reader: FakeReader) -> ClockShare:
    share = ClockShare()
    share.reader = reader  # type: ignore[assignment]
    return share


def test_every_member_gets_every_message_in_order() -> None:
    reader, got = FakeReader(), []
    share = _share(reader)
    share.members += [lambda m, i: got.append(("A", m)), lambda m, i: got.append(("B", m))]
    reader.queue += [(1, {}), (2, {})]
    share.drain()
    assert got == [("A", 1), ("B", 1), ("A", 2), ("B", 2)]


def test_a_drain_from_inside_a_member_keeps_the_order_for_the_others() -> None:
    reader, got = FakeReader(), []
    share = _share(reader)

    def a(m: int, _i: Any) -> None:
        got.append(("A", m))
        if m == 1:  # A's step: a new /clock is in, and A's own next input drains again
            reader.queue.append((2, {}))
            share.drain()

    share.members += [a, lambda m, i: got.append(("B", m))]
    reader.queue.append((1, {}))
    share.drain()
    assert got == [("A", 1), ("B", 1), ("A", 2), ("B", 2)]  # B never saw 2 before 1


def test_leaving_stops_the_deliveries() -> None:
    reader, got = FakeReader(), []
    share = _share(reader)

    def b(m: int, _i: Any) -> None:
        got.append(("B", m))

    share.members += [lambda m, i: got.append(("A", m)), b]
    share.leave(b)
    reader.queue.append((1, {}))
    share.drain()
    assert got == [("A", 1)]
