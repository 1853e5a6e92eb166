"""core.step_inputs without ROS: which inputs make a follower's step k, how long it waits, when a step is a
dropout, and the messages kept ahead of /clock (the rules of the follower node, its harness and the replay)."""

from __future__ import annotations

import numpy as np
import pytest

from nmpc_formation.core.follower import Intent
from nmpc_formation.core.step_inputs import (
    EarlyMessages,
    IntentInbox,
    SensorInbox,
    intent_step,
    listening,
    listens,
    step_using,
)

DT = 0.1


def _intent(k: int) -> Intent:
    return Intent(t0=k * DT, dt=DT, accel=np.full((5, 2), float(k)))


@pytest.mark.parametrize(("radio", "mode", "want"), [
    (True, "nmpcf", True), (True, "auto", True), (True, "nmpcf-m", False), (True, "nmpcf-zero", False),
    (False, "nmpcf", False), (False, "auto", False),
])
def test_a_follower_listens_only_with_the_radio_on_and_a_mode_that_uses_intents(radio: bool, mode: str,
                                                                                 want: bool) -> None:
    assert listens(radio, mode) is want


def test_step_k_uses_the_leaders_intent_of_k_and_the_followers_of_k_minus_1() -> None:
    assert intent_step(7, from_leader=True) == 7 and intent_step(7, from_leader=False) == 6
    for k in range(5):
        for lead in (True, False):
            assert step_using(intent_step(k, lead), lead) == k
    box = IntentInbox(("L", "F2"), "L", lockstep=True, grace_s=0.5, timeout_s=1.0)
    assert box.wanted(0) == [("L", 0)]  # no follower intent of step -1
    assert box.wanted(3) == [("L", 3), ("F2", 2)]


def test_lockstep_waits_for_a_missing_intent_for_the_grace_then_flies_without_it_and_marks_the_link() -> None:
    box = IntentInbox(("L", "F2"), "L", lockstep=True, grace_s=0.5, timeout_s=1.0)
    box.offer("L", 0, _intent(0))
    assert box.lockstep_intents(0, now=10.0) == {"L": box.buffers["L"][0]}  # all it wants is there: no wait
    box.offer("L", 1, _intent(1))
    box.offer("F2", 0, _intent(0))
    got = box.lockstep_intents(1, now=10.1)
    assert got is not None and set(got) == {"L", "F2"} and got["F2"].t0 == 0.0  # F2's of step 0
    assert box.update_links(1, got) == []
    box.offer("L", 2, _intent(2))  # F2's intent of step 1 does not come
    assert box.lockstep_intents(2, now=20.0) is None  # the grace starts
    assert not box.grace_over(20.4) and box.lockstep_intents(2, now=20.4) is None
    assert box.grace_over(20.5)
    got = box.lockstep_intents(2, now=20.5)
    assert got is not None and set(got) == {"L"}
    assert box.update_links(2, got) == [("F2", False)] and box.lost == ["F2"]
    box.offer("L", 3, _intent(3))
    got = box.lockstep_intents(3, now=30.0)  # a lost link is not waited for again
    assert got is not None and set(got) == {"L"} and box.grace_until is None
    box.offer("L", 4, _intent(4))
    box.offer("F2", 3, _intent(3))
    got = box.lockstep_intents(4, now=40.0)
    assert got is not None and box.update_links(4, got) == [("F2", True)] and box.lost == []


def test_lockstep_forgets_only_the_intents_no_later_step_uses() -> None:
    box = IntentInbox(("L", "F2"), "L", lockstep=True, grace_s=0.5, timeout_s=1.0)
    for k in range(4):
        box.offer("L", k, _intent(k))
        box.offer("F2", k, _intent(k))
    box.forget_before(3)
    assert sorted(box.buffers["L"]) == [3] and sorted(box.buffers["F2"]) == [3]


def test_realtime_keeps_the_newest_intent_and_uses_it_within_the_timeout() -> None:
    box = IntentInbox(("L",), "L", lockstep=False, grace_s=0.5, timeout_s=0.3)
    box.offer("L", 5, _intent(5))
    box.offer("L", 4, _intent(4))  # older: not kept
    assert list(box.buffers["L"]) == [5]
    assert set(box.realtime_intents(0.8)) == {"L"}  # 0.3 s old
    assert box.realtime_intents(0.81) == {}
    box.offer("L", 6, _intent(6))
    assert list(box.buffers["L"]) == [6]


def _rows(m: int = 2) -> tuple[np.ndarray, np.ndarray]:
    return np.ones((m, 4)), np.ones(m, dtype=bool)


def test_a_step_is_complete_with_nav_and_a_clean_polar_and_a_dirty_copy_never_replaces_a_clean_one() -> None:
    box = SensorInbox(2, grace_s=0.2)
    polar, valid = _rows()
    box.offer_nav(0, np.array([30.0, 0.1]))
    assert not box.complete(0)
    dirty = polar.copy()
    dirty[1] = np.nan
    box.offer_polar(0, dirty, np.array([True, False]), clean=False)
    assert not box.complete(0)
    box.offer_polar(0, polar, valid, clean=True)
    assert box.complete(0)
    box.offer_polar(0, dirty, np.array([True, False]), clean=False)  # another writer's garbage
    assert box.complete(0) and box.polar[0][1].all()


def test_catching_up_and_realtime_pick_the_steps_the_node_solves() -> None:
    box = SensorInbox(2, grace_s=0.2)
    polar, valid = _rows()
    for k in (3, 5, 6):
        box.offer_nav(k, np.array([30.0, 0.0]))
        box.offer_polar(k, polar, valid, clean=k != 6)
    assert box.first_after(1) == 3 and box.first_after(5) == 6 and box.first_after(6) is None
    assert box.newest_complete_after(2) == 5 and box.newest_complete_after(5) is None


def test_a_dropout_waits_for_the_grace_then_fills_what_is_missing_with_the_prediction() -> None:
    box = SensorInbox(2, grace_s=0.2)
    polar, valid = _rows()
    box.offer_polar(4, polar, valid, clean=True)
    box.mark_due(4, now=1.0)
    box.mark_due(4, now=1.1)  # the first sensor of the step counts
    predicted = np.array([29.0, 0.05])
    assert box.dropout(4, now=1.19, predict=lambda k: predicted) is None
    assert box.dropout(4, now=1.2, predict=lambda k: None) is None  # no solve yet: nothing to predict from
    assert box.dropout(4, now=1.2, predict=lambda k: predicted) == ["nav"]
    own, rows, ok, was_predicted = box.take(4)
    assert own is predicted and was_predicted and ok.all() and rows is polar
    box.offer_nav(5, np.array([30.0, 0.0]))
    box.mark_due(5, now=2.0)
    assert box.dropout(5, now=2.2, predict=lambda k: predicted) == ["polar"]
    own, rows, ok, was_predicted = box.take(5)
    assert not was_predicted and np.isnan(rows).all() and not ok.any()


def test_forget_through_drops_every_sensor_of_solved_steps() -> None:
    box = SensorInbox(2, grace_s=0.2)
    polar, valid = _rows()
    for k in range(4):
        box.offer_nav(k, np.zeros(2))
        box.offer_polar(k, polar, valid, clean=True)
        box.mark_due(k, float(k))
    box.forget_through(2)
    assert list(box.nav) == [3] and list(box.polar) == [3] and list(box.due) == [3]


def test_messages_ahead_of_clock_are_kept_bounded_and_released_in_step_order() -> None:
    early = EarlyMessages(steps=3, per_step=2)
    ran: list[str] = []
    assert not early.keep(5, clock_k=4, retry=lambda: ran.append("now"))  # one past /clock: not early
    assert early.keep(7, clock_k=4, retry=lambda: ran.append("7a"))
    assert early.keep(6, clock_k=4, retry=lambda: ran.append("6"))
    assert early.keep(7, clock_k=4, retry=lambda: ran.append("7b"))
    assert not early.keep(7, clock_k=4, retry=lambda: ran.append("7c"))  # per step bound
    assert not early.keep(9, clock_k=4, retry=lambda: ran.append("9"))  # too far ahead
    for retry in early.release(5):
        retry()
    assert ran == ["6"]
    for retry in early.release(6):
        retry()
    assert ran == ["6", "7a", "7b"] and early.kept == {}


def test_it_listens_to_the_leader_always_and_to_the_followers_it_has_not_lost() -> None:
    others = ("leader", "F2", "F3", "F4")
    assert listening(others, "leader", None) == others  # before the first solve: everyone
    assert listening(others, "leader", ("F3",)) == ("leader", "F2", "F4")
    assert listening(others, "leader", ("leader", "F2", "F3", "F4")) == ("leader",)  # the reference stays


def test_the_inbox_listens_to_new_senders_from_now_on_and_forgets_dropped_ones() -> None:
    box = IntentInbox(("leader", "F2", "F3"), "leader", True, 1.0, 0.35)
    for s in ("leader", "F2", "F3"):
        box.offer(s, 4, _intent(4))
    box.update_links(5, {"leader": _intent(4)})  # F2 and F3 missing at step 5: links lost
    assert box.lost == ["F2", "F3"]
    assert box.listen(("leader", "F2")) == ([], ["F3"])  # F3 out of sight: not a lost link any more
    assert box.lost == ["F2"] and [s for s, _ in box.wanted(6)] == ["leader", "F2"]
    assert box.listen(("leader", "F2", "F3")) == (["F3"], [])  # back in sight: link up, nothing kept from before
    assert box.link["F3"] and box.buffers["F3"] == {}
    box.offer("F3", 6, _intent(6))
    assert box.lockstep_intents(7, 0.0) is None  # F3's of 6 is there; the leader's of 7 is awaited
