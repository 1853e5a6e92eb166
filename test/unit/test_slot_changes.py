"""Formation changes in flight (core.slot_changes, issue 14 item 4): which slots step k flies, what is refused, that
no radio leaves the scenario's missions in force, and a V of 8 that changes to an echelon in flight without
breaking R_c (in-process, the oracle of the ROS test)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.dynamics import slot_position
from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.scenario import Scenario, load_scenario, parse_scenario, read_yaml, truncate_document
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.slot_changes import (
    SlotRequestError,
    SlotSchedule,
    in_process_schedule,
    mission_slots,
    relay_step,
    step_at_or_after,
    validate_slots,
)
from support.paths import PAPER, SCENARIOS

V_TO_ECHELON = SCENARIOS / "v_to_echelon.yaml"


def _paper() -> Scenario:
    return load_scenario(PAPER)


def _req(slots: dict[str, tuple[float, float]]) -> tuple[list[str], list[float], list[float]]:
    return list(slots), [v[0] for v in slots.values()], [v[1] for v in slots.values()]


A = {"F1": (100.0, -0.5), "F2": (100.0, 0.5)}


def test_a_request_replaces_the_mission_in_force_from_its_step_and_a_later_mission_replaces_it() -> None:
    sc = _paper()  # missions I 0-40 s, II 40-100 s, III 100-150 s, dt 0.1 s
    assert [(m.start, m.end) for m in sc.missions] == [(0.0, 40.0), (40.0, 100.0), (100.0, 150.0)]
    s = SlotSchedule(sc)
    s.add(300, A)  # from t = 30 s
    assert s.slots_at(299) == sc.missions[0].slots
    assert s.slots_at(300) == A and s.slots_at(399) == A
    assert s.slots_at(400) == sc.missions[1].slots  # mission II starts later than the request: it wins
    s.add(700, {"F1": (120.0, -1.0), "F2": (120.0, 1.0)})
    assert s.slot(699, "F1") == sc.missions[1].slots["F1"]
    assert s.slot(700, "F1") == (120.0, -1.0) and s.slot(999, "F2") == (120.0, 1.0)
    assert s.slots_at(1000) == sc.missions[2].slots
    s.add(1000, A)  # the same time as mission III's start: the request wins
    assert s.slots_at(1000) == A and s.slots_at(1499) == A


def test_forget_before_keeps_the_request_in_force_and_those_to_come() -> None:
    s = SlotSchedule(_paper())
    for k in (10, 20, 30):
        s.add(k, A)
    s.forget_before(25)
    assert sorted(s.requests) == [20, 30]
    assert s.request_at(25) == 20 and s.request_at(9) is None


def test_no_request_means_the_scenario_missions_at_every_step() -> None:
    sc = _paper()
    s = SlotSchedule(sc)
    for k in range(0, sc.steps, 7):
        assert s.slots_at(k) == sc.mission_at(k * sc.controller.dt).slots


def test_relay_step_and_the_step_of_a_requested_time() -> None:
    assert step_at_or_after(3.0, 0.1) == 30 and step_at_or_after(3.0000001, 0.1) == 30
    assert step_at_or_after(3.01, 0.1) == 31 and step_at_or_after(0.0, 0.1) == 0 and step_at_or_after(-5, 0.1) == 0
    assert relay_step(30, -1) == 30 and relay_step(30, 28) == 30 and relay_step(30, 29) == 31
    assert relay_step(0, 100) == 102  # "now": two steps after the last one the leader flew


def test_a_valid_request_comes_back_in_scenario_order() -> None:
    sc = _paper()
    assert list(validate_slots(sc, ["F2", "F1"], [100.0, 100.0], [0.5, -0.5])) == ["F1", "F2"]


@pytest.mark.parametrize(("names", "rho", "theta", "reason", "words"), [
    (["F1"], [100.0], [0.5], "names", "missing: ['F2']"),
    (["F1", "F3"], [100.0, 100.0], [0.5, -0.5], "names", "1 of the names are not followers of the scenario"),
    (["F1", "F1"], [100.0, 100.0], [0.5, -0.5], "names", "given twice: ['F1']"),
    (["F1", "F2"], [100.0], [0.5, -0.5], "shape", "2 names, 1 ranges, 2 angles"),
    (["F1", "F2"], [math.nan, 100.0], [0.5, -0.5], "not_finite", "slot of F1"),
    (["F1", "F2"], [100.0, 100.0], [math.inf, -0.5], "not_finite", "slot of F1"),
    (["F1", "F2"], [100.0, 0.0], [0.5, -0.5], "rho_out_of_range", "slot of F2: rho_d = 0 m"),
    (["F1", "F2"], [100.0, 2e4], [0.5, -0.5], "rho_out_of_range", "must be in (0, 10000] m"),
    (["F1", "F2"], [100.0, 100.0], [0.5, -4.0], "theta_out_of_range", "slot of F2: theta_d = -4 rad"),
    (["F1", "F2"], [100.0, 110.0], [0.1, 0.1], "too_close", "10.0 m apart: must be at least R_c = 30 m"),
    (["F1", "F2"], [20.0, 100.0], [0.1, -0.5], "too_close", "20.0 m apart"),  # F1's slot 20 m from the leader
])
def test_a_bad_request_is_refused_with_its_reason(names: list[str], rho: list[float], theta: list[float],
                                                  reason: str, words: str) -> None:
    with pytest.raises(SlotRequestError) as err:
        validate_slots(_paper(), names, rho, theta)
    assert err.value.reason == reason
    assert words in str(err.value)


class _Counted(list):  # type: ignore[type-arg]
    """A request's names that count how many of them are read, and stop a check that reads too many."""

    def __init__(self, items: list[str], budget: int) -> None:
        super().__init__(items)
        self.reads = 0
        self.budget = budget

    def _read(self, n: int) -> None:
        self.reads += n
        if self.reads > self.budget:
            raise AssertionError(f"{self.reads} names read: more than {self.budget}")

    def __iter__(self):  # type: ignore[no-untyped-def]
        for x in super().__iter__():
            self._read(1)
            yield x

    def __getitem__(self, i):  # type: ignore[no-untyped-def]
        self._read(1)
        return super().__getitem__(i)

    def count(self, x):  # type: ignore[no-untyped-def]
        self._read(len(self))
        return super().count(x)


def test_a_request_of_100000_names_is_refused_before_any_name_is_read() -> None:
    """Issue 25: 100,000 names (2.4 MB) cost 72 s of CPU in the duplicate count (quadratic), before any size check:
    the leader never commanded again. Now the entries are counted first: refused without reading one name."""
    n = 100_000
    names = _Counted([f"X{i:07d}" for i in range(n)], budget=10 * n)  # a linear check may read each a few times
    with pytest.raises(SlotRequestError) as err:
        validate_slots(_paper(), names, [100.0] * n, [0.1] * n)
    assert err.value.reason == "too_large"
    assert names.reads == 0
    assert str(err.value) == "slot request of 100000 entries: at most 2, one per follower of the scenario"


def test_the_names_check_is_linear_and_its_message_bounded_without_the_request() -> None:
    """Within the entry bound (a scenario of 64 followers), names read a few times each at most, and the refusal
    is one line of bounded length that repeats none of the request's names."""
    sc = load_scenario(SCENARIOS / "thirty_two_followers.yaml")
    followers = [f.name for f in sc.followers]
    bogus = "Z" * 60
    for names in ([*followers[:-1], bogus], [*followers[:-1], followers[0]], followers[:-1] + ["F" + "9" * 50]):
        counted = _Counted(list(names), budget=4 * len(names))
        with pytest.raises(SlotRequestError) as err:
            validate_slots(sc, counted, [100.0] * len(names), [0.1] * len(names))
        text = str(err.value)
        assert err.value.reason == "names" and "\n" not in text and len(text) <= 400, text
        assert bogus not in text and "F" + "9" * 50 not in text
    assert "and 24 more" in text  # 32 followers: the first MESSAGE_NAMES (8) named


def test_a_serialized_request_is_bounded_before_it_is_decoded() -> None:
    from nmpc_formation.core.slot_changes import check_size, max_request_bytes

    sc = _paper()
    with pytest.raises(SlotRequestError) as err:
        check_size(sc, 2_400_000)
    assert err.value.reason == "too_large"
    assert str(err.value) == f"slot request of 2400000 bytes: at most {max_request_bytes(2)} bytes for 2 followers"
    check_size(sc, max_request_bytes(2))
    pytest.importorskip("rclpy")
    from rclpy.serialization import serialize_message

    from nmpc_formation.ros import convert

    widest = {f"F{i:02d}" + "y" * 60: (100.0, 0.1) for i in range(64)}  # 64 names of 63 characters
    size = len(serialize_message(convert.slots_to_msg("L" * 63, 10**18, widest)))
    assert size <= max_request_bytes(64), size  # the widest request the loader allows fits


@pytest.mark.parametrize(("times", "ok"), [((1.0, 1.1), False), ((1.0, 10.9), False), ((1.0, 11.0), True),
                                          ((20.0, 5.0), False)])
def test_formation_changes_are_rate_limited(times: tuple[float, float], ok: bool) -> None:
    """Issue 25: valid side swaps every 0.1 s were all relayed. Now at least 10 s (MIN_CHANGE_INTERVAL_S) of
    simulated time between the effective steps of accepted changes, and never one before the last."""
    sc = _paper()
    swap = {"F1": A["F2"], "F2": A["F1"]}
    reqs = [(times[0], A), (times[1], swap)]
    if ok:
        assert in_process_schedule(sc, reqs).requests == {round(times[0] * 10): A, round(times[1] * 10): swap}
        return
    with pytest.raises(SlotRequestError) as err:
        in_process_schedule(sc, reqs)
    assert err.value.reason == "too_soon"
    assert str(err.value).startswith(f"slot request effective at t = {times[1]:.1f} s: formation changes at least "
                                     "10 s apart, the last one at t = ")


def test_the_change_rate_counts_only_what_it_accepted() -> None:
    from nmpc_formation.core.slot_changes import ChangeRate

    rate = ChangeRate(0.1, 2.0)
    assert rate.min_steps == 20
    rate.check(5)
    rate.accept(5)
    for k in (5, 24, 0):
        with pytest.raises(SlotRequestError):
            rate.check(k)
    rate.check(25)
    assert ChangeRate(0.1, 0.0).min_steps == 0


def test_a_follower_flies_a_relay_only_once_the_leader_announced_it() -> None:
    """Issue 25: a rogue writing <leader>/slots directly was believed. Now a relay waits for the leader's status
    announcing its step and digest; unannounced after PATIENCE_STEPS it is dropped."""
    from nmpc_formation.core.slot_changes import PATIENCE_STEPS, RelayCheck, announcement, relay_digest

    check = RelayCheck()
    swap = {"F1": A["F2"], "F2": A["F1"]}
    assert check.status(announcement([(20, relay_digest(20, A))])) == []
    assert check.relay(20, A) is True  # announced first, relay second
    assert check.relay(120, swap) is False  # relay first: pending
    assert check.status(announcement([(20, relay_digest(20, A)), (120, relay_digest(120, swap))])) == [(120, swap)]
    assert check.relay(300, swap) is False  # a rogue's: never announced
    assert check.relay(301, A) is False
    assert check.status(announcement([(300, relay_digest(300, A))])) == []  # another digest: not that relay
    assert check.expire(300 + PATIENCE_STEPS - 1) == 0
    assert check.expire(300 + PATIENCE_STEPS) == 1 and check.expire(301 + PATIENCE_STEPS) == 1
    assert check.pending == {}
    for k in range(1000, 1010):  # a flood of unannounced relays: the oldest pushed out, and counted
        check.relay(k, A)
    assert len(check.pending) == 8 and check.expire(0) == 2
    check.relay(1009, {"F1": A["F2"], "F2": A["F1"]})  # another for a step already pending: the first dropped
    assert len(check.pending) == 8 and check.expire(0) == 1
    assert check.status("x" * 1000) == [] and check.status("20:zz") == [] and check.statuses_refused == 2
    assert relay_digest(20, A) != relay_digest(21, A) and relay_digest(20, A) == relay_digest(20, dict(A))
    assert announcement((k, "0" * 8) for k in range(20)) == " ".join(f"{k}:00000000" for k in range(12, 20))


def test_mission_slots_by_name_and_an_unknown_mission() -> None:
    sc = load_scenario(V_TO_ECHELON)
    assert mission_slots(sc, "M2 echelon right")["F1"] == pytest.approx((350.0, math.radians(-45.0)))
    with pytest.raises(SlotRequestError, match="must be one of the scenario's missions"):
        mission_slots(sc, "echelon")


def test_without_radio_the_request_is_not_relayed_and_the_missions_stay_in_force() -> None:
    data = read_yaml(PAPER)
    data["communication"] = {"failure_at_s": 20.0}
    sc = parse_scenario(data)
    early, late = in_process_schedule(sc, [(10.0, A)]), in_process_schedule(sc, [(30.0, A)])
    assert early.requests == {100: A} and late.requests == {}
    assert in_process_schedule(sc, [(10.0, A)], on_air=False).requests == {}
    with pytest.raises(SlotRequestError):  # refused even when it would not be relayed
        in_process_schedule(sc, [(10.0, {"F1": A["F1"]})], on_air=False)
    with pytest.raises(SlotRequestError, match="the flight ends at 150 s") as err:
        in_process_schedule(sc, [(150.0, A)])
    assert err.value.reason == "after_the_end"
    assert in_process_schedule(sc, [(0.0, A)], on_air=True).requests == {1: A}  # before the flight: from step 1


def _v_of_eight(duration: float) -> tuple[Scenario, dict[str, tuple[float, float]]]:
    """v_to_echelon's V alone for ``duration`` s behind a leader flying straight, and its echelon (the template's
    least-squares assignment). (Behind the scenario's leader, which turns steadily at 1 m/s^2 after 10 s, the
    far echelon slots, 350-560 m out, need more than the followers' speed range: 23-37 m off after 90 s.)"""
    data = read_yaml(V_TO_ECHELON)
    data["leader"]["acceleration"] = {"tangential": {"type": "constant", "value": 0.0},
                                      "normal": {"type": "constant", "value": 0.0}}
    echelon = mission_slots(parse_scenario(data), "M2 echelon right")
    truncate_document(data, 60.0)  # the V only: the echelon comes from the ground station, not the scenario
    data["duration_s"] = duration
    data["missions"][-1]["end_s"] = duration
    return parse_scenario(data), echelon


def test_a_v_of_eight_changes_to_an_echelon_in_flight_without_breaking_r_c(margins) -> None:
    """The V of 8 (70 m spacing) formed by 25 s, the ground station's echelon right (out to 560 m) from 25 s.

    Measured (auto): closest pair 51.7 m (R_c 30 m) at about 30 s, while the V's left arm crosses over; V slot
    errors at 25 s at most 11.3 m; echelon slot errors at 150 s: 0.0-0.5 m for six followers, 2.2 m for F7 and
    4.4 m for F3 (420 m out, still swinging slowly about its slot: 9.5, 27, 4.6, 11, 2.8 m at 80-140 s)."""
    sc, echelon = _v_of_eight(150.0)
    assert len(sc.missions) == 1 and sc.missions[0].name == "M1 V"
    series = run_scenario(sc, "auto", slot_requests=[(25.0, echelon)])
    rc = sc.controller.collision_radius

    def errors(k: int, slots: dict[str, tuple[float, float]]) -> list[float]:
        return [float(np.hypot(*(series.states[k, i, :2] - slot_position(series.states[k, 0], *slots[f]))))
                for i, f in enumerate(series.names[1:], start=1)]

    sep = float(min_pair_distance(series.states).min())
    v_err, e_err = errors(250, sc.missions[0].slots), errors(sc.steps, echelon)
    print(f"min separation {sep:.1f} m (R_c {rc:g} m); V slot errors at 25 s max {max(v_err):.2f} m; "
          f"echelon slot errors at 150 s: " + ", ".join(f"{e:.2f}" for e in e_err))
    margins.above("min pair distance", sep, rc)
    margins.below("V slot error at 25 s", max(v_err), 20.0)  # the V was flown up to the change
    margins.above("distance to the echelon at 25 s", min(errors(250, echelon)), 60.0)  # another formation
    margins.below("worst echelon slot error at 150 s", max(e_err), 10.0)  # measured 4.4 m
    margins.below("median echelon slot error at 150 s", float(np.median(e_err)), 1.0)  # measured 0.03 m


def test_a_follower_that_does_not_listen_flies_the_scenario_missions() -> None:
    sc, echelon = _v_of_eight(3.0)
    plain = run_scenario(sc, "nmpcf-m")
    asked = run_scenario(sc, "nmpcf-m", slot_requests=[(1.0, echelon)])
    heard = run_scenario(sc, "auto", slot_requests=[(1.0, echelon)])
    base = run_scenario(sc, "auto")
    assert np.array_equal(plain.states, asked.states)
    assert np.array_equal(heard.states[:11], base.states[:11])  # the request applies from step 10 (t = 1 s)
    assert np.abs(heard.commands[10] - base.commands[10]).max() > 0.1


def test_the_slot_message_round_trips_and_another_frame_is_refused() -> None:
    pytest.importorskip("rclpy")
    from nmpc_formation.core.errors import MeasurementError
    from nmpc_formation.ros import convert

    msg = convert.slots_to_msg("leader", 2_000_000_000, {"F1": (100.0, -0.5), "F2": (140.0, 0.5)})
    assert msg.header.frame_id == "leader/base_link" and list(msg.name) == ["F1", "F2"]
    assert convert.slots_from_msg(msg, "leader") == (2_000_000_000, ["F1", "F2"], [100.0, 140.0], [-0.5, 0.5])
    assert convert.step_of(msg.header.stamp, 0.1) == 20
    with pytest.raises(MeasurementError, match="slots header.frame_id = 'leader/base_link': must be 'L/base_link'"):
        convert.slots_from_msg(msg, "L")


@pytest.mark.parametrize(("argv", "words"), [
    (["--mission", "echelon"], "mission 'echelon': must be one of the scenario's missions ['M1 V', 'M2 echelon"),
    (["--slots", "F1=100"], "--slots 'F1=100': must be NAME=RHO_M,THETA_DEG (F1=140,-45)"),
    ([], "give either --mission NAME or --slots NAME=RHO_M,THETA_DEG ..."),
    (["--mission", "M1 V", "--at", "-1"], "--at -1.0: must be a time >= 0 s"),
    (["--mission", "M1 V", "--domain-id", "500"], "--domain-id 500: must be in 0..232"),
    (["--mission", "M1 V", "--at", "1766000000"], "slot request for t = 1766000000.000 s: the flight ends at 150 s"),
    (["--slots", *(f"F{i}=70,-45" for i in range(1, 9))], "0.0 m apart: must be at least R_c = 30 m"),
])
def test_formation_slots_bad_input_is_one_line_and_exit_2(argv: list[str], words: str,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    from nmpc_formation.cli import slots as cli

    code: object
    try:
        code = cli.main(["--scenario", str(V_TO_ECHELON), *argv])
    except SystemExit as exc:  # argparse's errors (ap.error) exit, the others return
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("formation-slots: ") and words in err, err


def test_formation_sim_slot_change_flies_the_named_mission_from_t(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """The paper's F1 and F2 asked for mission III's slots (sides swapped) at 20 s: mission I ends 99 m off its
    slots (III's slot of F1 is mission I's of F2, 99 m away), and the swap keeps R_c (measured 36.5 m)."""
    from nmpc_formation.cli import sim

    out = tmp_path / "a.json"
    assert sim.main(["--scenario", str(PAPER), "--mode", "auto", "--slot-change", "20:III", "--quiet",
                     "--json", str(out)]) == 0
    first = json.loads(out.read_text())["missions"][0]
    assert first["name"] == "I" and first["followers"]["F1"]["terminal_slot_error_m"] > 90.0
    assert first["team_min_distance_m"] >= 30.0
    assert sim.main(["--scenario", str(PAPER), "--slot-change", "20:IV", "--quiet"]) == 2
    assert "formation-sim: mission 'IV': must be one of the scenario's missions ['I', 'II', 'III']" in \
        capsys.readouterr().err


def test_a_request_the_leader_could_relay_only_after_the_end_is_refused() -> None:
    """A request for step 1490 that comes after the leader flew step 1488: the relay would be from step 1500, the
    flight's end (seen under the 1 kHz flood of issue 25: one relayed for step 150 of a 150-step flight)."""
    from nmpc_formation.core.slot_changes import effective_step

    sc = _paper()
    assert effective_step(sc, 149.0, 1487) == 1490 and effective_step(sc, 0.0, 1497) == 1499
    with pytest.raises(SlotRequestError) as err:
        effective_step(sc, 149.0, 1498)
    assert err.value.reason == "after_the_end"
    assert str(err.value) == "slot request: the leader could relay it from step 1500 only, after the flight's end " \
        "(150 s)"


def test_the_announcement_is_read_from_the_leader_status_bytes() -> None:
    """The follower reads the leader's ``slot_relays_announced`` from the serialized /diagnostics array itself (a
    SIGINT inside rclpy's deserializer, at shutdown, was a TypeError traceback in a follower log)."""
    pytest.importorskip("rclpy")
    from rclpy.serialization import serialize_message

    from nmpc_formation.ros.common import OK, diagnostic, status
    from nmpc_formation.ros.follower_slots import announcement_of

    leader = {"step": 7, "intents_sent": 8, "slot_relays_announced": "20:abcdef01"}
    msg = diagnostic(7, 0.1, [status("/F1/follower", "F1", OK, "nmpcf", {"slot_relays_announced": "9:00000000"}),
                              status("/leader", "leader", OK, "intent on air", leader)])
    data = serialize_message(msg)
    assert announcement_of(data, "/leader") == "20:abcdef01"
    assert announcement_of(data, "/team2/leader") is None
    assert all(announcement_of(data[:n], "/leader") is None for n in range(0, len(data) - 12, 7))
    assert announcement_of(b"\x00\x01\x00\x00" + b"\xff" * 64, "/leader") is None


def test_a_slot_message_of_another_frame_or_no_joint_state_is_refused_without_repeating_it() -> None:
    pytest.importorskip("rclpy")
    from rclpy.serialization import serialize_message

    from nmpc_formation.core.errors import MeasurementError
    from nmpc_formation.ros import convert

    msg = convert.slots_to_msg("leader", 0, A)
    msg.header.frame_id = "Q" * 300
    with pytest.raises(MeasurementError) as err:
        convert.slots_from_cdr(serialize_message(msg), "leader")
    assert str(err.value) == "slot message header.frame_id of 300 characters: must be 'leader/base_link'"
    with pytest.raises(MeasurementError, match="slot message of 3 bytes: not a sensor_msgs/JointState"):
        convert.slots_from_cdr(b"abc", "leader")
    good = convert.slots_from_cdr(serialize_message(convert.slots_to_msg("leader", 0, A)), "leader")
    assert list(good.name) == ["F1", "F2"]
