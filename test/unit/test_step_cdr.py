"""The step messages as raw CDR: exactly the bytes rosbags serialises for the codec's messages (rclpy's differ only in
the padding bytes, which it leaves uninitialised: its deserialisation of ours equals its own message), and the raw
views decode to what the codec decodes from rclpy's messages; a truncated or garbled buffer is refused, never
half-read."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from nmpc_formation.core.errors import MeasurementError  # noqa: E402
from nmpc_formation.interfaces import codec, step_cdr  # noqa: E402
from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory  # noqa: E402
from nmpc_formation.ros import convert  # noqa: E402

TS = get_typestore(Stores.ROS2_JAZZY)
BAGS = TypestoreFactory(TS)


def _same(raw: bytes, rclpy_msg: object, bags_msg: object, msgtype: str) -> bool:
    """``raw`` is the bytes rosbags serialises for the message, and rclpy reads it back as its own message."""
    return (raw == bytes(TS.serialize_cdr(bags_msg, msgtype))
            and deserialize_message(raw, type(rclpy_msg)) == rclpy_msg)

DT = 0.1
RNG = np.random.default_rng(7)


def _states(n: int) -> np.ndarray:
    s = RNG.normal(0.0, 300.0, (n, 4))
    s[:, 3] = RNG.uniform(-3 * math.pi, 3 * math.pi, n)  # any heading, wrapped or not
    return s


@pytest.mark.parametrize("k", [0, 1, 17, 1499, 123456])
def test_truth_and_nav_bytes_are_the_serialised_ones(k: int) -> None:
    for vehicle, state in zip(("leader", "F1", "follower_with_a_long_name_7"), _states(3)):
        assert _same(step_cdr.truth_cdr(vehicle, k, DT, state), convert.truth_to_msg(vehicle, k, DT, state),
                     codec.truth_to_msg(BAGS, vehicle, k, DT, state), codec.ODOMETRY)
        q = tuple(RNG.normal(size=4))
        assert _same(step_cdr.nav_cdr(vehicle, k, DT, float(state[2]), q),
                     convert.nav_to_msg(vehicle, k, DT, float(state[2]), q),
                     codec.nav_to_msg(BAGS, vehicle, k, DT, float(state[2]), q), codec.ODOMETRY)


@pytest.mark.parametrize("others", [("leader",), ("leader", "F2"), tuple(f"F{i}" for i in range(1, 33))])
def test_polar_bytes_are_the_serialised_ones_with_nan_rows(others: tuple[str, ...]) -> None:
    polar = RNG.normal(100.0, 50.0, (len(others), 4))
    polar[len(others) // 2, :] = np.nan  # a vehicle not measured
    got = step_cdr.polar_cdr(42, DT, others, polar)
    assert got == bytes(TS.serialize_cdr(codec.polar_to_msg(BAGS, 42, DT, others, polar), codec.JOINT_STATE))
    back, want = deserialize_message(got, type(convert.polar_to_msg(42, DT, others, polar))), convert.polar_to_msg(
        42, DT, others, polar)  # NaN != NaN: compare the floats as arrays
    assert list(back.name) == list(want.name) and back.header == want.header
    assert np.array_equal(back.position, want.position, equal_nan=True)
    assert np.array_equal(back.velocity, want.velocity, equal_nan=True) and len(back.effort) == 0


@pytest.mark.parametrize("points", [1, 2, 20, 50])
def test_accel_and_intent_bytes_are_the_serialised_ones(points: int) -> None:
    for vehicle in ("leader", "F1", "F12", "F100"):  # a first point 4- or 8-aligned (intent_cdr writes both)
        cmd = RNG.normal(0.0, 5.0, 2)
        assert _same(step_cdr.accel_cdr(vehicle, 9, DT, cmd), convert.accel_to_msg(vehicle, 9, DT, cmd),
                     codec.accel_to_msg(BAGS, vehicle, 9, DT, cmd), codec.ACCEL_STAMPED)
        plan = RNG.normal(0.0, 5.0, (points, 2))
        assert _same(step_cdr.intent_cdr(vehicle, 31, DT, plan), convert.intent_to_msg(vehicle, 31, DT, plan),
                     codec.intent_to_msg(BAGS, vehicle, 31, DT, plan), codec.INTENT)
    from nmpc_formation.interfaces.rclpy_adapter import RCLPY
    for k in (0, 5, 10**7):
        assert _same(step_cdr.clock_cdr(k, DT), codec.clock_to_msg(RCLPY, k, DT), codec.clock_to_msg(BAGS, k, DT),
                     codec.CLOCK)


def test_views_decode_as_the_codec_decodes_rclpys_messages() -> None:
    state = _states(1)[0]
    raw = step_cdr.truth_cdr("F1", 12, DT, state)
    k, got = convert.truth_from_msg(step_cdr.odometry_view(raw, "truth of F1"), "F1", DT)
    k2, want = convert.truth_from_msg(convert.truth_to_msg("F1", 12, DT, state), "F1", DT)
    assert k == k2 == 12 and np.array_equal(got, want)
    q = (0.0, 0.0, math.sin(0.3), math.cos(0.3))
    nav = step_cdr.odometry_view(step_cdr.nav_cdr("F2", 3, DT, 31.5, q), "nav of F2")
    assert convert.nav_from_msg(nav, "F2", DT)[1].tolist() == convert.nav_from_msg(
        convert.nav_to_msg("F2", 3, DT, 31.5, q), "F2", DT)[1].tolist()
    others = ("leader", "F2", "F3")
    polar = RNG.normal(100.0, 50.0, (3, 4))
    polar[1] = np.nan
    kp, rows = convert.polar_rows_from_msg(step_cdr.joint_state_view(step_cdr.polar_cdr(8, DT, others, polar), "p"),
                                           "F1", others, DT)
    assert kp == 8 and np.array_equal(rows, polar, equal_nan=True)
    cmd = np.array([3.25, -19.5])
    kc, c = convert.accel_from_msg(step_cdr.accel_view(step_cdr.accel_cdr("F1", 77, DT, cmd), "cmd"), "F1", DT)
    assert kc == 77 and c.tolist() == cmd.tolist()
    assert convert.step_of(step_cdr.clock_view(step_cdr.clock_cdr(1499, DT), "/clock").clock, DT) == 1499


def test_a_view_still_gets_the_codecs_checks() -> None:
    raw = step_cdr.truth_cdr("F1", 12, DT, _states(1)[0])
    with pytest.raises(MeasurementError, match="child_frame_id"):  # the right bytes, read as another vehicle's
        convert.truth_from_msg(step_cdr.odometry_view(raw, "truth of F2"), "F2", DT)
    bad = step_cdr.accel_cdr("F1", 3, DT, np.array([np.inf, 0.0]))
    with pytest.raises(MeasurementError, match="must be finite"):
        convert.accel_from_msg(step_cdr.accel_view(bad, "cmd"), "F1", DT)


@pytest.mark.parametrize("make,view", [
    (lambda: step_cdr.truth_cdr("F1", 1, DT, np.zeros(4)), step_cdr.odometry_view),
    (lambda: step_cdr.polar_cdr(1, DT, ("leader", "F2"), np.ones((2, 4))), step_cdr.joint_state_view),
    (lambda: step_cdr.accel_cdr("F1", 1, DT, np.zeros(2)), step_cdr.accel_view),
    (lambda: step_cdr.clock_cdr(1, DT), step_cdr.clock_view),
])
def test_truncated_garbled_or_oversized_buffers_are_refused(make, view) -> None:  # type: ignore[no-untyped-def]
    raw = make()
    for cut in (0, 3, 4, 9, len(raw) // 2, len(raw) - 1):
        with pytest.raises(MeasurementError, match="not a valid serialized message"):
            view(raw[:cut], "the message")
    with pytest.raises(MeasurementError, match="not a valid serialized message"):
        view(b"\x07\x07" + raw[2:], "the message")  # unknown encapsulation
    if view is step_cdr.joint_state_view:  # a name count of 2^31: refused before any name is read
        huge = bytearray(raw)
        off = 4 + 8 + 4 + len(b"world\x00")
        off += -(off - 4) % 4
        huge[off:off + 4] = (2**31).to_bytes(4, "little")
        with pytest.raises(MeasurementError, match="longer than the message"):
            view(bytes(huge), "the message")
