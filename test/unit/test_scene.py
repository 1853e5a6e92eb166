"""The live view's scene (core.scene) and its messages (interfaces.scene_msgs): known geometry, no ROS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from nmpc_formation.core.dynamics import rk4_step
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scene import (
    LINK_COLOURS,
    build_scene,
    circle,
    output_errors,
    parse_link,
    predicted_path,
    slot_points,
)
from nmpc_formation.interfaces import scene_msgs
from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory
from support.paths import ROOT

TS = get_typestore(Stores.ROS2_JAZZY)
NEW = TypestoreFactory(TS)
NAMES = ("leader", "F1", "F2")
STATES = np.array([[0.0, 0.0, 30.0, 0.0], [-100.0, 50.0, 30.0, 0.1], [-80.0, -60.0, 32.0, -0.2]])
SLOTS = {"F1": (100.0, math.radians(45.0)), "F2": (100.0, math.radians(-45.0))}


def test_predicted_path_is_the_truths_rk4_of_the_plan() -> None:
    rng = np.random.default_rng(3)
    accel = rng.uniform(-15.0, 15.0, size=(50, 2))
    path = predicted_path(STATES[1], accel, 0.1)
    s = STATES[1].copy()
    want = [s[:2].copy()]
    for a in accel:
        s = rk4_step(s[None, :], a[None, :], 0.1)[0]
        want.append(s[:2].copy())
    assert path.shape == (51, 2)
    np.testing.assert_allclose(path, np.array(want), atol=1e-9, rtol=0)


def test_predicted_path_of_a_steady_turn_is_a_circle_of_radius_v2_over_a() -> None:
    accel = np.tile([0.0, 9.0], (200, 1))  # a_N = V^2 / r: r = 100 m at 30 m/s
    path = predicted_path(np.array([0.0, 0.0, 30.0, 0.0]), accel, 0.05)
    r = np.hypot(path[:, 0] - 0.0, path[:, 1] - 100.0)  # centre 100 m to the left
    assert np.abs(r - 100.0).max() < 1e-3


def test_circle_has_the_radius_and_closes() -> None:
    pts = circle(np.array([10.0, -5.0]), 30.0, 48)
    assert pts.shape == (49, 2)
    np.testing.assert_allclose(np.hypot(pts[:, 0] - 10.0, pts[:, 1] + 5.0), 30.0, atol=1e-12)
    assert np.array_equal(pts[0], pts[-1])
    with pytest.raises(ValueError, match="must be >= 3"):
        circle(np.zeros(2), 1.0, 2)


def test_slots_lie_behind_the_leader_at_rho_d_and_theta_d() -> None:
    pts = slot_points(STATES[0], SLOTS)
    # leader flying along +x: theta_d = +45 deg puts the slot behind and to the left (y > 0)
    np.testing.assert_allclose(pts["F1"], [-100 / math.sqrt(2), 100 / math.sqrt(2)], atol=1e-9)
    np.testing.assert_allclose(pts["F2"], [-100 / math.sqrt(2), -100 / math.sqrt(2)], atol=1e-9)


def test_output_errors_are_zero_in_the_slot_and_measure_the_offset() -> None:
    states = STATES.copy()
    slot = slot_points(states[0], SLOTS)
    states[1, :2] = slot["F1"]
    states[2, :2] = slot["F2"] + np.array([-3.0, -4.0])  # 5 m off its slot
    err = output_errors(states, SLOTS, ("F1", "F2"))
    np.testing.assert_allclose(err[0], [0.0, 0.0, 0.0], atol=1e-9)
    assert err[1, 2] == pytest.approx(5.0, abs=1e-9)
    rho = math.hypot(*states[2, :2])
    assert err[1, 0] == pytest.approx(100.0 - rho, abs=1e-9)


@pytest.mark.parametrize(("value", "want"), [
    ("up", {"leader": "up", "F2": "up"}),
    ("off", {"leader": "off", "F2": "off"}),
    ("lost: leader", {"leader": "lost", "F2": "up"}),
    ("lost: leader,F2", {"leader": "lost", "F2": "lost"}),
    ("garbage", {}),
])
def test_parse_link(value: str, want: dict[str, str]) -> None:
    assert parse_link(value, ["leader", "F2"]) == want


def test_build_scene_refuses_states_of_the_wrong_shape() -> None:
    with pytest.raises(ValueError, match=r"must be \(3, 4\), one row per vehicle"):
        build_scene(0, 0.1, NAMES, STATES[:2], SLOTS, 30.0)


def _scene(with_plan: bool = True) -> object:
    plans = {"F1": (STATES[1], np.zeros((50, 2)))} if with_plan else {}
    return build_scene(123, 0.1, NAMES, STATES, SLOTS, 30.0, plans=plans,
                       links={"F1": {"leader": "lost", "F2": "up"}}, modes={"F1": "nmpcf-m"})


def _by(arr: object, ns: str) -> list[object]:
    return [m for m in arr.markers if m.ns == ns]  # type: ignore[attr-defined]


def test_marker_array_has_every_namespace_with_values_and_serialises() -> None:
    scene = _scene()
    arr = scene_msgs.markers_to_msg(NEW, scene, 0.1)
    TS.serialize_cdr(arr, scene_msgs.MARKER_ARRAY)  # a well-formed message
    assert {m.ns for m in arr.markers} == set(scene_msgs.NAMESPACES)
    assert all(m.header.frame_id == "world" and m.header.stamp.sec == 12 and m.header.stamp.nanosec == 300_000_000
               for m in arr.markers)
    veh = _by(arr, "vehicles")
    assert [(m.pose.position.x, m.pose.position.y) for m in veh] == [tuple(s[:2]) for s in STATES]
    assert veh[1].pose.orientation.z == pytest.approx(math.sin(0.05))  # yaw 0.1 rad
    labels = {m.id: m.text for m in _by(arr, "labels")}
    assert labels == {0: "leader", 1: "F1 (nmpcf-m)", 2: "F2"}
    assert sorted(m.text for m in _by(arr, "slot_labels")) == ["slot F1", "slot F2"]
    slot = slot_points(STATES[0], SLOTS)["F2"]
    (s2,) = [m for m in _by(arr, "slots") if m.id == 2]
    assert (s2.pose.position.x, s2.pose.position.y) == pytest.approx(tuple(slot))
    for m in _by(arr, "collision_radius"):  # points around the marker's pose, the vehicle's position
        assert (m.pose.position.x, m.pose.position.y) == tuple(STATES[m.id, :2])
        assert [math.hypot(p.x, p.y) for p in m.points] == pytest.approx([30.0] * 49)
    paths = {m.id: m for m in _by(arr, "predicted_paths")}
    assert paths[1].action == scene_msgs.ADD and len(paths[1].points) == 51
    assert paths[1].points[-1].x == pytest.approx(-100.0 + 5.0 * 30.0 * math.cos(0.1))  # 5 s straight at 30 m/s
    assert paths[2].action == scene_msgs.DELETE  # F2 has no plan: its old one is removed
    links = {m.id: m for m in _by(arr, "links")}
    cols = [(c.r, c.g, c.b) for c in links[1].colors]
    assert cols == [pytest.approx(LINK_COLOURS["lost"][:3])] * 2 + [pytest.approx(LINK_COLOURS["up"][:3])] * 2
    assert [(p.x, p.y) for p in links[1].points] == [(-100.0, 50.0), (0.0, 0.0), (-100.0, 50.0), (-80.0, -60.0)]
    assert links[2].action == scene_msgs.DELETE


def test_path_tf_and_series_messages() -> None:
    trail = np.array([[0, 1.0, 2.0, 0.0], [500_000_000, 3.0, 4.0, math.pi / 2]])
    path = scene_msgs.path_to_msg(NEW, trail)
    TS.serialize_cdr(path, scene_msgs.PATH)
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [(1.0, 2.0), (3.0, 4.0)]
    assert path.header.stamp.nanosec == 500_000_000 and path.poses[1].pose.orientation.w == pytest.approx(
        math.cos(math.pi / 4))
    tf = scene_msgs.tf_to_msg(NEW, _scene(), 0.1)
    TS.serialize_cdr(tf, scene_msgs.TF_MESSAGE)
    assert [(t.header.frame_id, t.child_frame_id) for t in tf.transforms] == [
        ("world", "leader/base_link"), ("world", "F1/base_link"), ("world", "F2/base_link")]
    assert tf.transforms[2].transform.translation.y == -60.0
    err = scene_msgs.output_error_to_msg(NEW, 7, 0.1, np.array([1.5, math.radians(-2.0), 3.0]))
    assert (err.vector.x, err.vector.y, err.vector.z) == pytest.approx((1.5, -2.0, 3.0))
    est = scene_msgs.estimate_to_msg(NEW, "leader", 7, 0.1, 0.25, -9.0)
    assert est.header.frame_id == "leader/base_link" and (est.accel.linear.x, est.accel.linear.y) == (0.25, -9.0)


def test_paper_scenario_scene_at_its_start() -> None:
    sc = load_scenario(ROOT / "config" / "scenarios" / "paper.yaml")
    states = np.stack([sc.leader.initial] + [f.initial for f in sc.followers])
    scene = build_scene(0, sc.controller.dt, sc.names, states, sc.mission_at(0.0).slots,
                        sc.controller.collision_radius)
    assert set(scene.slots) == {f.name for f in sc.followers} and scene.collision_radius == 30.0


@pytest.mark.parametrize("n", [0, 1, 7])
def test_raw_path_cdr_is_the_bytes_rosbags_serialises(n: int) -> None:
    rng = np.random.default_rng(n)
    trail = np.column_stack([np.arange(n) * 500_000_000 + 1_700_000_000_123, rng.normal(0, 500, (n, 2)),
                             rng.uniform(-3, 3, n)])
    poses = b"".join(scene_msgs.pose_cdr(int(r[0]), r[1], r[2], r[3]) for r in trail)
    t_ns = int(trail[-1, 0]) if n else 0
    raw = scene_msgs.path_cdr(t_ns, poses, n)
    assert raw == bytes(TS.serialize_cdr(scene_msgs.path_to_msg(NEW, trail), scene_msgs.PATH))
    back = TS.deserialize_cdr(raw, scene_msgs.PATH)
    assert [(p.pose.position.x, p.pose.position.y) for p in back.poses] == [tuple(r[1:3]) for r in trail]


def test_diagnostic_statuses_from_cdr_are_rosbags_values() -> None:
    from nmpc_formation.interfaces import codec
    from nmpc_formation.interfaces.diagnostics_cdr import statuses_from_cdr

    sts = [codec.status(NEW, "/simulator", "sim", 0, "stepping", {"step": 10, "ready": True}),
           codec.status(NEW, "/F1/follower", "F1", 1, "nmpcf-m, link lost (leader)",
                        {"step": 7, "active_mode": "nmpcf-m", "link": "lost: leader", "est_leader_a_T_mps2": -0.25}),
           codec.status(NEW, "/F2/follower", "F2", 0, "", {})]
    raw = bytes(TS.serialize_cdr(codec.diagnostic(NEW, 7, 0.1, sts), codec.DIAGNOSTIC_ARRAY))
    t, got = statuses_from_cdr(raw, {"/F1/follower", "/F2/follower"})
    assert t == 700_000_000
    assert got == [("/F1/follower", {"step": "7", "active_mode": "nmpcf-m", "link": "lost: leader",
                                      "est_leader_a_T_mps2": "-0.25"}), ("/F2/follower", {})]
    with pytest.raises(ValueError, match="not a serialized DiagnosticArray"):
        statuses_from_cdr(raw[:40], {"/F1/follower"})


def test_an_intruder_is_shown_in_its_own_colour_and_label_with_no_slot_path_or_link() -> None:
    """An intruder (last in the names): its arrow and R_c ring in INTRUDER_COLOUR, labelled "(intruder)", and
    no slot, plan or radio link of its own; the followers' colours as without it."""
    from nmpc_formation.core.scene import INTRUDER_COLOUR, vehicle_colour
    from nmpc_formation.interfaces.foxglove_scene import scene_update

    names = (*NAMES, "X1")
    states = np.vstack([STATES, [[200.0, 10.0, 40.0, math.pi]]])
    scene = build_scene(123, 0.1, names, states, SLOTS, 30.0, links={"F1": {"leader": "up", "F2": "up"}},
                        modes={"F1": "nmpcf-m"}, intruders=("X1",))
    assert scene.intruders == ("X1",) and [scene.colour(i) for i in range(4)] == [
        vehicle_colour(0), vehicle_colour(1), vehicle_colour(2), INTRUDER_COLOUR]
    assert INTRUDER_COLOUR not in [vehicle_colour(i) for i in range(10)]
    arr = scene_msgs.markers_to_msg(NEW, scene, 0.1)
    TS.serialize_cdr(arr, scene_msgs.MARKER_ARRAY)
    (veh,) = [m for m in _by(arr, "vehicles") if m.id == 3]
    assert (veh.pose.position.x, veh.color.r, veh.color.b) == (200.0, pytest.approx(0.85), pytest.approx(0.55))
    assert {m.id: m.text for m in _by(arr, "labels")}[3] == "X1 (intruder)"
    assert 3 not in {m.id for ns in ("slots", "predicted_paths", "links") for m in _by(arr, ns)}
    assert scene_update(scene, 0.1) is not None  # the Foxglove scene takes the same colour and label
