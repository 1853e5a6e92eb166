"""core.step_clock: which /clock or truth step a node believes (issue 10 item 2), no ROS."""

from __future__ import annotations

import pytest

from nmpc_formation.core.errors import MeasurementError
from nmpc_formation.core.step_clock import StepClock


def _source(clock: StepClock, steps: range, seq0: int = 1) -> int:
    """The simulator's writer: one message per step, sequence numbers 1, 2, ...; returns the next number."""
    seq = seq0
    for k in steps:
        clock.offer(k, seq)
        seq += 1
    return seq


def test_the_source_steps_on_and_a_lost_stretch_is_believed() -> None:
    c = StepClock("/clock")
    seq = _source(c, range(0, 20))
    assert (c.k, c.seq) == (19, 20)
    c.offer(27, seq + 7)  # the reader lost 7 messages: step and sequence number jump alike
    assert (c.k, c.seq, c.stats.accepted, c.stats.refused) == (27, seq + 7, 21, 0)


def test_two_forged_messages_k_and_k_plus_1_are_not_a_confirmed_jump() -> None:
    """The attack of issue 10 item 2: a second writer (its own count from 1) sends steps 1499, 1500."""
    c = StepClock("/clock")
    seq = _source(c, range(0, 80))
    for k, fseq in ((1499, 1), (1500, 2)):
        with pytest.raises(MeasurementError, match=r"publication sequence number \d+ does not continue"):
            c.offer(k, fseq)
    assert c.k == 79
    _source(c, range(80, 90), seq)  # the true source goes on undisturbed
    assert (c.k, c.stats.accepted, c.stats.refused_source) == (89, 90, 2)


def test_one_forged_step_at_the_end_is_refused() -> None:
    """The leader's attack: ONE stamp at the last step used to stop it for the rest of the run."""
    c = StepClock("/clock")
    seq = _source(c, range(0, 50))
    with pytest.raises(MeasurementError, match="another writer"):
        c.offer(1499, 1)
    c.offer(50, seq)
    assert c.k == 50


def test_a_forger_that_has_written_more_than_the_source_may_advance_only_by_its_lead() -> None:
    """What cannot be stopped, bounded: a writer with sequence number 60 after the source's 50 can claim at most
    step 49 + 10; a jump further than its lead is refused."""
    c = StepClock("/clock")
    _source(c, range(0, 50))  # step 49, seq 50
    with pytest.raises(MeasurementError, match="1450 steps ahead of step 49 in 10 message"):
        c.offer(1499, 60)
    c.offer(59, 60)  # within its lead: believed (it is the source now)
    assert (c.k, c.seq) == (59, 60)


def test_the_same_writer_with_extra_messages_cannot_jump_but_its_next_step_is_believed() -> None:
    """Forged messages written by the source's own writer (the fault harness): they use up sequence numbers,
    so the true next step (more numbers than steps) is still believed and the forged jumps never are."""
    c = StepClock("/clock")
    _source(c, range(0, 5))  # step 4, seq 5
    for k, seq in ((70, 6), (71, 7)):
        with pytest.raises(MeasurementError, match="steps ahead of step 4"):
            c.offer(k, seq)
    c.offer(5, 8)
    assert (c.k, c.stats.refused_source, c.stats.accepted) == (5, 2, 6)


@pytest.mark.parametrize(("k", "words"), [(3, "went back from step 4 to 3"), (4, "repeats step 4")])
def test_back_and_repeat_are_refused(k: int, words: str) -> None:
    c = StepClock("truth of F1")
    _source(c, range(0, 5))
    with pytest.raises(MeasurementError, match=f"truth of F1 {words}"):
        c.offer(k, 99)
    assert (c.k, c.seq, c.stats.refused_back) == (4, 5, 1)


def test_an_old_sequence_number_is_refused_even_for_the_next_step() -> None:
    c = StepClock("/clock")
    _source(c, range(0, 10))
    with pytest.raises(MeasurementError, match=r"sequence number 3 does not continue the source's \(10, step 9\)"):
        c.offer(10, 3)
    assert c.k == 9


def test_without_sequence_numbers_a_jump_needs_the_next_message() -> None:
    c = StepClock("/clock")
    for k in range(5):
        c.offer(k)
    with pytest.raises(MeasurementError, match="jumped ahead from step 4 to 40"):
        c.offer(40)
    with pytest.raises(MeasurementError, match="jumped ahead from step 4 to 90"):
        c.offer(90)  # not 41: not a continuation, a new candidate
    c.offer(91)
    assert (c.k, c.stats.refused_jump, c.stats.accepted) == (91, 2, 6)
