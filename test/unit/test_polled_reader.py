"""ros.polled_reader: a take after a bell waits for the message the bell announced (the doorbell and the polled
reader are two DDS readers, and the bell can come first); never for a message already taken; at most BELL_WAIT_S."""

from __future__ import annotations

import time
from typing import Any

import pytest

pytest.importorskip("rclpy")

from nmpc_formation.ros import polled_reader  # noqa: E402
from nmpc_formation.ros.polled_reader import BELL_WAIT_S, PolledReader, bell_counts  # noqa: E402


class FakeHandle:
    """A reader's queue; ``arrive``: (after so many more take_message calls, message) still on their way."""

    def __init__(self) -> None:
        self.queue: list[Any] = []
        self.arrive: list[tuple[int, Any]] = []
        self.calls = 0

    def __enter__(self) -> None:
        return None

    def __exit__(self, *_a: object) -> None:
        return None

    def take_message(self, _type: Any, _raw: bool) -> Any:
        self.calls += 1
        self.queue += [m for n, m in self.arrive if n <= self.calls]
        self.arrive = [(n, m) for n, m in self.arrive if n > self.calls]
        return self.queue.pop(0) if self.queue else None


class FakeSub:
    def __init__(self) -> None:
        self.handle = FakeHandle()
        self.msg_type, self.raw = object, True


def test_a_take_after_a_bell_waits_for_its_message(monkeypatch: pytest.MonkeyPatch) -> None:
    # what is tested is the wait, not its 5 ms bound: on a loaded machine three 50 us sleeps took longer than 5 ms
    # and the message was written off (scripts/test_cpu_paths.sh, two suites side by side)
    monkeypatch.setattr(polled_reader, "BELL_WAIT_S", 5.0)
    sub = FakeSub()
    r = PolledReader(sub)
    r.ring()
    sub.handle.arrive = [(4, ("m1", {}))]  # the bell came first: the message is in the reader 3 polls later
    assert r.take() == [("m1", {})]  # waited for, not left to the owner's timer
    assert r.waits == 1 and r.written_off == 0 and r.taken == r.rung == 1


def test_a_message_taken_before_its_bell_is_not_waited_for() -> None:
    sub = FakeSub()
    r = PolledReader(sub)
    sub.handle.queue += [("m1", {}), ("m2", {})]
    r.ring()
    assert len(r.take()) == 2  # the first bell's take got both
    calls = sub.handle.calls
    r.ring()
    assert r.take() == []  # the second bell: its message is in already
    assert sub.handle.calls == calls + 1 and r.waits == 0  # one look, no wait


def test_a_bell_whose_message_never_comes_is_written_off_once() -> None:
    sub = FakeSub()
    r = PolledReader(sub)
    r.ring()
    t0 = time.perf_counter()
    assert r.take() == []
    assert time.perf_counter() - t0 >= BELL_WAIT_S and r.written_off == 1
    calls = sub.handle.calls
    assert r.take() == [] and sub.handle.calls == calls + 1  # not waited for again
    assert bell_counts([r]) == {"bell_waits": 1, "bell_wait_max_ms": round(r.wait_max_s * 1e3, 3),
                                "bells_written_off": 1}
