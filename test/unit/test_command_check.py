"""The simulator's command rule (issue 10, item 3), core ``CommandInbox``: commands beyond u_max (per axis,
Eq. 17), not finite, stamped for another step than the one the simulator waits for, or a second one for a
step are refused and counted per vehicle; the fresh / held / straight hold rule is what the simulator had."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core.command_check import COMMAND_REASONS, FRESH, HELD, STRAIGHT, CommandInbox, Silence

U = 2 * 9.81


def _inbox(lockstep: bool = True) -> CommandInbox:
    return CommandInbox(("leader", "F1", "F2"), U, 0.1, 0.5, lockstep)


@pytest.mark.parametrize(("k", "cmd", "reason"), [
    (7, [1e300, 0.0], "beyond_u_max"),
    (7, [0.0, -19.63], "beyond_u_max"),
    (7, [math.nan, 0.0], "not_finite"),
    (7, [0.0, math.inf], "not_finite"),
    (8, [1.0, 1.0], "future_step"),  # one step ahead: the takeover of issue 10
    (1007, [1.0, 1.0], "future_step"),
    (6, [1.0, 1.0], "past_step"),
])
def test_impossible_or_misstamped_commands_are_refused_and_counted(k: int, cmd: list[float], reason: str) -> None:
    box = _inbox()
    assert box.offer("F1", k, np.array(cmd), 7) == reason
    assert box.refused == {"leader": {}, "F1": {reason: 1}, "F2": {}}
    assert box.refused_total == 1 and not box.has("F1", k)
    assert reason in COMMAND_REASONS
    line = box.describe("F1", k, np.array(cmd), 7, reason)
    assert line.startswith(f"cmd_accel of F1 for step {k}") and "\n" not in line


def test_u_max_is_per_axis_as_in_eq_17() -> None:
    """abs(a_T), abs(a_N) <= u_max each: (u_max, u_max) is a command the solver's projection can give."""
    box = _inbox()
    assert box.offer("F1", 7, np.array([U, -U]), 7) == ""
    assert box.has("F1", 7)
    cmd, src = box.take("F1", 7)
    assert src == FRESH and cmd.tolist() == [U, -U]


def test_the_first_command_of_a_step_is_kept_and_a_second_is_refused() -> None:
    box = _inbox()
    assert box.offer("F1", 7, np.array([1.0, 2.0]), 7) == ""
    assert box.offer("F1", 7, np.array([-19.0, 19.0]), 7) == "second_for_step"
    assert box.take("F1", 7)[0].tolist() == [1.0, 2.0]
    assert box.refused["F1"] == {"second_for_step": 1}


def test_a_burst_stamped_for_future_steps_is_never_applied() -> None:
    box = _inbox()
    for k in range(11, 31):
        box.offer("F1", k, np.array([19.0, 19.0]), 10)
    assert box.refused["F1"] == {"future_step": 20}
    assert box.offer("F1", 10, np.array([1.0, 0.0]), 10) == ""
    assert box.take("F1", 10) [1] == FRESH
    cmd, src = box.take("F1", 11)  # step 11 comes: no fresh command of it, the true last one is held
    assert src == HELD and cmd.tolist() == [1.0, 0.0]


def test_hold_rule_fresh_then_held_for_hold_s_then_straight() -> None:
    box = _inbox()
    box.offer("F2", 0, np.array([3.0, -4.0]), 0)
    sources = []
    for k in range(8):
        cmd, src = box.take("F2", k)
        sources.append(src)
        assert cmd.tolist() == ([3.0, -4.0] if src != STRAIGHT else [0.0, 0.0])
    assert sources == [FRESH, HELD, HELD, HELD, HELD, HELD, STRAIGHT, STRAIGHT]  # 0.5 s = 5 steps held
    assert box.take("leader", 0) == (pytest.approx(np.zeros(2)), STRAIGHT)  # never commanded


def test_realtime_takes_the_newest_and_refuses_only_what_is_older_than_the_last_applied() -> None:
    box = _inbox(lockstep=False)
    assert box.offer("F1", 4, np.array([1.0, 0.0]), 5) == ""  # late but newer than anything applied
    assert box.offer("F1", 5, np.array([2.0, 0.0]), 5) == ""
    assert box.offer("F1", 6, np.array([3.0, 0.0]), 5) == "future_step"
    cmd, src = box.take("F1", 5)
    assert src == FRESH and cmd.tolist() == [2.0, 0.0]
    assert box.offer("F1", 5, np.array([9.0, 0.0]), 6) == "past_step"  # step 5 was applied
    assert box.offer("F1", 4, np.array([9.0, 0.0]), 6) == "past_step"
    assert box.refused["F1"] == {"future_step": 1, "past_step": 2}


def test_malformed_messages_are_counted_with_the_rest() -> None:
    box = _inbox()
    box.refuse("leader", "malformed")
    box.offer("leader", 0, np.array([50.0, 0.0]), 0)
    assert box.refused["leader"] == {"malformed": 1, "beyond_u_max": 1} and box.refused_total == 2


def test_a_bad_u_max_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match=r"u_max = nan: must be finite and > 0"):
        CommandInbox(("leader",), math.nan, 0.1, 0.5, True)


def test_lockstep_waits_for_every_vehicle_until_a_timeout_silences_the_missing_ones() -> None:
    box, quiet = _inbox(), Silence()
    for n in ("leader", "F1"):
        assert box.offer(n, 3, np.array([1.0, 0.0]), 3) == ""
    assert not quiet.lockstep_ready(box, 3)
    assert quiet.timed_out(box, 3) == ["F2"]  # command_timeout_s over: F2 is not waited for
    assert quiet.lockstep_ready(box, 3)
    for n in ("leader", "F1"):
        box.take(n, 3)
    assert quiet.timed_out(box, 4) == ["leader", "F1"]  # F2 was silent already: not reported again
    assert quiet.heard("leader")  # its command came: waited for again
    assert quiet.heard("F2") and not quiet.heard("F2")
    assert quiet.vehicles == {"F1"}


def test_lockstep_waits_briefly_for_a_silent_vehicle_that_is_alive_and_not_for_a_dead_one() -> None:
    """A follower one step behind (its sensors of a step lost in a flood) answers every step late: each answer is
    refused as past_step. Before, once silent it was never waited for again, the simulator raced ahead on the
    leader's commands and the follower never came back (issue 10, lockstep 1 kHz flood). Now a sign of life
    buys it wait_s per step, enough for its answer of the step to be accepted; a dead one costs nothing."""
    box, quiet = _inbox(), Silence(wait_s=0.5, alive_s=5.0)
    box.offer("leader", 3, np.array([1.0, 0.0]), 3)
    box.offer("F1", 3, np.array([1.0, 0.0]), 3)
    quiet.timed_out(box, 3)
    assert quiet.vehicles == {"F2"}
    assert quiet.lockstep_ready(box, 3, now=100.0, step_wall=99.9)  # F2 never showed life: not waited for
    assert box.offer("F2", 2, np.array([1.0, 0.0]), 3) == "past_step"  # late, but alive
    quiet.sign_of_life("F2", 100.0)
    assert not quiet.lockstep_ready(box, 3, now=100.1, step_wall=99.9)  # waited for: 0.2 s of its 0.5 s
    assert quiet.lockstep_ready(box, 3, now=100.4, step_wall=99.9)  # its wait of this step is over
    assert not quiet.lockstep_ready(box, 3, now=100.6, step_wall=100.5)  # the next step: waited for again
    assert quiet.lockstep_ready(box, 3, now=105.2, step_wall=105.1)  # no sign for 5.2 s > alive_s: dead
    # busy (reading a flood's backlog) it sends nothing for seconds, but its writer is still matched: waited for
    assert not quiet.lockstep_ready(box, 3, now=105.2, step_wall=105.1, connected=("F2",))
    assert quiet.lockstep_ready(box, 3, now=105.7, step_wall=105.1, connected=("F2",))  # for wait_s per step
    assert box.offer("F2", 3, np.array([1.0, 0.0]), 3) == ""  # its answer of the step in time: back
    assert quiet.heard("F2") and quiet.vehicles == set()
    with pytest.raises(ValueError, match=r"finite and >= 0 s"):
        Silence(wait_s=-1.0)


def test_realtime_a_vehicle_flown_straight_is_silent_until_it_is_fresh_again() -> None:
    quiet = Silence()
    assert quiet.applied("F1", HELD) == ""
    assert quiet.applied("F1", STRAIGHT) == "straight" and quiet.vehicles == {"F1"}
    assert quiet.applied("F1", STRAIGHT) == ""  # said once
    assert quiet.applied("F1", FRESH) == "back" and quiet.vehicles == set()
    assert quiet.applied("F1", FRESH) == ""


def test_a_second_writer_is_refused_unless_it_continues_the_vehicle_nodes_numbers() -> None:
    """Issue 25 (``cmd_rogue``): a rogue's plausible command of the current step came first and was flown, the
    true one refused as second_for_step. Now, with another writer matched, only the node's line of numbers counts."""
    box = CommandInbox(["F1"], U, 0.1, 0.5, lockstep=False)
    for k in range(5):  # the node alone on the topic: its commands 1..5 fix the line
        assert box.offer("F1", k, np.array([1.0, 0.0]), k, seq=k + 1, sole=True) == ""
    # a rogue appears (not sole): its own numbering starts at 1, a plausible command for the current step
    assert box.offer("F1", 5, np.array([0.0, 19.0]), 5, seq=1, sole=False) == "not_the_source"
    assert box.offer("F1", 5, np.array([0.0, 19.0]), 5, seq=2, sole=False) == "not_the_source"
    assert box.offer("F1", 5, np.array([1.0, 0.0]), 5, seq=6, sole=False) == ""  # the node's next: flown
    assert box.take("F1", 5)[0].tolist() == [1.0, 0.0]
    # a rogue that has written more than there were steps is no vehicle's node, whatever the topic's writers
    assert box.offer("F1", 6, np.array([0.0, 19.0]), 6, seq=100, sole=False) == "beyond_count"
    assert box.offer("F1", 6, np.array([0.0, 19.0]), 6, seq=100, sole=True) == "beyond_count"
    assert box.refused["F1"] == {"not_the_source": 2, "beyond_count": 2}


def test_a_refused_command_of_the_node_keeps_its_line_and_a_new_node_alone_rebinds_it() -> None:
    box = CommandInbox(["F1"], U, 0.1, 0.5, lockstep=True)
    assert box.offer("F1", 0, np.array([1.0, 0.0]), 0, seq=1, sole=False) == ""  # not bound yet: the first accepted
    assert box.offer("F1", 1, np.array([1.0, 0.0]), 2, seq=2, sole=False) == "past_step"  # late, but the node's
    assert box.offer("F1", 2, np.array([1.0, 0.0]), 2, seq=3, sole=False) == ""  # its line went on
    assert box.offer("F1", 3, np.array([1.0, 0.0]), 3, seq=1, sole=True) == ""  # restarted, alone: numbers from 1
    assert box.offer("F1", 4, np.array([1.0, 0.0]), 4, seq=2, sole=False) == ""
    assert box.offer("F1", 4, np.array([0.0, 5.0]), 4, seq=3, sole=False) == "second_for_step"  # continues: the node's


def test_another_writers_impossible_command_numbered_as_the_nodes_next_does_not_take_its_line() -> None:
    box = CommandInbox(["F1"], U, 0.1, 0.5, lockstep=True)
    assert box.offer("F1", 0, np.array([1.0, 0.0]), 0, seq=1, sole=True) == ""
    assert box.offer("F1", 1, np.array([1e300, 0.0]), 1, seq=2, sole=False) == "beyond_u_max"  # a rogue's, numbered 2
    assert box.offer("F1", 1, np.array([1.0, 0.0]), 1, seq=2, sole=False) == ""  # the node's own 2 is still flown


def test_a_line_quiet_for_the_hold_is_given_up_for_a_restarted_node() -> None:
    """SIGKILL and restart: the dead writer stays matched until its DDS lease ends, the new one counts from 1."""
    box = CommandInbox(["F1"], U, 0.1, 0.5, lockstep=False)  # hold 0.5 s: 5 steps
    for k in range(10):
        assert box.offer("F1", k, np.array([1.0, 0.0]), k, seq=k + 1, sole=True) == ""
    assert box.offer("F1", 12, np.array([1.0, 0.0]), 12, seq=1, sole=False) == "not_the_source"  # 2 steps quiet
    assert box.offer("F1", 15, np.array([1.0, 0.0]), 15, seq=2, sole=False) == ""  # 5 steps: the new line
    assert box.offer("F1", 16, np.array([1.0, 0.0]), 16, seq=3, sole=False) == ""


def test_without_sequence_numbers_the_writer_rule_is_off() -> None:
    box = CommandInbox(["F1"], U, 0.1, 0.5, lockstep=True)
    assert box.offer("F1", 0, np.array([1.0, 0.0]), 0, seq=None, sole=False) == ""
    assert box.writers["F1"].last_seq is None
