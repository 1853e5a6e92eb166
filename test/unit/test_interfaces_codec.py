"""interfaces: one codec, two libraries. Each encoder fed rclpy's and rosbags' factory gives the same CDR bytes,
each decoder reads both libraries' objects alike, QoS specs survive both adapters, and a bag keeps the sign of V."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402

from nmpc_formation.bag.reader import jazzy_typestore  # noqa: E402
from nmpc_formation.core.errors import MeasurementError  # noqa: E402
from nmpc_formation.interfaces import codec, qos  # noqa: E402
from nmpc_formation.interfaces import rclpy_adapter as ra  # noqa: E402
from nmpc_formation.interfaces import rosbags_adapter as ba  # noqa: E402
from nmpc_formation.interfaces.intent_cdr import intent_from_cdr  # noqa: E402

DT = 0.1
TS = jazzy_typestore()
BAGS = ba.TypestoreFactory(TS)
RNG = np.random.default_rng(7)
STATE = np.array([120.5, -33.25, -29.5, 2.75])  # V < 0: the point mass flying backwards
POLAR = np.array([[150.0, 0.5, -1.25, 0.01], [np.nan, np.nan, np.nan, np.nan]])

ENCODINGS = {  # message type -> encoder(factory)
    "nav_msgs/msg/Odometry": lambda new: codec.truth_to_msg(new, "F1", 12, DT, STATE),
    "sensor_msgs/msg/JointState": lambda new: codec.polar_to_msg(new, 12, DT, ["leader", "F2"], POLAR),
    "geometry_msgs/msg/AccelStamped": lambda new: codec.accel_to_msg(new, "F2", 12, DT, np.array([1.5, -2.25])),
    "trajectory_msgs/msg/MultiDOFJointTrajectory":
        lambda new: codec.intent_to_msg(new, "leader", 12, DT, RNG.uniform(-9.0, 9.0, (50, 2))),
    "rosgraph_msgs/msg/Clock": lambda new: codec.clock_to_msg(new, 12, DT),
    "std_msgs/msg/String": lambda new: codec.scenario_to_msg(new, "leader: {name: leader}\n"),
}


def _same_cdr(rclpy_msg: object, rosbags_msg: object, msgtype: str) -> bool:
    """The same bytes up to padding: Fast-CDR leaves alignment padding unset and may end on up to 7 more bytes
    of it; rosbags writes zeros and no trailing padding. Read back by rosbags, rclpy's bytes give rosbags' ones."""
    a = serialize_message(rclpy_msg)
    b = bytes(TS.serialize_cdr(rosbags_msg, msgtype))
    return 0 <= len(a) - len(b) < 8 and bytes(TS.serialize_cdr(TS.deserialize_cdr(a[:len(b)], msgtype), msgtype)) == b


@pytest.mark.parametrize("msgtype", list(ENCODINGS))
def test_both_factories_give_the_same_bytes(msgtype: str) -> None:
    state = RNG.bit_generator.state
    from_rclpy = ENCODINGS[msgtype](ra.RCLPY)
    RNG.bit_generator.state = state  # the intent draws the same accelerations twice
    assert _same_cdr(from_rclpy, ENCODINGS[msgtype](BAGS), msgtype)


def test_nav_and_diagnostics_give_the_same_bytes() -> None:
    nav = [codec.nav_to_msg(new, "F1", 3, DT, -30.0, (0.0, 0.0, 0.5, math.sqrt(0.75))) for new in (ra.RCLPY, BAGS)]
    assert _same_cdr(nav[0], nav[1], "nav_msgs/msg/Odometry")
    st = [codec.status(new, "/F1/follower", "F1", lvl, "ok", {"mode": "nmpcf", "solve_ms": 1.234567, "on": True})
          for new, lvl in ((ra.RCLPY, b"\x00"), (BAGS, 0))]
    arr = [codec.diagnostic(new, 3, DT, [s]) for new, s in zip((ra.RCLPY, BAGS), st)]
    assert _same_cdr(arr[0], arr[1], "diagnostic_msgs/msg/DiagnosticArray")
    assert [(kv.key, kv.value) for kv in arr[1].status[0].values] == [("mode", "nmpcf"), ("solve_ms", "1.23457"),
                                                                      ("on", "true")]


def test_decoders_read_rosbags_objects_like_rclpy_ones() -> None:
    for new in (ra.RCLPY, BAGS):
        k, state = codec.truth_from_msg(codec.truth_to_msg(new, "F1", 12, DT, STATE), "F1", DT)
        assert k == 12 and state[2] == -29.5  # the sign of V survives
        assert np.array_equal(state[:3], STATE[:3]) and state[3] == pytest.approx(STATE[3], abs=1e-15)
        k, polar, valid = codec.polar_from_msg(codec.polar_to_msg(new, 12, DT, ["leader", "F2"], POLAR), "F1",
                                               ["leader", "F2"], DT)
        assert k == 12 and valid.tolist() == [True, False]
        assert np.array_equal(polar[0], POLAR[0]) and np.isnan(polar[1]).all()


def test_rosbags_intent_bytes_decode_by_the_hand_parser() -> None:
    accel = RNG.uniform(-9.0, 9.0, (50, 2))
    data = bytes(TS.serialize_cdr(codec.intent_to_msg(BAGS, "leader", 4, DT, accel), codec.INTENT))
    k, it = intent_from_cdr(data, "leader", DT, 30.0, 50)
    assert k == 4 and it.t0 == 4 * DT and np.array_equal(it.accel, accel)


def test_decoder_refuses_a_rosbags_object_naming_the_field() -> None:
    msg = codec.accel_to_msg(BAGS, "F2", 1, DT, np.array([1.0, 2.0]))
    msg.accel.linear.y = math.nan
    with pytest.raises(MeasurementError, match=r"^cmd_accel of F2 accel.linear.y = nan: must be finite$"):
        codec.accel_from_msg(msg, "F2", DT)


@pytest.mark.parametrize("spec", [qos.STATE, qos.INTENT, qos.sensor(False), qos.sensor_reader(True), qos.SCENARIO,
                                  qos.QosSpec(qos.History.KEEP_ALL, 0, qos.Reliability.BEST_EFFORT,
                                              qos.Durability.VOLATILE, 1_500_000_000, 7, qos.Liveliness.AUTOMATIC,
                                              2_000_000_001, True)])
def test_qos_specs_survive_both_adapters(spec: qos.QosSpec) -> None:
    assert ra.qos_spec(ra.qos_profile(spec)) == spec
    assert ba.qos_spec(ba.bag_qos(spec)) == spec


def test_qos_profiles_keep_their_meaning() -> None:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    p = ra.qos_profile(qos.sensor(False))
    assert (p.depth, p.reliability, p.durability) == (1, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    p = ra.qos_profile(qos.INTENT_READER)
    assert (p.depth, p.reliability, p.durability) == (500, ReliabilityPolicy.RELIABLE,
                                                      DurabilityPolicy.TRANSIENT_LOCAL)


def test_subscription_and_replay_specs_follow_the_publishers() -> None:
    latched = qos.SCENARIO
    best = qos.sensor(False)
    assert qos.subscription_spec([qos.STATE, latched], 100) == qos.QosSpec(
        qos.History.KEEP_LAST, 100, qos.Reliability.RELIABLE, qos.Durability.VOLATILE)
    assert qos.subscription_spec([best, qos.STATE], 100).reliability == qos.Reliability.BEST_EFFORT
    assert qos.subscription_spec([latched], 100).durability == qos.Durability.TRANSIENT_LOCAL
    assert qos.subscription_spec([], 100).reliability == qos.Reliability.BEST_EFFORT
    assert qos.replay_spec([latched], 100).depth == 1  # a latched topic keeps its recorded depth
    assert qos.replay_spec([best], 100) == qos.QosSpec(qos.History.KEEP_LAST, 100, qos.Reliability.BEST_EFFORT,
                                                        qos.Durability.VOLATILE)
    assert qos.replay_spec([], 100).reliability == qos.Reliability.RELIABLE
