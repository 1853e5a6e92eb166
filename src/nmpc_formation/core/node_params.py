"""The node parameters: each one's default, description and allowed values, written once (no rclpy).

``ros/params.py`` declares and checks every parameter through this table; ``config/ros/<node>.yaml`` gives
the same defaults (a unit test keeps them equal), so a node started with or without its params file flies
the same. A required parameter has no usable default: the node refuses to start without it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from .follower import MODES
from .slot_changes import MIN_CHANGE_INTERVAL_S

__all__ = ["Param", "TIMINGS", "TRIGGERS", "SIMULATOR", "LEADER", "FOLLOWER", "SENSOR_EMULATOR", "RECORDER", "VIZ",
           "NODES", "table"]

TIMINGS = ("lockstep", "realtime")
TRIGGERS = ("arrival", "timer")

ParamKind = Literal["string", "number", "integer", "boolean", "path", "names"]


@dataclass(frozen=True)
class Param:
    """One parameter of a node: its ROS default, what it means, and what it must be."""

    name: str
    kind: ParamKind
    default: Any
    doc: str
    check: Callable[[Any], bool] | None = None
    """numbers and integers: True when allowed."""
    allowed: str = ""
    """What the error message says the value must be (numbers and integers)."""
    choices: tuple[str, ...] | None = None
    """strings: the values allowed (None: any; the vehicle names are known only with the scenario)."""
    required: bool = False
    """True: the default (empty) is refused; the params file or -p must set it."""


def _pos(name: str, default: float, doc: str) -> Param:
    return Param(name, "number", default, doc, lambda v: 0 < v < math.inf, "a number > 0")


def _nonneg(name: str, default: float, doc: str) -> Param:
    return Param(name, "number", default, doc, lambda v: 0 <= v < math.inf, "a number >= 0")


_SCENARIO = Param("scenario", "string", "", "path of the scenario YAML file", required=True)
_TIMING = Param("timing", "string", "lockstep", "lockstep or realtime", choices=TIMINGS)
_COMM_FAILURE = Param("comm_failure_at_s", "number", -1.0, "radio failure time [s]", lambda v: v >= 0 or v == -1.0,
                      "a time >= 0 s, .inf (never) or -1 (the scenario's)")

SIMULATOR = (
    _SCENARIO,
    Param("wait_for", "names", [""], "node names to wait for; [''] for the default set"),
    _TIMING,
    _nonneg("command_hold_s", 0.5, "hold time of a stopped command [s]"),
    _pos("command_timeout_s", 5.0, "lockstep wall wait for a command [s]"),
    _nonneg("silent_wait_s", 0.5, "lockstep wall wait per step for a silent vehicle still alive [s]"),
    _pos("ready_timeout_s", 30.0, "wall wait for all nodes ready [s]"),
    _nonneg("settle_s", 0.3, "wall pause after all ready [s]"),
    Param("report_path", "path", "", "final report .npz path"),
    _pos("realtime_factor", 1.0, "simulated s per wall s"),
    _nonneg("lockstep_pace", 0.0, "lockstep: at most this many simulated s per wall s (0 = as fast as the commands)"),
    _nonneg("deadline_s", 0.0, "command deadline after its step's truth [s, wall] (0 = dt / realtime_factor)"),
    Param("executor", "string", "events", "rclpy executor: events (EventsExecutor) or single (SingleThreadedExecutor)",
          choices=("events", "single")),
)
LEADER = (
    _SCENARIO,
    _TIMING,
    Param("intent_enabled", "boolean", True, "publish the intent"),
    _COMM_FAILURE,
    Param("report_path", "path", "", "final counts JSON path"),
    _nonneg("slot_min_interval_s", MIN_CHANGE_INTERVAL_S, "sim time between accepted formation changes [s]"),
    _pos("sensor_grace_s", 1.0, "leader.safety_filter, lockstep: wall wait for a step's sensors [s]"),
)
FOLLOWER = (
    _SCENARIO,
    Param("name", "string", "", "follower vehicle name ('' = the last part of the node's namespace)"),
    Param("slot", "string", "", "follower whose slots to fly ('' = name)"),
    Param("mode", "string", "auto", "information mode", choices=MODES),
    _TIMING,
    Param("communication", "boolean", True, "use the radio link"),
    _COMM_FAILURE,
    _pos("intent_timeout_s", 0.35, "realtime intent staleness [s]"),
    _pos("intent_grace_s", 1.0, "lockstep wall wait for an intent [s]"),
    Param("publish_plan", "boolean", False, "publish the plan on <name>/plan every step, radio or not (--viz)"),
    _pos("sensor_grace_s", 1.0, "lockstep wall wait for a step's sensors [s]"),
    _nonneg("diagnostics_period_s", 1.0, "sim time between statuses, sooner on a change (0: every step) [s]"),
    Param("trigger", "string", "arrival", "realtime solve trigger", choices=TRIGGERS),
    Param("executor", "string", "events", "rclpy executor: events (EventsExecutor) or single (SingleThreadedExecutor)",
          choices=("events", "single")),
    Param("report_path", "path", "", "final JSON report path"),
    _pos("max_range_m", 10000.0, "sensor range limit [m]"),
    _pos("max_speed_mps", 200.0, "own speed limit [m/s]"),
)
SENSOR_EMULATOR = (
    _SCENARIO,
    Param("executor", "string", "events", "rclpy executor: events (EventsExecutor) or single (SingleThreadedExecutor)",
          choices=("events", "single")),
    Param("seed", "integer", -1, "noise seed (-1 = scenario's)", lambda v: v >= -1, "an integer >= 0 or -1"),
    _TIMING,
    Param("report_path", "path", "", "final counts JSON path"),
    Param("publish_order", "names", [""], "followers in the order their sensors are written each step ([''] = the "
          "scenario's)"),
)
RECORDER = (
    Param("path", "string", "", "the new bag's folder", required=True),
    Param("storage", "string", "mcap", "mcap or sqlite3", choices=("mcap", "sqlite3")),
    Param("topics", "names", [""], "these topics only; [''] or empty: every topic, discovered while recording"),
    Param("exclude", "names", [""], "topics left out when recording every topic ([''] none)"),
    Param("overwrite", "boolean", False, "replace an existing bag at path"),
    Param("depth", "integer", 1000, "KEEP_LAST depth of each subscription", lambda v: 1 <= v <= 1_000_000,
          "an integer in 1..1000000"),
    Param("timestamp", "string", "receive", "bag time: receive (middleware reception) or publish (source time)",
          choices=("receive", "publish")),
    Param("discovery_period_s", "number", 0.1, "how often new topics are looked for [s]", lambda v: 0 < v <= 60,
          "a number of seconds in (0, 60]"),
    Param("announce_ready", "boolean", False, "report ready=true on /diagnostics once subscribed"),
    Param("compression", "string", "none", "none or zstd (MCAP chunks; not with sqlite3)", choices=("none", "zstd")),
    Param("flush_period_s", "number", 0.5, "wall time between flushes, the most a SIGKILL loses [s] (0: off)",
          lambda v: 0 <= v <= 60, "a number of seconds in [0, 60]"),
    Param("max_bag_duration_s", "number", 0.0, "new data file after this much bag time [s] (0: never)",
          lambda v: 0 <= v < math.inf, "a number of seconds >= 0"),
    Param("max_bag_size_mib", "number", 0.0, "new data file after this many MiB (0: never)",
          lambda v: 0 <= v < math.inf, "a number of MiB >= 0"),
)
"""bag/recorder_params.py: it keeps its own checks and messages (BagError, exit 2); defaults and docs are these."""
VIZ = (
    _SCENARIO,
    _pos("rate_hz", 5.0, "publication rate of the scene [Hz, wall]"),
    Param("trail_every", "integer", 5, "steps between two poses of a vehicle's Path", lambda v: 1 <= v <= 1000,
          "an integer in 1..1000"),
    Param("collision_radius_m", "number", -1.0, "radius of the R_c circles [m] (-1 = the scenario's)",
          lambda v: v == -1.0 or 0 <= v < math.inf, "a distance >= 0 m or -1 (the scenario's)"),
    Param("tf", "boolean", True, "publish /tf world -> <v>/base_link (needs tf2_msgs)"),
    Param("foxglove", "boolean", False, "also serve the scene on the Foxglove WebSocket protocol"),
    Param("foxglove_host", "string", "127.0.0.1", "address the Foxglove server binds to"),
    Param("foxglove_port", "integer", 8765, "port of the Foxglove server (0 = any free port)",
          lambda v: 0 <= v <= 65535, "a port in 0..65535"),
)
"""ros/viz_node.py: the live view (docs/live_view.md)."""
NODES: dict[str, tuple[Param, ...]] = {"simulator": SIMULATOR, "leader": LEADER, "follower": FOLLOWER,
                                       "sensor_emulator": SENSOR_EMULATOR, "recorder": RECORDER, "viz": VIZ}
"""node name (as in config/ros/<node>.yaml) -> its parameters, in the order they are declared."""


def table(params: tuple[Param, ...]) -> dict[str, Param]:
    """name -> Param."""
    return {p.name: p for p in params}
