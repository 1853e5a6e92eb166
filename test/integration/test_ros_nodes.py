"""Nodes as real processes in an isolated DDS domain: the follower's graph, malformed inputs, the
simulator's command hold, one-line parameter errors. Values asserted, never timing."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import make_followers
from nmpc_formation.core.world import SensorEmulator, TeamTruth, canonical_states
from nmpc_formation.launch import (
    NodeProcess,
    node_commands,
    ros_env,
    stop_all,
    truncate_scenario,
)
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")



class Probe:
    """An rclpy node of the test in the run's domain (own context), spun on demand."""

    def __init__(self, dom: int, name: str = "test_probe") -> None:
        import rclpy

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=dom)
        self.node = rclpy.create_node(name, context=self.ctx)
        from rclpy.executors import SingleThreadedExecutor

        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def spin_until(self, cond: Callable[[], bool], timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            self.ex.spin_once(timeout_sec=0.05)
        return cond()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def _start(cmds: list[tuple[str, list[str]]], dom: int, log_dir: Path) -> list[NodeProcess]:
    procs = []
    for name, argv in cmds:
        p = NodeProcess(name, argv, log_dir / f"{name.replace(' ', '_')}.log")
        p.start(ros_env(dom))
        procs.append(p)
    return procs


@pytest.mark.parametrize("intents", [True, False], ids=["radio", "no-intent"])
def test_followers_subscribe_only_to_their_sensors_intents_and_clock(domain_id: int, tmp_path: Path,
                                                                     intents: bool) -> None:
    sc = load_scenario(PAPER)
    procs = _start(node_commands(PAPER, sc, "auto", False, not intents, None, tmp_path), domain_id, tmp_path)
    probe = Probe(domain_id)
    try:
        for f, other in (("F1", "F2"), ("F2", "F1")):
            want = {f"/{f}/sensors/nav": "nav_msgs/msg/Odometry", f"/{f}/sensors/polar": "sensor_msgs/msg/JointState",
                    "/clock": "rosgraph_msgs/msg/Clock"}
            if intents:
                want.update({"/leader/intent": "trajectory_msgs/msg/MultiDOFJointTrajectory",
                             f"/{other}/intent": "trajectory_msgs/msg/MultiDOFJointTrajectory",
                             "/leader/slots": "sensor_msgs/msg/JointState",  # the slot requests it relays
                             # ... and the leader's status, which announces each relay: a relay it did not announce
                             # is not flown (issue 25; docs/security.md). Read raw, the leader's status only
                             "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"})

            def subs(f: str = f) -> dict[str, str]:
                try:
                    got = probe.node.get_subscriber_names_and_types_by_node("follower", f"/{f}")
                except Exception:  # noqa: BLE001 - the node is not discovered yet
                    return {}
                return {t: types[0] for t, types in got}

            assert probe.spin_until(lambda: set(subs()) >= set(want)), subs()
            probe.spin_until(lambda: False, timeout=0.5)  # anything more would show up now
            got = subs()
            assert got == want
            assert not [t for t in got if "truth" in t]
            pubs = {t for t, _ in probe.node.get_publisher_names_and_types_by_node("follower", f"/{f}")}
            assert f"/{f}/cmd_accel" in pubs and "/diagnostics" in pubs
            assert (f"/{f}/intent" in pubs) == intents
    finally:
        probe.close()
        stop_all(procs)
    assert all(p.returncode is not None for p in procs)


def test_follower_rejects_malformed_inputs_and_still_flies(domain_id: int, tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from nmpc_formation.interfaces import topics
    from nmpc_formation.ros import convert, qos

    sc = load_scenario(PAPER)
    cmd = [sys.executable, "-m", "nmpc_formation.ros.follower_node", "--ros-args", "--params-file",
           str(ROOT / "config" / "ros" / "follower.yaml"), "-r", "__ns:=/F1", "-p", f"scenario:={PAPER}",
           "-p", "name:=F1", "-p", "mode:=nmpcf-m", "-p", "communication:=false"]
    procs = _start([("follower F1", cmd)], domain_id, tmp_path)
    probe = Probe(domain_id)
    try:
        n = probe.node
        pub_nav = n.create_publisher(Odometry, topics.nav("F1"), qos.sensor(True))
        pub_polar = n.create_publisher(JointState, topics.polar("F1"), qos.sensor(True))
        cmds: list[Any] = []
        diags: list[dict[str, str]] = []
        n.create_subscription(AccelStamped, topics.cmd_accel("F1"), cmds.append, qos.COMMAND)
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda m: diags.extend(
            {kv.key: kv.value for kv in st.values} for st in m.status if st.name == "/F1/follower"), qos.DIAGNOSTICS)
        assert probe.spin_until(lambda: pub_nav.get_subscription_count() > 0 and pub_polar.get_subscription_count() > 0
                                and bool(diags))
        # step 0 of the paper scenario, as the sensor emulator would measure it
        truth = TeamTruth.from_scenario(sc)
        canon = canonical_states(truth.states)
        meas = SensorEmulator(sc.sensors, sc.seed).measure_all(0.0, canon)[0]
        others = ("leader", "F2")
        good_nav = convert.truth_to_msg("F1", 0, sc.controller.dt, truth.states[1])
        good_nav.pose.pose.position.x = good_nav.pose.pose.position.y = 0.0
        good_polar = convert.polar_to_msg(0, sc.controller.dt, others, meas.polar)
        bad = []
        m = convert.polar_to_msg(0, sc.controller.dt, others, meas.polar)
        m.name = ["leader/range", "leader/los", "F3/range", "F3/los"]
        bad.append((pub_polar, m))
        m = convert.polar_to_msg(0, sc.controller.dt, others, meas.polar)
        m.position = [math.nan] + list(m.position[1:])
        bad.append((pub_polar, m))
        m = convert.polar_to_msg(0, sc.controller.dt, others, meas.polar)
        m.position = list(m.position[:3])
        bad.append((pub_polar, m))
        m = convert.truth_to_msg("F1", 0, sc.controller.dt, truth.states[1])
        m.header.frame_id = "map"
        bad.append((pub_nav, m))
        m = convert.truth_to_msg("F1", 0, sc.controller.dt, truth.states[1])
        m.twist.twist.linear.x = math.nan
        bad.append((pub_nav, m))
        for pub, msg in bad:
            pub.publish(msg)
        pub_nav.publish(good_nav)
        pub_polar.publish(good_polar)
        assert probe.spin_until(lambda: bool(cmds) and any(d.get("step") == "0" for d in diags))
        assert procs[0].returncode is None  # still alive
        k, got = convert.accel_from_msg(cmds[0], "F1", sc.controller.dt)
        ctl = make_followers(sc, "nmpcf-m")[0]
        rho_d, theta_d = sc.missions[0].slots["F1"]
        want = ctl.step(meas, rho_d, theta_d).command
        assert k == 0
        assert np.array_equal(got, want)
        last = [d for d in diags if d.get("step") == "0"][-1]
        assert last["rejected_inputs"] == str(len(bad))
        assert last["active_mode"] == "nmpcf-m" and last["link"] == "off"
    finally:
        probe.close()
        stop_all(procs)


def test_simulator_holds_a_stopped_command_then_flies_straight(domain_id: int, tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped
    from nav_msgs.msg import Odometry

    from nmpc_formation.interfaces import topics
    from nmpc_formation.ros import convert, qos
    from nmpc_formation.ros.common import status

    path = truncate_scenario(PAPER, 2.0, tmp_path / "short.yaml")
    sc = load_scenario(path)
    dt = sc.controller.dt
    report = tmp_path / "sim.npz"
    cmd = [sys.executable, "-m", "nmpc_formation.ros.simulator_node", "--ros-args", "--params-file",
           str(ROOT / "config" / "ros" / "simulator.yaml"), "-p", f"scenario:={path}",
           "-p", "wait_for:=['/test_driver']", "-p", "command_timeout_s:=0.5", "-p", "command_hold_s:=0.3",
           "-p", "settle_s:=0.1", "-p", f"report_path:={report}"]
    procs = _start([("simulator", cmd)], domain_id, tmp_path)
    probe = Probe(domain_id, "test_driver")
    try:
        n = probe.node
        pubs = {v: n.create_publisher(AccelStamped, topics.cmd_accel(v), qos.COMMAND) for v in sc.names}
        diag = n.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        sent = {"F2": [1.0, -2.0], "leader": [0.5, 1.0], "F1": [0.5, 1.0]}

        def on_truth(msg: Odometry) -> None:
            k = convert.step_of(msg.header.stamp, dt)
            for v in sc.names:
                if k < sc.steps and (v != "F2" or k < 5):
                    pubs[v].publish(convert.accel_to_msg(v, k, dt, np.array(sent[v])))

        subs = [n.create_subscription(Odometry, topics.truth(v), on_truth if v == "leader" else (lambda m: None),
                                      qos.STATE) for v in sc.names]
        assert subs

        def ready() -> bool:
            diag.publish(convert_diag(status("/test_driver", "test", b"\x00", "ready", {"ready": True})))
            return procs[0].returncode is not None

        def convert_diag(st: Any) -> DiagnosticArray:
            arr = DiagnosticArray()
            arr.status = [st]
            return arr

        assert probe.spin_until(ready, timeout=40.0)
        assert procs[0].returncode == 0
    finally:
        probe.close()
        stop_all(procs)
    rep = np.load(report)
    src = rep["command_source"]
    f2 = list(sc.names).index("F2")
    assert src[:, 0].tolist() == [0] * sc.steps  # the leader commanded every step
    assert src[:5, f2].tolist() == [0] * 5
    assert src[5:8, f2].tolist() == [1, 1, 1]  # held 0.3 s
    assert src[8:, f2].tolist() == [2] * (sc.steps - 8)  # then straight
    assert rep["commands"][7, f2].tolist() == sent["F2"]
    assert rep["commands"][8:, f2].tolist() == [[0.0, 0.0]] * (sc.steps - 8)


@pytest.mark.parametrize(("node", "params", "name"), [
    ("follower_node", ["name:=F1", "mode:=fast"], "mode"),
    ("follower_node", ["name:=F9"], "name"),
    ("follower_node", ["name:=F1", "intent_grace_s:=-1.0"], "intent_grace_s"),
    ("leader_node", ["timing:=sometimes"], "timing"),
    ("simulator_node", ["command_hold_s:=abc"], "command_hold_s"),
    ("sensor_emulator_node", ["seed:=1.5"], "seed"),
])
def test_bad_parameter_is_one_line_and_exit_2(domain_id: int, node: str, params: list[str], name: str) -> None:
    argv = [sys.executable, "-m", f"nmpc_formation.ros.{node}", "--ros-args", "-p", f"scenario:={PAPER}"]
    for p in params:
        argv += ["-p", p]
    res = subprocess.run(argv, env=ros_env(domain_id), capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1, res.stderr
    assert f"parameter '{name}'" in lines[0] and "must be" in lines[0]
    assert "Traceback" not in res.stderr + res.stdout


def test_unreadable_scenario_is_one_line(domain_id: int) -> None:
    res = subprocess.run([sys.executable, "-m", "nmpc_formation.ros.leader_node", "--ros-args", "-p",
                          "scenario:=/nonexistent.yaml"], env=ros_env(domain_id), capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 2
    assert res.stderr.strip() == "leader: scenario /nonexistent.yaml: cannot be read (No such file or directory)"
