"""core.step_clock under a flood (issue 10 item 4): a writer that out-counts the simulator within a second.

Measured before (realtime, 1 kHz on /clock from one writer): the flood writer's next-step stamp was believed
once its count passed the simulator's, it became the source, and the leader and both followers refused the
true /clock for the rest of the run (the leader flew 65 of 200 steps, F1 51, terminal slot errors 95 m and
231 m against 4.8 m and 3.1 m fault-free).
"""

from __future__ import annotations

import pytest

from nmpc_formation.core.errors import MeasurementError
from nmpc_formation.core.step_clock import MAX_PER_STEP, StepClock


def _flood(c: StepClock, seqs: range, k_of) -> int:  # type: ignore[no-untyped-def]
    refused = 0
    for s in seqs:
        try:
            c.offer(k_of(s), s)
        except MeasurementError:
            refused += 1
    return refused


def test_a_flood_writer_that_out_counts_the_source_is_not_believed_for_the_next_step() -> None:
    c = StepClock("/clock")
    for k in range(0, 50):  # the simulator: step 49, seq 50
        c.offer(k, k + 1)
    # another writer, 100 messages per step, already 10,000 messages ahead, stamping the next step and the current
    refused = _flood(c, range(10_050, 10_250), lambda s: 50 if s % 2 else 49)
    assert refused == 200 and c.k == 49  # before: step 50 believed at once from the flood writer's first message
    with pytest.raises(MeasurementError, match="10249 messages of the writer for 1 step"):
        c.offer(50, 10_299)
    c.offer(50, 51)  # the true writer goes on
    assert (c.k, c.seq) == (50, 51)


def test_the_source_with_a_few_extra_messages_is_believed_for_the_next_step_only() -> None:
    c = StepClock("/clock")
    for k in range(0, 5):
        c.offer(k, k + 1)
    c.offer(5, 5 + MAX_PER_STEP)  # the harness: its own writer wrote MAX_PER_STEP - 1 others meanwhile
    with pytest.raises(MeasurementError, match="messages of the writer for 2 step"):
        c.offer(7, 5 + MAX_PER_STEP + 3)  # two steps in three messages: not one writer's one-per-step
    assert c.k == 5


def test_the_true_writer_comes_back_at_its_next_step_after_a_takeover() -> None:
    """A writer that took over through the window that stays (the next step, its number within MAX_PER_STEP of
    the source's): the former source's next message for a later step is believed at once."""
    c = StepClock("/clock")
    for k in range(0, 20):  # step 19, seq 20
        c.offer(k, k + 1)
    c.offer(20, 25)  # the forger: step 20 with seq 25, believed
    assert c.k == 20
    with pytest.raises(MeasurementError, match="repeats step 20"):
        c.offer(20, 21)  # the true writer's step 20
    c.offer(21, 22)  # its step 21: the former source's offset, a later step
    assert (c.k, c.seq, c.stats.recovered) == (21, 22, 1)
    with pytest.raises(MeasurementError, match="another writer"):
        c.offer(22, 60)  # the flood writer's next: its numbers ran away, refused
    c.offer(22, 23)
    assert (c.k, c.stats.recovered) == (22, 1)


def test_a_steady_forger_cannot_take_over_while_the_source_is_believed() -> None:
    """One message per step racing ahead (constant seq - k) is not a way in while the true writer is alive."""
    c = StepClock("/clock")
    for k in range(0, 10):
        c.offer(k, k + 1)
    for j in range(40):  # interleaved: the true step k and a forger claiming 100 + j with seq 3 + j
        k = 10 + j
        with pytest.raises(MeasurementError):
            c.offer(100 + j, 3 + j)
        c.offer(k, k + 1)
    assert (c.k, c.stats.recovered) == (49, 0)


def test_a_burst_of_one_forged_message_per_step_is_no_way_back_in() -> None:
    """The forger of test_faults_clock: 500 truths stamped 1..500 steps ahead, one writer, in a millisecond. Its
    offset (sequence number minus step) is constant like a writer's, but it was never the source: refused, all."""
    c = StepClock("truth of leader")
    for k in range(0, 51):  # step 50, seq 51
        c.offer(k, k + 1)
    refused = _flood(c, range(2, 502), lambda s: 50 + s - 1)  # seq 2..501 stamped 51..550
    assert (refused, c.k, c.stats.recovered) == (500, 50, 0)
    c.offer(51, 52)
    assert c.k == 51
