"""One follower node under test in a closed loop with an in-process world, step by step (lockstep).

The harness is the rest of the system for one follower process: it owns the truth, flies the leader
and the other followers in-process (core ``LeaderGuidance`` / ``FollowerController``), publishes the
follower's nav and polar sensors, the others' intents and /clock exactly as the simulator, sensor
emulator, leader and follower nodes would, and applies the follower's cmd_accel. Done in the order of
``core.simulator.run_scenario``, so a fault-free run gives the same commands bit for bit; a hook per step
may publish anything else on those topics (bad messages, a rogue's intents) with the same publishers.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nmpc_formation.core.follower import Intent
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import make_followers
from nmpc_formation.core.step_inputs import intent_step
from nmpc_formation.core.world import LeaderGuidance, SensorEmulator, TeamTruth, canonical_states, yaw_to_quaternion
from nmpc_formation.interfaces import topics
from nmpc_formation.launch import NodeProcess, params_file, stop_all
from nmpc_formation.ros import convert, qos

from .system import python_module

__all__ = ["FollowerHarness", "HarnessResult"]

Hook = Callable[["FollowerHarness", int], None]


@dataclass
class HarnessResult:
    states: np.ndarray
    """(K+1, V, 4) true states."""
    commands: np.ndarray
    """(K, V, 2) applied commands (the node's for the follower under test)."""
    diag: dict[int, dict[str, str]]
    """The node's /diagnostics values by step."""
    report: dict[str, Any]
    """The node's final JSON report."""


class FollowerHarness:
    """``name`` flies as a real follower process; everything else in this process. Use as a context manager."""

    def __init__(self, scenario_path: str, name: str, run_dir: Path, env: dict[str, str], mode: str = "auto",
                 params: dict[str, str] | None = None) -> None:
        self.sc = load_scenario(scenario_path)
        self.scenario_path = scenario_path
        self.name = name
        self.dt = self.sc.controller.dt
        self.run_dir = run_dir
        self.env = env
        self.mode = mode
        self.names = self.sc.names
        self.index = self.names.index(name)
        self.others_of = {f.name: tuple(n for n in self.names if n != f.name) for f in self.sc.followers}
        self.report_path = run_dir / f"follower_{name}.json"
        argv = python_module("nmpc_formation.ros.follower_node", "--ros-args", "--params-file",
                             str(params_file("follower.yaml")), "-r", f"__ns:=/{name}",
                             "-p", f"scenario:={scenario_path}", "-p", f"name:={name}", "-p", f"mode:={mode}",
                             "-p", f"report_path:={self.report_path}")
        for k, v in (params or {}).items():
            argv += ["-p", f"{k}:={v}"]
        self.proc = NodeProcess(f"follower {name}", argv, run_dir / f"follower_{name}.log")
        self.context: rclpy.Context | None = None

    # --- setup ---------------------------------------------------------------------------------------
    def __enter__(self) -> FollowerHarness:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.report_path.unlink(missing_ok=True)
        self.proc.start(self.env)
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, domain_id=int(self.env["ROS_DOMAIN_ID"]))
        n = self.node = Node("fault_harness", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(n)
        me = self.name
        self.pub_nav = n.create_publisher(Odometry, topics.nav(me), qos.sensor(True))
        self.pub_polar = n.create_publisher(JointState, topics.polar(me), qos.sensor(True))
        self.pub_clock = n.create_publisher(Clock, topics.CLOCK, qos.CLOCK)
        self.pub_intent = {o: n.create_publisher(MultiDOFJointTrajectory, topics.intent(o), qos.INTENT)
                           for o in self.others_of[me]}
        self.cmds: dict[int, np.ndarray] = {}
        self.node_intents: dict[int, Intent] = {}
        self.diag: dict[int, dict[str, str]] = {}
        n.create_subscription(AccelStamped, topics.cmd_accel(me), self._on_cmd, qos.COMMAND)
        n.create_subscription(MultiDOFJointTrajectory, topics.intent(me), self._on_intent, qos.INTENT)
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.DIAGNOSTICS)
        return self

    def __exit__(self, *exc: object) -> None:
        stop_all([self.proc])
        if self.context is not None:
            self.executor.shutdown()
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.context)
            self.context = None

    def _on_cmd(self, msg: AccelStamped) -> None:
        # read raw, not through the validating decoder: a NaN command must be seen, not refused
        k = convert.step_of(msg.header.stamp, self.dt)
        self.cmds[k] = np.array([msg.accel.linear.x, msg.accel.linear.y])

    def _on_intent(self, msg: MultiDOFJointTrajectory) -> None:
        k, intent = convert.intent_from_msg(msg, self.name, self.dt, 1e9)
        self.node_intents[k] = intent

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == f"/{self.name}/follower":
                vals = {kv.key: kv.value for kv in st.values}
                self.diag[int(vals.get("step", "-1"))] = vals

    def spin_until(self, cond: Callable[[], bool], timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if self.proc.returncode is not None:
                msg = f"follower exited ({self.proc.returncode}) while waiting for {what}:\n{self.proc.tail(15)}"
                raise RuntimeError(msg)
            if time.monotonic() > end:
                msg = f"timed out after {timeout} s waiting for {what}; follower log:\n{self.proc.tail(15)}"
                raise TimeoutError(msg)
            self.executor.spin_once(timeout_sec=0.02)

    def wait_ready(self, timeout: float = 30.0) -> None:
        """Until the node says it is connected (its ready flag) and our ends are matched."""
        pubs = [self.pub_nav, self.pub_polar, self.pub_clock, *self.pub_intent.values()]
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs)
                        and self.diag.get(-1, {}).get("ready") == "true", timeout, "the follower to be ready")

    # --- the loop ------------------------------------------------------------------------------------
    def run(self, steps: int | None = None, before: Hook | None = None, step_timeout: float = 15.0,
            communication: Callable[[int], bool] | None = None, after_intents: Hook | None = None,
            send_nav: Callable[[int], bool] | None = None,
            edit_polar: Callable[[int, np.ndarray], np.ndarray | None] | None = None) -> HarnessResult:
        """Fly ``steps`` steps (default: the scenario's); ``before(h, k)`` runs before step k's good messages,
        ``after_intents(h, k)`` after its good intents and /clock, before its sensors. ``send_nav(k)`` False
        withholds the follower's nav message of step k; ``edit_polar(k, polar)`` returns the polar array to
        send instead of the measured one (M, 4), or None to withhold it (a lost message)."""
        sc, dt = self.sc, self.dt
        steps = sc.steps if steps is None else steps
        self.wait_ready()
        truth = TeamTruth.from_scenario(sc)
        leader = LeaderGuidance(sc.leader_profile, dt, sc.controller.horizon)
        sensors = SensorEmulator(sc.sensors, sc.seed)
        ctl = {c.config.name: c for c in make_followers(sc, self.mode)}
        v = len(self.names)
        states = np.empty((steps + 1, v, 4))
        commands = np.empty((steps, v, 2))
        states[0] = truth.states
        prev: dict[str, Intent] = {}
        for k in range(steps):
            t = truth.t
            comm = communication(k) if communication is not None else True
            leader_intent = leader.intent(t)
            cmd = np.empty((v, 2))
            cmd[0] = leader.command(t)
            # what the node would get from the leader and the other followers' processes
            if before is not None:
                before(self, k)
            if comm:
                self.pub_intent[self.names[0]].publish(
                    convert.intent_to_msg(self.names[0], intent_step(k, True), dt, leader_intent.accel))
                for o, it in prev.items():
                    if o != self.name and o in self.pub_intent:
                        self.pub_intent[o].publish(convert.intent_to_msg(o, intent_step(k, False), dt, it.accel))
            clock = Clock()
            clock.clock = convert.stamp_of(k, dt)
            self.pub_clock.publish(clock)
            if after_intents is not None:
                after_intents(self, k)
            meas_all = sensors.measure_all(t, canonical_states(truth.states))
            new: dict[str, Intent] = {}
            for i, (f, meas) in enumerate(zip(sc.followers, meas_all), start=1):
                if f.name == self.name:
                    if send_nav is None or send_nav(k):
                        self.pub_nav.publish(convert.nav_to_msg(f.name, k, dt, float(meas.own[0]),
                                                                yaw_to_quaternion(float(truth.states[i, 3]))))
                    polar = meas.polar if edit_polar is None else edit_polar(k, meas.polar.copy())
                    if polar is not None:
                        self.pub_polar.publish(convert.polar_to_msg(k, dt, self.others_of[f.name], polar))
                    continue
                intents = dict(prev) if comm else {}
                if comm:
                    intents[self.names[0]] = leader_intent
                mine = {n: it for n, it in intents.items() if n != f.name}
                rho_d, theta_d = sc.mission_at(t).slots[f.name]
                out = ctl[f.name].step(meas, rho_d, theta_d, mine)
                cmd[i] = out.command
                new[f.name] = out.intent
            self.spin_until(lambda: k in self.cmds and k in self.node_intents, step_timeout,
                            f"the command and intent of step {k}")
            cmd[self.index] = self.cmds[k]
            new[self.name] = self.node_intents[k]
            prev = new
            commands[k] = cmd
            truth.step(cmd)
            states[k + 1] = truth.states
        last = steps - 1
        self.spin_until(lambda: last in self.diag, 10.0, "the diagnostics of the last step")
        report: dict[str, Any] = {}
        if steps == sc.steps:
            import json
            self.spin_until(self.report_path.exists, 10.0, "the follower's report")
            report = json.loads(self.report_path.read_text(encoding="utf-8"))
        return HarnessResult(states=states, commands=commands, diag=dict(self.diag), report=report)
