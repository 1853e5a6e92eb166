"""Every node of a run (``NodeSpec``: what scripts/run_formation.sh starts and what the ROS 2 launch description
``launch/formation.launch.py`` declares, from one list), their command lines, and the truncated scenario of
``--duration``."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ..core.scenario import Scenario, read_yaml, truncate_document

__all__ = ["NODE_REPORTS", "NodeSpec", "node_commands", "node_specs", "publish_order", "python_node",
           "recorder_command", "truncate_scenario"]

NODE_REPORTS = {"leader": "leader.json", "sensor_emulator": "sensor_emulator.json"}
"""The final counts each of these nodes writes into the run's folder at exit (what they refused, per input and
reason): the report reads them after every node has stopped, not the last /diagnostics the monitor happened to get."""


def truncate_scenario(src: str, duration: float, dst: Path) -> str:
    """Write the first ``duration`` seconds of a scenario file to ``dst`` (missions cut there); returns dst."""
    data = read_yaml(src)
    truncate_document(data, duration)
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return str(dst)


def _param_text(v: Any) -> str:
    """A parameter value as ``-p name:=VALUE`` spells it (YAML: true/false, .inf, repr of a float, ['a','b'])."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (".inf" if v > 0 else "-.inf") if math.isinf(v) else repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(f"'{x}'" for x in v) + "]"
    return str(v)


@dataclass(frozen=True)
class NodeSpec:
    """One node of a run, as both launchers start it: our process launcher (``argv``) and the ROS 2 launch
    description ``launch/formation.launch.py`` (``launch_ros.actions.Node`` of package, executable, namespace,
    parameters = [params_file, parameters])."""

    label: str
    """The launcher's name of the node ('simulator', 'follower F1', ...)."""
    module: str
    """Its module under nmpc_formation ('ros.follower_node'): ``python -m`` target."""
    executable: str
    """Its console script ([project.scripts]; colcon: ``ros2 run nmpc_formation <executable>``)."""
    params_file: Path
    """config/ros/<node>.yaml."""
    parameters: dict[str, Any]
    """Overrides of the params file (native values: bool, float, str, list of str)."""
    namespace: str = ""
    """ROS namespace ('' = root; a follower runs in /<name>)."""
    args: tuple[str, ...] = ()
    """The program's own arguments, before --ros-args (a follower group: its followers, team, report folder)."""

    def argv(self, extra: list[str] | None = None) -> list[str]:
        """``python -m nmpc_formation.<module> [args] --ros-args --params-file F [-r __ns:=NS] [extra] -p k:=v``."""
        ns = ["-r", f"__ns:={self.namespace}"] if self.namespace else []
        return python_node(self.module, self.params_file, self.parameters, ns + list(extra or []), self.args)


def python_node(module: str, params_file: Path, overrides: dict[str, Any], extra: list[str] | None = None,
                args: tuple[str, ...] = ()) -> list[str]:
    """argv of ``python -m nmpc_formation.<module> [args] --ros-args --params-file F [extra] -p k:=v ...`` with this
    process's interpreter (``module`` e.g. ``ros.follower_node``)."""
    argv = [sys.executable, "-m", f"nmpc_formation.{module}", *args, "--ros-args", "--params-file", str(params_file)]
    argv += list(extra or [])
    for k, v in overrides.items():
        argv += ["-p", f"{k}:={_param_text(v)}"]
    return argv


def recorder_command(bag_path: Path, storage: str = "mcap", overwrite: bool = False,
                     compression: str = "none") -> list[str]:
    """argv of the recorder of ``--record``: its defaults (no params file), ready on /diagnostics, writes
    ``bag_path`` in ``storage`` with ``compression`` (replacing a bag there with ``overwrite``)."""
    return [sys.executable, "-m", "nmpc_formation.bag.recorder_node", "--ros-args", "-p", f"path:={bag_path}",
            "-p", f"storage:={storage}", "-p", f"compression:={compression}",
            "-p", f"overwrite:={_param_text(overwrite)}", "-p", "announce_ready:=true"]


def publish_order(groups: list[list[str]]) -> list[str]:
    """The followers dealt from the groups in turn (F1, F9, F2, F10, ... for two groups of 8): the order the sensor
    emulator writes their sensors in, so that every process starts on a step at once instead of the last one waiting
    for the sensors of all the groups before it."""
    return [g[i] for i in range(max(map(len, groups))) for g in groups if i < len(g)]


def node_specs(sc_path: str, sc: Scenario, mode: str, realtime: bool, no_intent: bool,
               comm_failure_at: float | None, run_dir: Path | None,
               also_wait_for: tuple[str, ...] = (), trigger: str = "arrival",
               config: Path | None = None, team: str = "", viz: bool = False, foxglove: bool = False,
               foxglove_port: int | None = None, followers_per_process: int = 1) -> list[NodeSpec]:
    """Every node of a run, simulator last (it waits for the others and ``also_wait_for``).

    ``followers_per_process`` > 1: the followers in groups of that many per process (``ros.follower_group``, label
    ``followers F1,F2,...``), in the scenario's order.

    ``viz``: also the viz node (``foxglove``: serving its scene on the Foxglove WebSocket protocol, on
    ``foxglove_port`` when given, else viz.yaml's).
    ``team``: the namespace the run flies in ('' = root; a follower runs in ``<team>/<name>``), so that two
    teams can share a ROS domain.
    ``run_dir``: where the nodes write their final reports (None: no reports, as under ``ros2 launch``).
    ``config``: the config folder whose ros/*.yaml params files the nodes get (default ``paths.config_dir()``)."""
    from .paths import config_dir

    ros = (config or config_dir()) / "ros"

    def report(name: str) -> dict[str, Any]:
        return {} if run_dir is None else {"report_path": str(run_dir / name)}

    team = team.rstrip("/")
    common: dict[str, Any] = {"scenario": sc_path, "timing": "realtime" if realtime else "lockstep"}
    fail: dict[str, Any] = {} if comm_failure_at is None else {"comm_failure_at_s": comm_failure_at}
    names = [f.name for f in sc.followers]
    groups = [names[i:i + followers_per_process] for i in range(0, len(names), followers_per_process)]
    order = {"publish_order": publish_order(groups)} if len(groups) > 1 and followers_per_process > 1 else {}
    out = [NodeSpec("sensor_emulator", "ros.sensor_emulator_node", "nmpc-formation-sensor-emulator",
                    ros / "sensor_emulator.yaml", {**common, **order, **report(NODE_REPORTS["sensor_emulator"])}, team),
           NodeSpec("leader", "ros.leader_node", "nmpc-formation-leader", ros / "leader.yaml",
                    {**common, "intent_enabled": not no_intent, **fail, **report(NODE_REPORTS["leader"])}, team)]
    follower: dict[str, Any] = {
        **common, "mode": mode, "communication": not no_intent, **fail,
        **({} if trigger == "arrival" else {"trigger": trigger}),  # arrival: follower.yaml's default
        **({"publish_plan": True} if viz or foxglove else {})}  # the live view draws every plan
    if followers_per_process > 1:
        for group in groups:
            out.append(NodeSpec(f"followers {','.join(group)}", "ros.follower_group", "nmpc-formation-follower-group",
                                ros / "follower.yaml", follower,
                                args=(*group, *(("--team", team) if team else ()),
                                      *(("--report-dir", str(run_dir)) if run_dir is not None else ()))))
    else:
        for n in names:
            out.append(NodeSpec(f"follower {n}", "ros.follower_node", "nmpc-formation-follower", ros / "follower.yaml",
                                {**follower, **report(f"follower_{n}.json")}, namespace=f"{team}/{n}"))  # name: ns
    if viz or foxglove:
        fox: dict[str, Any] = {"foxglove": True} if foxglove else {}
        if foxglove and foxglove_port is not None:
            fox["foxglove_port"] = foxglove_port
        out.append(NodeSpec("viz", "ros.viz_node", "nmpc-formation-viz", ros / "viz.yaml",
                            {"scenario": sc_path, **fox}, team))
    # on 2 cores a team of 32 starts in about 40 s (35 Python processes importing rclpy, numpy and numba at once)
    sim: dict[str, Any] = {**common, **report("simulator.npz"),
                           **({"ready_timeout_s": 2.0 * len(sc.names)} if len(sc.names) > 15 else {})}
    # the live view is waited for too: a lockstep flight is over in seconds, before a late-matched viz saw it
    waits = (*also_wait_for, *((f"{team}/viz",) if viz or foxglove else ()))
    if waits:
        from ..ros.simulator_node import default_wait_set  # (rclpy: only when needed)

        sim["wait_for"] = list(default_wait_set(tuple(f.name for f in sc.followers), team) + waits)
    out.append(NodeSpec("simulator", "ros.simulator_node", "nmpc-formation-simulator", ros / "simulator.yaml", sim,
                        team))
    return out


def node_commands(sc_path: str, sc: Scenario, mode: str, realtime: bool, no_intent: bool,
                  comm_failure_at: float | None, run_dir: Path,
                  also_wait_for: tuple[str, ...] = (), trigger: str = "arrival",
                  config: Path | None = None, team: str = "", viz: bool = False,
                  foxglove: bool = False, foxglove_port: int | None = None,
                  followers_per_process: int = 1) -> list[tuple[str, list[str]]]:
    """(label, argv) of every node of a run (``node_specs``), simulator last."""
    return [(n.label, n.argv()) for n in node_specs(sc_path, sc, mode, realtime, no_intent, comm_failure_at, run_dir,
                                                   also_wait_for, trigger, config, team, viz, foxglove,
                                                   foxglove_port, followers_per_process)]
