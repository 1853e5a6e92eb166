"""Node parameters, declared once and read into frozen dataclasses; every bad value is one clear line.

The defaults live in ``config/ros/<node>.yaml``; the values below only apply without a params file.
``ParamError`` names the parameter, the value and what is allowed; the nodes print it and exit 2.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from ..core.errors import FormationError
from ..core.follower import MODES
from ..core.scenario import Scenario, load_scenario

__all__ = ["ParamError", "TIMINGS", "SimulatorParams", "LeaderParams", "FollowerParams", "SensorEmulatorParams",
           "read_simulator", "read_leader", "read_follower", "read_sensor_emulator", "comm_failure_time"]

TIMINGS = ("lockstep", "realtime")


class ParamError(FormationError, ValueError):
    """A node parameter is invalid; the message names the parameter, its value and what is allowed."""


_RCLPY_OWN = ("use_sim_time", "start_type_description_service")
"""Parameters rclpy declares on every node itself."""


class _Reader:
    """Declares parameters with dynamic typing and converts them, refusing bad ones with one line."""

    def __init__(self, node: Node) -> None:
        self.node = node

    def _raw(self, name: str, default: Any, doc: str) -> Any:
        desc = ParameterDescriptor(description=doc, dynamic_typing=True)
        return self.node.declare_parameter(name, default, desc).value

    @staticmethod
    def fail(name: str, value: Any, allowed: str) -> None:
        msg = f"parameter '{name}' = {value!r}: must be {allowed}"
        raise ParamError(msg)

    def string(self, name: str, default: str, doc: str, choices: tuple[str, ...] | None = None,
               required: bool = False) -> str:
        v = self._raw(name, default, doc)
        if not isinstance(v, str):
            self.fail(name, v, "a string" + (f" in {', '.join(choices)}" if choices else ""))
        if required and not v:
            self.fail(name, v, "set (" + doc + ")")
        if choices is not None and v not in choices:
            self.fail(name, v, f"one of {', '.join(choices)}")
        return v

    def number(self, name: str, default: float, doc: str, check: Callable[[float], bool], allowed: str) -> float:
        v = self._raw(name, default, doc)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(float(v)) or not check(float(v)):
            self.fail(name, v, allowed)
        return float(v)

    def integer(self, name: str, default: int, doc: str, check: Callable[[int], bool], allowed: str) -> int:
        v = self._raw(name, default, doc)
        if isinstance(v, bool) or not isinstance(v, int) or not check(v):
            self.fail(name, v, allowed)
        return int(v)

    def boolean(self, name: str, default: bool, doc: str) -> bool:
        v = self._raw(name, default, doc)
        if not isinstance(v, bool):
            self.fail(name, v, "true or false")
        return bool(v)

    def report_path(self, name: str, doc: str) -> str:
        """A path this node will write at the end: refused now if its folder cannot be made or written."""
        v = self.string(name, "", doc)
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
        declared = set(self.node._parameters)  # noqa: SLF001 - rclpy keeps them there
        extra = sorted(set(self.node._parameter_overrides) - declared)  # noqa: SLF001
        if extra:
            msg = (f"parameter '{extra[0]}' is unknown to {self.node.get_name()}: the parameters are "
                   f"{', '.join(sorted(n for n in declared if n not in _RCLPY_OWN))}")
            raise ParamError(msg)

    def scenario(self) -> tuple[str, Scenario]:
        path = self.string("scenario", "", "path of the scenario YAML file", required=True)
        return path, load_scenario(path)


def comm_failure_time(sc: Scenario, value: float) -> float | None:
    """The radio failure time [s]: value < 0 means the scenario's, +inf means never."""
    if value < 0:
        return sc.comm_failure_at
    return None if math.isinf(value) else value


_POS = (lambda v: 0 < v < math.inf, "a number > 0")
_NONNEG = (lambda v: 0 <= v < math.inf, "a number >= 0")
_FAIL = (lambda v: v >= 0 or v == -1.0, "a time >= 0 s, .inf (never) or -1 (the scenario's)")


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


def read_simulator(node: Node) -> SimulatorParams:
    r = _Reader(node)
    path, sc = r.scenario()
    wait_raw = r._raw("wait_for", [""], "node names to wait for; [''] for the default set")
    if not isinstance(wait_raw, list) or not all(isinstance(x, str) for x in wait_raw):
        r.fail("wait_for", wait_raw, "a list of node names")
    wait = tuple(x for x in wait_raw if x)
    out = SimulatorParams(
        scenario_path=path, scenario=sc,
        timing=r.string("timing", "lockstep", "lockstep or realtime", TIMINGS),
        command_hold_s=r.number("command_hold_s", 0.5, "hold time of a stopped command [s]", *_NONNEG),
        command_timeout_s=r.number("command_timeout_s", 5.0, "lockstep wall wait for a command [s]", *_POS),
        ready_timeout_s=r.number("ready_timeout_s", 30.0, "wall wait for all nodes ready [s]", *_POS),
        settle_s=r.number("settle_s", 3.0, "wall pause after all ready [s]", *_NONNEG),
        report_path=r.report_path("report_path", "final report .npz path"),
        wait_for=wait,
        realtime_factor=r.number("realtime_factor", 1.0, "simulated s per wall s", *_POS))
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


def read_leader(node: Node) -> LeaderParams:
    r = _Reader(node)
    path, sc = r.scenario()
    out = LeaderParams(
        scenario_path=path, scenario=sc,
        timing=r.string("timing", "lockstep", "lockstep or realtime", TIMINGS),
        intent_enabled=r.boolean("intent_enabled", True, "publish the intent"),
        comm_failure_at=comm_failure_time(sc, r.number("comm_failure_at_s", -1.0, "radio failure time [s]", *_FAIL)),
        report_path=r.report_path("report_path", "final counts JSON path"))
    r.finish()
    return out


@dataclass(frozen=True)
class FollowerParams:
    scenario_path: str
    scenario: Scenario
    timing: str
    name: str
    """Vehicle this process flies (its sensor and command topics)."""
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
    sensor_grace_s: float
    """Lockstep: wall time [s] from a step's start to wait for its valid sensors before it is a dropout."""
    deadline_s: float
    """Realtime: a command later than this [s] after its measurement's stamp is a missed deadline."""
    trigger: str
    """Realtime: 'arrival' solves when a step's sensors are in; 'timer' on a free-running wall timer at dt."""
    report_path: str
    """Where to write the final JSON summary (stats, switches, latency); '' for none."""
    max_range_m: float
    """A range measurement beyond this [m] is refused (that row only); at least the scenario's sensor range."""
    max_speed_mps: float
    """An own speed |V| beyond this [m/s] is refused."""


def read_follower(node: Node) -> FollowerParams:
    r = _Reader(node)
    path, sc = r.scenario()
    names = tuple(f.name for f in sc.followers)
    name = r.string("name", "", "follower vehicle name", names, required=True)
    slot = r.string("slot", "", "follower whose slots to fly ('' = name)", ("",) + names) or name
    mode = r.string("mode", "auto", "information mode", MODES)
    deadline = r.number("deadline_s", 0.0, "realtime deadline [s] (0 = dt)", *_NONNEG)
    out = FollowerParams(
        scenario_path=path, scenario=sc,
        timing=r.string("timing", "lockstep", "lockstep or realtime", TIMINGS),
        name=name, slot=slot, mode=mode,
        communication=r.boolean("communication", True, "use the radio link"),
        comm_failure_at=comm_failure_time(sc, r.number("comm_failure_at_s", -1.0, "radio failure time [s]", *_FAIL)),
        intent_timeout_s=r.number("intent_timeout_s", 0.35, "realtime intent staleness [s]", *_POS),
        intent_grace_s=r.number("intent_grace_s", 1.0, "lockstep wall wait for an intent [s]", *_POS),
        sensor_grace_s=r.number("sensor_grace_s", 1.0, "lockstep wall wait for a step's sensors [s]", *_POS),
        deadline_s=deadline if deadline > 0 else sc.controller.dt,
        trigger=r.string("trigger", "arrival", "realtime solve trigger", ("arrival", "timer")),
        report_path=r.report_path("report_path", "final JSON report path"),
        max_range_m=r.number("max_range_m", 10000.0, "sensor range limit [m]", *_POS),
        max_speed_mps=r.number("max_speed_mps", 200.0, "own speed limit [m/s]", *_POS))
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


def read_sensor_emulator(node: Node) -> SensorEmulatorParams:
    r = _Reader(node)
    path, sc = r.scenario()
    seed = r.integer("seed", -1, "noise seed (-1 = scenario's)", lambda v: v >= -1, "an integer >= 0 or -1")
    out = SensorEmulatorParams(scenario_path=path, scenario=sc,
                               timing=r.string("timing", "lockstep", "lockstep or realtime", TIMINGS),
                               seed=sc.seed if seed < 0 else seed,
                               report_path=r.report_path("report_path", "final counts JSON path"))
    r.finish()
    return out
