"""interfaces.polar_cdr: a follower's polar message with its fixed bytes cached: step_cdr's (= rosbags') bytes, which
rclpy reads; read back exactly; any other layout (rclpy's own padding of the sequences included) left to the
general reader (decode None)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from nmpc_formation.interfaces import codec as fmt  # noqa: E402
from nmpc_formation.interfaces import step_cdr  # noqa: E402
from nmpc_formation.interfaces.polar_cdr import PolarCdr  # noqa: E402
from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory  # noqa: E402
from nmpc_formation.ros import convert  # noqa: E402

DT = 0.1
TS = get_typestore(Stores.ROS2_JAZZY)
RNG = np.random.default_rng(3)


@pytest.mark.parametrize("others", [("leader",), ("leader", "F2"), ("leader", *(f"F{i}" for i in range(2, 17))),
                                    ("leader", "F10", "F100", "x")])
def test_the_bytes_are_rclpys_and_read_back_exactly(others: tuple[str, ...]) -> None:
    codec = PolarCdr(others)
    polar = RNG.normal(100.0, 50.0, (len(others), 4))
    polar[0, 2:] = np.nan  # rates not measured
    for k in (0, 7, 10**6):
        data = codec.encode(k, DT, polar)
        assert data == step_cdr.polar_cdr(k, DT, others, polar)
        assert data == bytes(TS.serialize_cdr(fmt.polar_to_msg(TypestoreFactory(TS), k, DT, others, polar),
                                              fmt.JOINT_STATE))
        back_rclpy = deserialize_message(data, type(convert.polar_to_msg(k, DT, others, polar)))
        assert np.array_equal(np.asarray(back_rclpy.position), polar[:, :2].reshape(-1), equal_nan=True)
        theirs = bytes(serialize_message(convert.polar_to_msg(k, DT, others, polar)))
        fast = codec.decode(theirs)  # rclpy pads the sequences its own way: the general path, never wrong floats
        assert fast is None or np.array_equal(fast[1], polar, equal_nan=True)
        stamp, back = codec.decode(data)
        assert convert.step_of(stamp, DT, "polar") == k
        assert np.array_equal(back, polar, equal_nan=True)
        want = convert.polar_rows_from_msg(convert.joint_state_view(data, "polar"), "F1", others, DT)[1]
        assert np.array_equal(back, want, equal_nan=True)


def test_any_other_layout_is_left_to_the_general_reader() -> None:
    others = ("leader", "F2", "F3")
    codec = PolarCdr(others)
    polar = RNG.normal(100.0, 50.0, (3, 4))
    msg = convert.polar_to_msg(5, DT, others, polar)
    msg.name = [msg.name[1], msg.name[0], *msg.name[2:]]  # reordered: the general reader maps them by name
    assert codec.decode(bytes(serialize_message(msg))) is None
    msg = convert.polar_to_msg(5, DT, others, polar)
    msg.velocity = []  # no rates at all
    assert codec.decode(bytes(serialize_message(msg))) is None
    msg = convert.polar_to_msg(5, DT, others, polar)
    msg.header.frame_id = "map"
    assert codec.decode(bytes(serialize_message(msg))) is None
    good = codec.encode(5, DT, polar)
    assert codec.decode(good[:-1]) is None and codec.decode(good + b"\0") is None
    assert PolarCdr(("leader", "F2")).decode(good) is None  # another follower's message
    with pytest.raises(ValueError, match=r"must be \(3, 4\)"):
        codec.encode(5, DT, polar[:2])
