"""core.recording: which writers provably reach the recorder, and the messages it can prove it missed."""

from __future__ import annotations

from nmpc_formation.core.recording import SequenceGaps, WriterProof, format_missed
from nmpc_formation.interfaces.topics import observed_names

TEAM = observed_names(("F1", "F2"))


def test_the_formation_is_unproven_until_heard_on_the_current_probe() -> None:
    p = WriterProof()
    writers = {"/leader", "/simulator", "/F1/follower", "/rogue"}
    g = p.new_probe()
    assert p.unproven(writers, TEAM) == ["/F1/follower", "/leader", "/simulator"]  # a silent rogue: not waited for
    p.spoke("/leader")  # heard on the recorded /diagnostics reader: proves nothing of the probe's order
    p.heard("/simulator", g)
    p.heard("/F1/follower", g)
    assert p.unproven(writers, TEAM) == ["/leader"]
    p.heard("/leader", g)
    assert p.unproven(writers, TEAM) == []


def test_a_new_probe_starts_the_proofs_over_and_a_status_on_an_old_probe_proves_nothing() -> None:
    p = WriterProof()
    old = p.new_probe()
    p.heard("/leader", old)
    new = p.new_probe()  # a new reader was made after that status
    assert p.unproven({"/leader"}, TEAM) == ["/leader"]
    p.heard("/leader", old)  # late, on the reader that is gone
    assert p.unproven({"/leader"}, TEAM) == ["/leader"]
    p.heard("/leader", new)
    assert p.unproven({"/leader"}, TEAM) == []


def test_a_node_outside_the_formation_is_waited_for_once_it_spoke() -> None:
    p = WriterProof()
    g = p.new_probe()
    assert p.unproven({"/run_formation"}, TEAM) == []
    p.spoke("/run_formation")
    assert p.unproven({"/run_formation"}, TEAM) == ["/run_formation"]
    p.heard("/run_formation", g)
    assert p.unproven({"/run_formation"}, TEAM) == []


def test_sequence_numbers_count_the_start_and_the_gaps_of_one_writer() -> None:
    s = SequenceGaps()
    assert [s.seen("/leader/cmd_accel", q, 1) for q in (78, 79, 80, 83, 84)] == [77, 0, 0, 2, 0]
    assert [s.seen("/rosout", q, 1) for q in (40, 41, 43)] == [39, 0, 1]
    # before the first only where nothing comes before the recorder subscribes (the run's data topics)
    assert s.missed(("/leader/cmd_accel",)) == {"/leader/cmd_accel": 79, "/rosout": 1}
    assert s.missed(()) == {"/leader/cmd_accel": 2, "/rosout": 1}
    assert format_missed(s.missed(("/leader/cmd_accel",))) == "/leader/cmd_accel=79,/rosout=1"


def test_a_restarted_writer_counts_from_its_own_first_number() -> None:
    s = SequenceGaps()
    for q in (1, 2, 3):
        s.seen("/F1/cmd_accel", q, 1)
    assert s.seen("/F1/cmd_accel", 4, 1) == 0
    assert s.seen("/F1/cmd_accel", 3, 1) == 2  # a number back: a new writer, its first two lost
    assert s.seen("/F1/cmd_accel", 4, 1) == 0
    assert s.missed(("/F1/cmd_accel",)) == {"/F1/cmd_accel": 2}


def test_several_writers_interleave_and_are_not_counted() -> None:
    s = SequenceGaps()
    assert s.seen("/F1/cmd_accel", 1, 1) == 0
    assert [s.seen("/F1/cmd_accel", q, 2) for q in (2, 500, 3, 900)] == [0, 0, 0, 0]  # a rogue writer too
    assert s.seen("/F1/cmd_accel", 10, 1) == 0  # alone again: counted from here, nothing known of the spell
    assert s.seen("/F1/cmd_accel", 12, 1) == 1
    assert s.seen("/F1/cmd_accel", None, 1) == 0  # no number from the middleware: nothing to count
    assert s.missed(("/F1/cmd_accel",)) == {"/F1/cmd_accel": 1}


def test_nothing_missed_is_an_empty_report() -> None:
    s = SequenceGaps()
    for q in range(1, 401):
        s.seen("/leader/truth/odom", q, 1)
    assert s.missed(("/leader/truth/odom",)) == {} and format_missed({}) == ""
