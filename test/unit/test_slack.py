"""ros.slack: work that waits while the group is busy (some member has answered the step, some not), at most
MAX_WAIT_S, oldest first; done at once when it is not."""

from __future__ import annotations

from typing import Any

import pytest

pytest.importorskip("rclpy")

from nmpc_formation.ros import slack as slack_mod  # noqa: E402
from nmpc_formation.ros.slack import MAX_WAIT_S, Slack  # noqa: E402


class FakeTimer:
    def __init__(self, callback: Any) -> None:
        self.callback, self.armed = callback, True

    def cancel(self) -> None:
        self.armed = False

    def reset(self) -> None:
        self.armed = True


class FakeNode:
    def __init__(self) -> None:
        self.timers: list[FakeTimer] = []

    def create_timer(self, period: float, callback: Any) -> FakeTimer:
        assert period == MAX_WAIT_S
        self.timers.append(FakeTimer(callback))
        return self.timers[-1]


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    now = [100.0]
    monkeypatch.setattr(slack_mod, "wall", lambda: now[0])
    return now


def _group(n: int) -> tuple[FakeNode, Slack, list[bool]]:
    node, s, due = FakeNode(), Slack(), [True] * n
    for i in range(n):
        s.join(node, lambda i=i: due[i])
    return node, s, due


def test_work_waits_while_the_group_answers_then_runs_oldest_first(clock: list[float]) -> None:
    node, s, due = _group(3)
    done: list[str] = []
    assert len(node.timers) == 1 and not node.timers[0].armed  # one timer, armed only while work waits
    due[0] = False  # F1 has answered, F2 and F3 not: busy
    s.defer(lambda: done.append("F1 intent"))
    assert done == [] and node.timers[0].armed
    due[1] = False
    s.run()  # F3 still to answer
    s.defer(lambda: done.append("F2 intent"))
    assert done == []
    due[2] = False
    s.run()
    assert done == ["F1 intent", "F2 intent"] and s.runs == 1 and s.forced == 0 and not node.timers[0].armed
    s.run()
    assert s.runs == 1  # nothing waiting: not counted


def test_before_the_first_answer_and_after_the_last_work_is_done_at_once(clock: list[float]) -> None:
    node, s, due = _group(2)
    done: list[str] = []
    s.defer(lambda: done.append("leader intent"))  # both waiting for their sensors: the cores are free
    due[0] = due[1] = False
    s.defer(lambda: done.append("other group's intent"))  # both answered
    assert done == ["leader intent", "other group's intent"] and not node.timers[0].armed and s.runs == 0
    alone, done1 = _group(1), []
    alone[1].defer(lambda: done1.append(1))
    alone[2][0] = False
    alone[1].defer(lambda: done1.append(2))
    assert done1 == [1, 2]  # a group of one is never busy


def test_a_member_that_never_answers_holds_the_work_at_most_max_wait(clock: list[float]) -> None:
    node, s, due = _group(2)
    done: list[int] = []
    due[0] = False  # F2's sensors never come
    s.defer(lambda: done.append(1))
    clock[0] += MAX_WAIT_S / 2
    node.timers[0].callback()
    s.run()
    assert done == []
    clock[0] += MAX_WAIT_S / 2 + 1e-6
    node.timers[0].callback()
    assert done == [1] and s.forced == 1 and s.runs == 0 and not node.timers[0].armed
    s.defer(lambda: done.append(2))  # a later batch waits from its own start
    clock[0] += MAX_WAIT_S / 2
    s.run()
    assert done == [1]
    clock[0] += MAX_WAIT_S / 2 + 1e-6
    s.run()
    assert done == [1, 2] and s.forced == 2


def test_work_deferred_behind_waiting_work_keeps_its_turn(clock: list[float]) -> None:
    node, s, due = _group(2)
    done: list[str] = []
    due[0] = False
    s.defer(lambda: (done.append("a"), s.defer(lambda: done.append("c"))))
    due[1] = False
    s.defer(lambda: done.append("b"))  # the group is idle now, but "a" waits: behind it, not before
    assert done == []
    node.timers[0].callback()  # the timer with the group idle: an ordinary run; "c", deferred by "a", after "b"
    assert done == ["a", "b", "c"] and s.runs == 1 and s.forced == 0 and not s.work
