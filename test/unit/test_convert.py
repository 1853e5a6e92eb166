"""Message <-> array conversions: exact round trips, and every malformed input refused with its field."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

pytest.importorskip("rclpy")

from nmpc_formation.core.errors import MeasurementError  # noqa: E402
from nmpc_formation.core.follower import align_intent  # noqa: E402
from nmpc_formation.core.world import canonical_states  # noqa: E402
from nmpc_formation.interfaces import topics
from nmpc_formation.ros import convert  # noqa: E402

DT = 0.1
OTHERS = ("leader", "F2")


def test_stamps_carry_the_step_exactly() -> None:
    for k in (0, 1, 7, 1499, 10**6):
        stamp = convert.stamp_of(k, DT)
        assert convert.step_of(stamp, DT) == k
        assert k * DT == pytest.approx(convert.time_ns(stamp) * 1e-9, abs=1e-9)


def test_stamp_off_the_grid_is_refused() -> None:
    stamp = convert.stamp_of(3, DT)
    stamp.nanosec += 5_000_000
    with pytest.raises(MeasurementError, match="not a multiple of dt"):
        convert.step_of(stamp, DT)


def test_truth_round_trip_equals_canonical_states() -> None:
    states = np.array([[120.0, 0.0, 30.0, 7.3], [50.0, -200.0, 29.5, -4.0], [1.5, 2.5, 31.0, math.pi]])
    canon = canonical_states(states)
    for i, name in enumerate(("leader", "F1", "F2")):
        k, back = convert.truth_from_msg(convert.truth_to_msg(name, 12, DT, states[i]), name, DT)
        assert k == 12
        assert np.array_equal(back, canon[i])  # bit for bit: the in-process sensors see the same floats
    assert -math.pi < canon[0, 3] <= math.pi


def test_truth_with_another_frame_is_refused() -> None:
    msg = convert.truth_to_msg("F1", 0, DT, np.array([0.0, 0.0, 30.0, 0.0]))
    with pytest.raises(MeasurementError, match="child_frame_id"):
        convert.truth_from_msg(msg, "F2", DT)
    msg.header.frame_id = "map"
    with pytest.raises(MeasurementError, match="header.frame_id"):
        convert.truth_from_msg(msg, "F1", DT)


def test_nav_keeps_the_truth_quaternion() -> None:
    truth = convert.truth_to_msg("F1", 4, DT, np.array([1.0, 2.0, 30.0, 2.5]))
    o = truth.pose.pose.orientation
    nav = convert.nav_to_msg("F1", 4, DT, 30.0, (o.x, o.y, o.z, o.w))
    k, own = convert.nav_from_msg(nav, "F1", DT)
    _, state = convert.truth_from_msg(truth, "F1", DT)
    assert k == 4
    assert np.array_equal(own, state[2:4])
    assert nav.pose.pose.position.x == 0.0 and nav.pose.pose.position.y == 0.0  # no own position leaks


@pytest.mark.parametrize(("field", "value", "match"), [
    ("speed", math.nan, "must be finite"), ("speed", math.inf, "must be finite"),
    ("qz", math.inf, "must be finite"), ("qz", 0.5, "unit quaternion")])
def test_bad_nav_is_refused(field: str, value: float, match: str) -> None:
    nav = convert.nav_to_msg("F1", 0, DT, 30.0, (0.0, 0.0, 0.0, 1.0))
    if field == "speed":
        nav.twist.twist.linear.x = value
    else:
        nav.pose.pose.orientation.z = value
    with pytest.raises(MeasurementError, match=match):
        convert.nav_from_msg(nav, "F1", DT)


def _polar() -> np.ndarray:
    return np.array([[75.0, 0.3, -1.5, 0.01], [140.0, -1.2, 0.5, -0.002]])


def test_polar_round_trip_with_a_dropout() -> None:
    polar = _polar()
    polar[1] = np.nan  # lost this step
    msg = convert.polar_to_msg(9, DT, OTHERS, polar)
    assert list(msg.name) == ["leader/range", "leader/los", "F2/range", "F2/los"]
    k, back, valid = convert.polar_from_msg(msg, "F1", OTHERS, DT)
    assert k == 9
    assert valid.tolist() == [True, False]
    assert np.array_equal(back[0], polar[0])
    assert np.isnan(back[1]).all()


def test_polar_names_in_another_order_are_read_by_name() -> None:
    msg = convert.polar_to_msg(0, DT, OTHERS, _polar())
    order = [2, 3, 0, 1]
    msg.name = [msg.name[i] for i in order]
    msg.position = [msg.position[i] for i in order]
    msg.velocity = [msg.velocity[i] for i in order]
    _, back, _ = convert.polar_from_msg(msg, "F1", OTHERS, DT)
    assert np.array_equal(back, _polar())


def test_polar_without_rates_is_nan_rates() -> None:
    msg = convert.polar_to_msg(0, DT, OTHERS, _polar())
    msg.velocity = []
    _, back, valid = convert.polar_from_msg(msg, "F1", OTHERS, DT)
    assert valid.all()
    assert np.isnan(back[:, 2:]).all()
    assert np.array_equal(back[:, :2], _polar()[:, :2])


@pytest.mark.parametrize("little", [True, False], ids=["little-endian", "big-endian"])
@pytest.mark.parametrize("vehicle", ["F1", "F10", "F100", "leader"])
def test_intent_from_cdr_reads_every_alignment_and_byte_order(vehicle: str, little: bool) -> None:
    """The name lengths put the first point 8- or only 4-aligned to the CDR origin (the whole intent read as one
    numpy view, or its first point by hand and the rest as a view); both byte orders (rosbags writes big-endian
    too). Every way gives intent_from_msg's floats, exactly; the checks still name the first bad point."""
    from rclpy.serialization import serialize_message

    from nmpc_formation.bag.reader import jazzy_typestore
    from nmpc_formation.interfaces import codec

    accel = np.random.default_rng(2).uniform(-19.0, 19.0, (50, 2))
    msg = convert.intent_to_msg(vehicle, 7, DT, accel)
    ts = jazzy_typestore()
    data = bytes(ts.serialize_cdr(ts.deserialize_cdr(bytes(serialize_message(msg)), codec.INTENT), codec.INTENT,
                                  little_endian=little))
    assert data[1] == int(little)
    k, it = convert.intent_from_cdr(data, vehicle, DT, 30.0, 50)
    assert k == 7 and np.array_equal(it.accel, convert.intent_from_msg(msg, vehicle, DT, 30.0)[1].accel)
    assert np.array_equal(it.accel, accel)
    msg.points[37].accelerations[0].linear.x = math.nan
    msg.points[41].time_from_start.nanosec += 1
    data = bytes(ts.serialize_cdr(ts.deserialize_cdr(bytes(serialize_message(msg)), codec.INTENT), codec.INTENT,
                                  little_endian=little))
    with pytest.raises(MeasurementError, match=r"points\[37\]\.accelerations\[0\]\.linear\.x = nan: must be finite"):
        convert.intent_from_cdr(data, vehicle, DT, 30.0, 50)


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda m: setattr(m, "name", ["leader/range", "leader/los", "F3/range", "F3/los"]), "names"),
    (lambda m: setattr(m, "name", ["leader/range", "leader/range", "F2/range", "F2/los"]), "names"),
    (lambda m: setattr(m, "position", [75.0, 0.3, 140.0]), "positions"),
    (lambda m: setattr(m, "velocity", [0.0]), "velocities"),
    (lambda m: setattr(m, "position", [75.0, math.nan, 140.0, -1.2]), "only one of range and LOS"),
    (lambda m: setattr(m, "position", [-5.0, 0.3, 140.0, -1.2]), "must be > 0 m"),
    (lambda m: setattr(m, "position", [math.inf, 0.3, 140.0, -1.2]), "infinite"),
    (lambda m: setattr(m.header, "frame_id", "F1/base_link"), "frame_id"),
])
def test_malformed_polar_is_refused(mutate, match: str) -> None:  # noqa: ANN001
    msg = convert.polar_to_msg(0, DT, OTHERS, _polar())
    mutate(msg)
    with pytest.raises(MeasurementError, match=match):
        convert.polar_from_msg(msg, "F1", OTHERS, DT)


def test_accel_round_trip() -> None:
    msg = convert.accel_to_msg("F2", 33, DT, np.array([1.25, -19.62]))
    assert msg.header.frame_id == topics.body_frame("F2")
    k, cmd = convert.accel_from_msg(msg, "F2", DT)
    assert k == 33
    assert cmd.tolist() == [1.25, -19.62]
    msg.accel.linear.y = math.nan
    with pytest.raises(MeasurementError, match="accel.linear.y"):
        convert.accel_from_msg(msg, "F2", DT)


def test_intent_round_trip_and_alignment() -> None:
    accel = np.column_stack([np.linspace(0.0, 1.0, 50), np.linspace(2.0, -2.0, 50)])
    msg = convert.intent_to_msg("leader", 7, DT, accel)
    assert msg.points[3].time_from_start.nanosec == 300_000_000
    assert msg.points[0].accelerations[0].linear.x == 0.0
    k, intent = convert.intent_from_msg(msg, "leader", DT, 30.0)
    assert k == 7
    assert intent.t0 == 7 * DT and intent.dt == DT
    assert np.array_equal(intent.accel, accel)
    assert np.array_equal(align_intent(intent, 8 * DT, 50)[0], accel[1])


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda m: setattr(m, "joint_names", ["F1"]), "joint_names"),
    (lambda m: setattr(m, "points", []), "no points"),
    (lambda m: setattr(m.points[2].time_from_start, "nanosec", 250_000_000), "time_from_start"),
    (lambda m: setattr(m.points[1].accelerations[0].linear, "x", math.nan), "must be finite"),
    (lambda m: setattr(m.points[1].accelerations[0].linear, "x", 100.0), "must be <="),
    (lambda m: setattr(m.points[1], "accelerations", []), "no accelerations"),
])
def test_malformed_intent_is_refused(mutate, match: str) -> None:  # noqa: ANN001
    msg = convert.intent_to_msg("leader", 0, DT, np.zeros((5, 2)))
    mutate(msg)
    with pytest.raises(MeasurementError, match=match):
        convert.intent_from_msg(msg, "leader", DT, 30.0)


def _full_intent(accel: np.ndarray) -> object:
    """An intent with transforms and velocities filled too (as other tools may write it)."""
    from geometry_msgs.msg import Transform, Twist

    msg = convert.intent_to_msg("leader", 3, DT, accel)
    for p in msg.points:
        p.transforms = [Transform(), Transform()]
        p.velocities = [Twist()]
    return msg


@pytest.mark.parametrize("full", [False, True], ids=["lean", "with-transforms"])
def test_intent_from_cdr_equals_intent_from_msg(full: bool) -> None:
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(1)
    accel = rng.uniform(-19.0, 19.0, (50, 2))
    msg = _full_intent(accel) if full else convert.intent_to_msg("leader", 3, DT, accel)
    k1, a = convert.intent_from_msg(msg, "leader", DT, 30.0)
    k2, b = convert.intent_from_cdr(serialize_message(msg), "leader", DT, 30.0)
    assert k1 == k2 == 3
    assert a.t0 == b.t0 and a.dt == b.dt
    assert np.array_equal(a.accel, b.accel)


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda m: setattr(m, "joint_names", ["F1"]), "joint_names"),
    (lambda m: setattr(m.header, "frame_id", "world"), "frame_id"),
    (lambda m: setattr(m, "points", []), "no points"),
    (lambda m: setattr(m.points[2].time_from_start, "nanosec", 250_000_000), "time_from_start"),
    (lambda m: setattr(m.points[1].accelerations[0].linear, "y", math.inf), "must be finite"),
    (lambda m: setattr(m.points[1].accelerations[0].linear, "x", 100.0), "must be <="),
    (lambda m: setattr(m.points[1], "accelerations", []), "no accelerations"),
])
def test_malformed_serialized_intent_is_refused(mutate, match: str) -> None:  # noqa: ANN001
    from rclpy.serialization import serialize_message

    msg = convert.intent_to_msg("leader", 0, DT, np.zeros((5, 2)))
    mutate(msg)
    with pytest.raises(MeasurementError, match=match):
        convert.intent_from_cdr(serialize_message(msg), "leader", DT, 30.0)


def test_truncated_serialized_intent_is_refused() -> None:
    from rclpy.serialization import serialize_message

    data = serialize_message(convert.intent_to_msg("leader", 0, DT, np.zeros((5, 2))))
    for cut in (3, 10, len(data) // 2, len(data) - 5):
        with pytest.raises(MeasurementError, match="not a valid serialized"):
            convert.intent_from_cdr(data[:cut], "leader", DT, 30.0)


def test_oversize_intent_is_refused_from_its_size_before_decoding(monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 10, item 4: a 100,000-point intent (7.2 MB) used to be decoded whole (321 ms) before its length
    was checked. With the horizon given, its byte count alone refuses it: the parser is never called."""
    from rclpy.serialization import serialize_message
    data = serialize_message(convert.intent_to_msg("leader", 3, DT, np.zeros((100_000, 2))))
    assert len(data) > 7_000_000

    def parser_called(*_a, **_k):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("decoded")

    from nmpc_formation.interfaces import intent_cdr
    monkeypatch.setattr(intent_cdr, "_parse_intent_cdr", parser_called)
    with pytest.raises(MeasurementError, match=r"^intent of leader: \d+ bytes: more than a 50-point intent takes "
                                               r"\(13824 bytes at most\); not decoded$"):
        convert.intent_from_cdr(data, "leader", DT, 30.0, 50)


def test_intent_point_count_is_refused_from_the_cdr_header() -> None:
    """A point count other than the horizon is refused from the header: a message whose header claims
    100,000 points but carries 50 is refused for its count, not read as truncated."""
    from rclpy.serialization import serialize_message
    good = serialize_message(convert.intent_to_msg("leader", 3, DT, np.zeros((50, 2))))
    k, it = convert.intent_from_cdr(good, "leader", DT, 30.0, 50)
    assert k == 3 and it.accel.shape == (50, 2)
    with pytest.raises(MeasurementError, match=r"^intent of leader: 51 points: must be the horizon, 50; not decoded$"):
        convert.intent_from_cdr(serialize_message(convert.intent_to_msg("leader", 3, DT, np.zeros((51, 2)))),
                                "leader", DT, 30.0, 50)
    count_at = good.index(struct.pack("<I", 50), 4 + 8)  # after the stamp, frame and joint name
    lying = good[:count_at] + struct.pack("<I", 100_000) + good[count_at + 4:]
    with pytest.raises(MeasurementError, match=r"100000 points: must be the horizon, 50; not decoded"):
        convert.intent_from_cdr(lying, "leader", DT, 30.0, 50)
    with pytest.raises(MeasurementError, match="not a valid serialized"):  # without the horizon: read, truncated
        convert.intent_from_cdr(lying, "leader", DT, 30.0)


def test_align_intent_shifts_by_the_age_and_pads_with_the_last_point() -> None:
    from nmpc_formation.core.follower import Intent

    a = np.arange(10.0).reshape(5, 2)  # points 0..4 at t0 = 1.0, dt = 0.1
    it = Intent(1.0, 0.1, a)
    assert np.array_equal(align_intent(it, 1.0, 3), a[:3])  # fresh: the first 3
    assert np.array_equal(align_intent(it, 0.7, 3), a[:3])  # from the future: not shifted back
    assert np.array_equal(align_intent(it, 1.1, 5), np.vstack([a[1:], a[4:]]))  # a step old: shifted, last repeated
    assert np.array_equal(align_intent(it, 2.0, 2), np.vstack([a[4:], a[4:]]))  # older than its horizon
    assert align_intent(it, 1.2, 7).shape == (7, 2)
