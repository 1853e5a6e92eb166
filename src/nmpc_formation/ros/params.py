"""Node parameters, declared once and read into frozen dataclasses; every bad value is one clear line.

Each parameter's default, description and bounds are in ``core/node_params.py``; ``config/ros/<node>.yaml``
gives the same defaults (test/unit/test_node_params.py keeps them equal).
``ParamError`` names the parameter, the value and what is allowed; the nodes print it and exit 2.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from ..core.errors import FormationError
from ..core.node_params import FOLLOWER, LEADER, SENSOR_EMULATOR, SIMULATOR, TIMINGS, VIZ, Param, table
from ..core.scenario import Scenario, load_scenario
from ..interfaces import topics

__all__ = ["ParamError", "TIMINGS", "SimulatorParams", "LeaderParams", "FollowerParams", "SensorEmulatorParams",
           "read_simulator", "read_leader", "read_follower", "read_sensor_emulator", "comm_failure_time", "VizParams",
           "read_viz"]

class ParamError(FormationError, ValueError):
    """A node parameter is invalid; the message names the parameter, its value and what is allowed."""


_RCLPY_OWN = ("use_sim_time", "start_type_description_service")
"""Parameters rclpy declares on every node itself."""


class _Reader:
    """Declares one node's parameters (``core.node_params``) with dynamic typing, refusing bad ones in one line."""

    def __init__(self, node: Node, params: tuple[Param, ...]) -> None:
        self.node = node
        self.params = table(params)
        self.declared: list[str] = []

    def _raw(self, p: Param) -> Any:
        desc = ParameterDescriptor(description=p.doc, dynamic_typing=True)
        self.declared.append(p.name)
        return self.node.declare_parameter(p.name, p.default, desc).value

    @staticmethod
    def fail(name: str, value: Any, allowed: str) -> NoReturn:
        msg = f"parameter '{name}' = {value!r}: must be {allowed}"
        raise ParamError(msg)

    def string(self, name: str, choices: tuple[str, ...] | None = None) -> str:
        """A string parameter; choices, when given, replace the table's (names known from the scenario)."""
        p = self.params[name]
        choices = p.choices if choices is None else choices
        v = self._raw(p)
        if not isinstance(v, str):
            self.fail(name, v, "a string" + (f" in {', '.join(choices)}" if choices else ""))
        if p.required and not v:
            self.fail(name, v, "set (" + p.doc + ")")
        if choices is not None and v not in choices:
            self.fail(name, v, f"one of {', '.join(choices)}")
        return v

    def number(self, name: str) -> float:
        p = self.params[name]
        v = self._raw(p)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(float(v)) or (
                p.check is not None and not p.check(float(v))):
            self.fail(name, v, p.allowed)
        return float(v)

    def integer(self, name: str) -> int:
        p = self.params[name]
        v = self._raw(p)
        if isinstance(v, bool) or not isinstance(v, int) or (p.check is not None and not p.check(v)):
            self.fail(name, v, p.allowed)
        return int(v)

    def boolean(self, name: str) -> bool:
        v = self._raw(self.params[name])
        if not isinstance(v, bool):
            self.fail(name, v, "true or false")
        return bool(v)

    def names(self, name: str) -> tuple[str, ...]:
        """A list of node names; the empty ones are dropped ([''] is ROS's way to give an empty list)."""
        v = self._raw(self.params[name])
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.fail(name, v, "a list of node names")
        return tuple(x for x in v if x)

    def report_path(self, name: str) -> str:
        """A path this node will write at the end: refused now if its folder cannot be made or written."""
        v = self.string(name)
        if v:
            parent = Path(v).resolve().parent
            try:
                parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                self.fail(name, v, f"a path whose folder can be created ({exc.strerror or exc})")
            if Path(v).is_dir() or not os.access(parent, os.W_OK):
                self.fail(name, v, "a writable file path")
        return v

    def finish(self) -> None:
        """Refuse a parameter given to the node (-p, params file) that it does not declare (a typo)."""
        undeclared = self.params.keys() - set(self.declared)
        if undeclared:  # a parameter of the table that read_<node> forgot: a bug here, not in the input
            msg = f"parameters {sorted(undeclared)} of {self.node.get_name()} were never read"
            raise AssertionError(msg)
        given = self.node._parameter_overrides  # noqa: SLF001 - rclpy has no public view of the overrides
        extra = sorted(n for n in given if not self.node.has_parameter(n))
        if extra:
            msg = (f"parameter '{extra[0]}' is unknown to {self.node.get_name()}: the parameters are "
                   f"{', '.join(sorted(self.declared))}")
            raise ParamError(msg)

    def scenario(self) -> tuple[str, Scenario]:
        path = self.string("scenario")
        return path, load_scenario(path)


def comm_failure_time(sc: Scenario, value: float) -> float | None:
    """The radio failure time [s]: value < 0 means the scenario's, +inf means never."""
    if value < 0:
        return sc.comm_failure_at
    return None if math.isinf(value) else value


@dataclass(frozen=True)
class SimulatorParams:
    scenario_path: str
    scenario: Scenario
    timing: str
    """'lockstep' (advance when every command of the step arrived) or 'realtime' (wall timer at dt)."""
    command_hold_s: float
    """A vehicle whose commands stop keeps its last one this long [s, simulated], then flies straight."""
    command_timeout_s: float
    """Lockstep: wall time [s] to wait for a missing command before holding the last one."""
    silent_wait_s: float
    """Lockstep: wall time [s] per step to wait for a silent vehicle that still sends (late) commands."""
    ready_timeout_s: float
    """Wall time [s] to wait for every node to report ready before giving up (exit 1)."""
    settle_s: float
    """Wall time [s] between 'all ready' and step 0 (lets the last DDS matches complete)."""
    report_path: str
    """Where to write the final states and applied commands (.npz); '' for none."""
    wait_for: tuple[str, ...]
    """Node names that must report ready on /diagnostics; empty: leader, sensor_emulator, every follower."""
    realtime_factor: float
    """Realtime: simulated seconds per wall second (1 = real time)."""
    lockstep_pace: float
    """Lockstep: at most this many simulated seconds per wall second (0: as fast as every command arrives)."""
    deadline_s: float
    """A command that arrives later than this [s, wall] after its step's truth was published is late (core
    ``step_latency``); the parameter's 0 means dt / realtime_factor, one step of wall time."""
    executor: str
    """'events': rclpy's EventsExecutor (ros.run.spin_events); 'single': the SingleThreadedExecutor."""


def read_simulator(node: Node) -> SimulatorParams:
    r = _Reader(node, SIMULATOR)
    path, sc = r.scenario()
    wait = r.names("wait_for")
    factor, deadline = r.number("realtime_factor"), r.number("deadline_s")
    out = SimulatorParams(
        scenario_path=path, scenario=sc, timing=r.string("timing"),
        command_hold_s=r.number("command_hold_s"), command_timeout_s=r.number("command_timeout_s"),
        silent_wait_s=r.number("silent_wait_s"), ready_timeout_s=r.number("ready_timeout_s"),
        settle_s=r.number("settle_s"),
        report_path=r.report_path("report_path"), wait_for=wait, realtime_factor=factor,
        lockstep_pace=r.number("lockstep_pace"),
        deadline_s=deadline if deadline > 0 else sc.controller.dt / factor, executor=r.string("executor"))
    r.finish()
    return out


@dataclass(frozen=True)
class LeaderParams:
    scenario_path: str
    scenario: Scenario
    timing: str
    intent_enabled: bool
    """Publish the intent at all (False: --no-intent). Switchable at runtime by the SetBool service."""
    comm_failure_at: float | None
    """From this simulated time [s] on, no intent is sent (None: never)."""
    report_path: str = ""
    """Where to write the final counts (JSON: what it refused, per input and reason) at exit; '' for none."""
    slot_min_interval_s: float = 10.0
    """Minimum simulated time [s] between the effective times of accepted formation changes (core ChangeRate)."""
    sensor_grace_s: float = 1.0
    """leader.safety_filter, lockstep: wall time [s] a step's sensors may take after the first came, then it flies
    on what is there (ros.leader_sensing)."""


def read_leader(node: Node) -> LeaderParams:
    r = _Reader(node, LEADER)
    path, sc = r.scenario()
    out = LeaderParams(
        scenario_path=path, scenario=sc, timing=r.string("timing"), intent_enabled=r.boolean("intent_enabled"),
        comm_failure_at=comm_failure_time(sc, r.number("comm_failure_at_s")), report_path=r.report_path("report_path"),
        slot_min_interval_s=r.number("slot_min_interval_s"), sensor_grace_s=r.number("sensor_grace_s"))
    r.finish()
    return out


@dataclass(frozen=True)
class FollowerParams:
    scenario_path: str
    scenario: Scenario
    timing: str
    name: str
    """Vehicle this process flies (its sensor and command topics): parameter 'name' or its namespace's last part."""
    team: str
    """The team's namespace ('' = root): where the other vehicles' topics and /clock are."""
    slot: str
    """Follower whose formation slots (scenario missions) it flies; normally its own name."""
    mode: str
    """auto | nmpcf | nmpcf-m | nmpcf-zero (core FollowerController modes)."""
    communication: bool
    """Subscribe to the others' intents and publish its own (False: no radio at all)."""
    comm_failure_at: float | None
    """From this simulated time [s] on, its own intent is not delivered (None: never)."""
    intent_timeout_s: float
    """Realtime: an intent older than this [s, simulated] is stale; the link is then lost."""
    intent_grace_s: float
    """Lockstep: wall time [s] to wait for an expected intent before declaring the link lost."""
    publish_plan: bool
    """Publish the plan on <name>/plan every step, radio or not (for the live view)."""
    sensor_grace_s: float
    """Lockstep: wall time [s] from a step's start to wait for its valid sensors before it is a dropout."""
    diagnostics_period_s: float
    """Simulated time [s] between two /diagnostics statuses; a change of level, message or mode is published at
    once, and the last step always (0: every step)."""
    trigger: str
    """Realtime: 'arrival' solves when a step's sensors are in; 'timer' on a free-running wall timer at dt."""
    executor: str
    """'events': rclpy's EventsExecutor, /clock read by hand (ros.polled_reader); 'single': SingleThreadedExecutor."""
    report_path: str
    """Where to write the final JSON summary (stats, switches, latency); '' for none."""
    max_range_m: float
    """A range measurement beyond this [m] is refused (that row only); at least the scenario's sensor range."""
    max_speed_mps: float
    """An own speed |V| beyond this [m/s] is refused."""


def read_follower(node: Node) -> FollowerParams:
    r = _Reader(node, FOLLOWER)
    path, sc = r.scenario()
    names = tuple(f.name for f in sc.followers)
    try:
        name, team = topics.follower_identity(node.get_namespace(), r.string("name"))
    except ValueError as exc:
        raise ParamError(str(exc)) from None
    if name not in names:
        r.fail("name", name, f"one of {', '.join(names)} (the scenario's followers)")
    slot = r.string("slot", ("",) + names) or name
    mode = r.string("mode")
    out = FollowerParams(
        scenario_path=path, scenario=sc, timing=r.string("timing"), name=name, team=team, slot=slot, mode=mode,
        communication=r.boolean("communication"), comm_failure_at=comm_failure_time(sc, r.number("comm_failure_at_s")),
        intent_timeout_s=r.number("intent_timeout_s"), intent_grace_s=r.number("intent_grace_s"),
        publish_plan=r.boolean("publish_plan"),
        sensor_grace_s=r.number("sensor_grace_s"), diagnostics_period_s=r.number("diagnostics_period_s"),
        trigger=r.string("trigger"), executor=r.string("executor"), report_path=r.report_path("report_path"),
        max_range_m=r.number("max_range_m"), max_speed_mps=r.number("max_speed_mps"))
    if out.max_range_m < sc.sensors.max_range:
        r.fail("max_range_m", out.max_range_m, f">= the scenario's sensors.max_range_m ({sc.sensors.max_range:g} m), "
               "or the follower refuses what its sensor measures")
    r.finish()
    return out


@dataclass(frozen=True)
class SensorEmulatorParams:
    scenario_path: str
    scenario: Scenario
    timing: str
    seed: int
    """Noise seed; the scenario's when -1."""
    report_path: str = ""
    """Where to write the final counts (JSON: what it refused, per input and reason) at exit; '' for none."""
    executor: str = "events"
    """'events': rclpy's EventsExecutor, truth read by hand (ros.polled_reader); 'single': SingleThreadedExecutor."""
    publish_order: tuple[str, ...] = ()
    """Every follower once, in the order its sensors are written each step (() = the scenario's)."""


def read_sensor_emulator(node: Node) -> SensorEmulatorParams:
    r = _Reader(node, SENSOR_EMULATOR)
    path, sc = r.scenario()
    seed = r.integer("seed")
    order = r.names("publish_order")
    followers = [f.name for f in sc.followers]
    if order and sorted(order) != sorted(followers):
        r.fail("publish_order", list(order), f"every follower of the scenario once ({', '.join(followers)}) or ['']")
    out = SensorEmulatorParams(scenario_path=path, scenario=sc, timing=r.string("timing"),
                               seed=sc.seed if seed < 0 else seed, report_path=r.report_path("report_path"),
                               executor=r.string("executor"), publish_order=order)
    r.finish()
    return out


@dataclass(frozen=True)
class VizParams:
    scenario_path: str
    scenario: Scenario
    rate_hz: float
    """Scene publications per wall second."""
    trail_every: int
    """Steps between two poses of a vehicle's nav_msgs/Path."""
    collision_radius_m: float
    """Radius of the R_c circles [m] (the scenario's when the parameter is -1)."""
    tf: bool
    """Publish /tf (when tf2_msgs is importable)."""
    foxglove: bool
    """Also serve the scene on the Foxglove WebSocket protocol."""
    foxglove_host: str
    foxglove_port: int
    """0: any free port."""


def read_viz(node: Node) -> VizParams:
    r = _Reader(node, VIZ)
    path, sc = r.scenario()
    radius = r.number("collision_radius_m")
    out = VizParams(scenario_path=path, scenario=sc, rate_hz=r.number("rate_hz"), trail_every=r.integer("trail_every"),
                    collision_radius_m=sc.controller.collision_radius if radius < 0 else radius, tf=r.boolean("tf"),
                    foxglove=r.boolean("foxglove"), foxglove_host=r.string("foxglove_host"),
                    foxglove_port=r.integer("foxglove_port"))
    r.finish()
    return out
