"""The truth Odometry of a 6-DOF truth (issue 26): position z = altitude, the attitude quaternion, the body rates,
the ground velocity in twist.linear. What the sensors decode from it is, float for float, what the in-process run
measures (canonical_states of the truth's states); the point mass's messages are the bytes they always were."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from nmpc_formation.core.errors import FLIGHT_FAILED  # noqa: E402
from nmpc_formation.core.scenario import load_scenario  # noqa: E402
from nmpc_formation.core.truth import POSE_COLUMNS, make_truth  # noqa: E402
from nmpc_formation.core.world import (  # noqa: E402
    canonical_states,
    euler_to_quaternion,
    quaternion_to_euler,
    yaw_to_quaternion,
)
from nmpc_formation.interfaces import codec, step_cdr  # noqa: E402
from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory  # noqa: E402
from nmpc_formation.ros import convert  # noqa: E402
from support.paths import ROOT  # noqa: E402

TS = get_typestore(Stores.ROS2_JAZZY)
BAGS = TypestoreFactory(TS)
DT = 0.1
RNG = np.random.default_rng(26)


def _rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): body axes (columns) in the world frame."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def _quat_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_euler_quaternion_is_z_y_x_and_round_trips() -> None:
    for roll, pitch, yaw in RNG.uniform([-3.0, -1.5, -3.1], [3.0, 1.5, 3.1], (50, 3)):
        q = euler_to_quaternion(roll, pitch, yaw)
        assert math.isclose(sum(c * c for c in q), 1.0, abs_tol=1e-15)
        assert np.allclose(_quat_matrix(*q), _rotation(roll, pitch, yaw), atol=1e-14)
        assert np.allclose(quaternion_to_euler(*q), (roll, pitch, yaw), atol=1e-12)
    assert euler_to_quaternion(0.0, 0.0, 0.7) == yaw_to_quaternion(0.7)  # level: the point mass's quaternion


def _pose(n: int) -> np.ndarray:
    p = RNG.normal(0.0, 1.0, (n, len(POSE_COLUMNS)))
    p[:, 0] = RNG.uniform(50.0, 500.0, n)  # altitude
    p[:, 1] = RNG.uniform(-1.2, 1.2, n)  # roll, pitch within the unique range of Z-Y-X angles
    p[:, 2] = RNG.uniform(-1.0, 1.0, n)
    p[:, 3] = RNG.uniform(-math.pi, math.pi, n)
    p[:, 7:9] *= 30.0  # ground velocity east, north
    return p


def _track(pose: np.ndarray) -> np.ndarray:
    """[X, Y, V, gamma] as the JSBSim truth reports them from the pose's ground velocity."""
    xy = RNG.normal(0.0, 500.0, 2)
    return np.array([xy[0], xy[1], math.hypot(pose[8], pose[7]), math.atan2(pose[8], pose[7])])


@pytest.mark.parametrize("k", [0, 3, 1499])
def test_a_pose_travels_in_the_bytes_rclpy_and_rosbags_serialise(k: int) -> None:
    for vehicle, pose in zip(("leader", "F1", "F2"), _pose(3)):
        state = _track(pose)
        raw = step_cdr.truth_cdr(vehicle, k, DT, state, pose)
        assert raw == bytes(TS.serialize_cdr(codec.truth_to_msg(BAGS, vehicle, k, DT, state, pose), codec.ODOMETRY))
        mine = convert.truth_to_msg(vehicle, k, DT, state, pose)
        assert deserialize_message(raw, type(mine)) == mine
        m = mine.pose.pose
        assert (m.position.x, m.position.y, m.position.z) == (state[0], state[1], pose[0])
        assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == euler_to_quaternion(
            *pose[1:4])
        t = mine.twist.twist
        assert (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z) == tuple(pose[[7, 8, 9,
                                                                                                        4, 5, 6]])


def test_the_sensors_decode_the_floats_the_in_process_run_measures() -> None:
    poses = _pose(40)
    states = np.stack([_track(p) for p in poses])
    want = canonical_states(states)
    for i, (state, pose) in enumerate(zip(states, poses)):
        view = convert.odometry_view(step_cdr.truth_cdr("F1", 7, DT, state, pose), "truth of F1")
        k, got = convert.truth_from_msg(view, "F1", DT, six_dof=True)
        assert k == 7 and got.tobytes() == want[i].tobytes()  # bit for bit
        # the follower's nav carries the track's quaternion, as the in-process own state is the track
        assert convert.track_orientation(view, six_dof=True) == yaw_to_quaternion(state[3])
        k, back = convert.truth_pose_from_msg(view, "F1", DT)
        assert np.array_equal(back[[0, 4, 5, 6, 7, 8, 9]], pose[[0, 4, 5, 6, 7, 8, 9]])
        assert np.allclose(back[1:4], pose[1:4], atol=1e-12)


def test_the_point_mass_message_is_unchanged() -> None:
    for state in RNG.normal(0.0, 300.0, (20, 4)):
        raw = step_cdr.truth_cdr("F2", 11, DT, state)
        assert raw == step_cdr.truth_cdr("F2", 11, DT, state, None)
        assert codec.pose_fields(state, None) == ((state[0], state[1], 0.0), yaw_to_quaternion(state[3]),
                                                  (state[2], 0.0, 0.0, 0.0, 0.0, 0.0))
        view = convert.odometry_view(raw, "truth of F2")
        o = view.pose.pose.orientation
        assert convert.track_orientation(view) == (o.x, o.y, o.z, o.w)
        assert convert.truth_from_msg(view, "F2", DT)[1].tobytes() == canonical_states(state[None])[0].tobytes()


def test_truths_say_what_pose_they_have() -> None:
    pm = make_truth(load_scenario(ROOT / "config" / "scenarios" / "paper.yaml"))
    assert pm.poses() is None
    pytest.importorskip("jsbsim")
    cubs = make_truth(load_scenario(ROOT / "config" / "scenarios" / "paper_jsbsim.yaml"))
    for _ in range(30):  # 3 s: the leader banks left (a_N > 0), the followers fly straight and level
        cubs.step(np.array([[0.0, 5.0], [0.0, 0.0], [0.0, 0.0]]))
    poses = cubs.poses()
    assert poses is not None and poses.shape == (3, len(POSE_COLUMNS))
    assert np.all(np.abs(poses[:, 0] - 300.0) < 5.0)  # altitude held
    assert poses[0, 1] < math.radians(-20.0)  # left turn: left wing down, roll < 0 (REP 103: x fwd, y left)
    assert poses[0, 6] > 0.05  # yawing counter-clockwise: body rate about z up > 0
    assert np.allclose(poses[1:, 1:4], 0.0, atol=0.02)  # wings level, pitch about trim, heading east
    # the ground velocity is the one the states report as V and gamma, exactly (math's hypot, as the FDM wrapper:
    # numpy's may differ in the last bit)
    assert [math.hypot(vn, ve) for ve, vn in poses[:, 7:9]] == cubs.states[:, 2].tolist()
    assert [math.atan2(vn, ve) for ve, vn in poses[:, 7:9]] == cubs.states[:, 3].tolist()
    # the nose points where the aircraft goes, within the angle of attack and sideslip (a few degrees)
    for pose, state in zip(poses, cubs.states):
        nose = _rotation(*pose[1:4])[:, 0]
        v = np.array([pose[7], pose[8], pose[9]]) / np.linalg.norm(pose[7:10])
        assert math.degrees(math.acos(float(np.clip(nose @ v, -1.0, 1.0)))) < 8.0, (pose, state)


def test_a_jsbsim_scenario_s_series_without_poses_is_not_written_as_a_bag(tmp_path: Path) -> None:
    """A 6-DOF truth's messages carry its pose: a series that has none (a point-mass run, or one made by hand) is
    refused for a jsbsim scenario in one line, and no bag is left (run_scenario's own Cub series have their poses:
    test_bag_series.py writes and reads one)."""
    import dataclasses

    from nmpc_formation.bag import series_to_bag
    from nmpc_formation.bag.errors import BagError
    from nmpc_formation.core.simulator import run_scenario

    sc = load_scenario(ROOT / "config" / "scenarios" / "paper_jsbsim.yaml")
    point = dataclasses.replace(sc, duration=0.2, truth=dataclasses.replace(sc.truth, model="point_mass"))
    series = run_scenario(point, "nmpcf")
    assert series.poses is None
    with pytest.raises(BagError, match="flies truth.model jsbsim: its truth messages carry the aircraft's pose, which "
                                       "this series does not hold"):
        series_to_bag(series, sc, "", tmp_path / "bag")
    assert not (tmp_path / "bag").exists()


def test_the_launcher_finds_the_simulators_flight_failure_line(tmp_path: Path) -> None:
    from nmpc_formation.launch.run import _flight_failure

    log = tmp_path / "simulator.log"
    log.write_text("[INFO] [1.0] [simulator]: every node ready after 1.37 s\n"
                   f"[ERROR] [2.0] [simulator]: {FLIGHT_FAILED}truth: leader (J3Cub) hit the ground (altitude 1.6 m)"
                   " at t = 5.10 s\n", encoding="utf-8")
    assert _flight_failure(log) == f"{FLIGHT_FAILED}truth: leader (J3Cub) hit the ground (altitude 1.6 m) at t = 5.10 s"
    log.write_text("[INFO] [1.0] [simulator]: done\n", encoding="utf-8")
    assert _flight_failure(log) == ""
    assert _flight_failure(tmp_path / "none.log") == ""
