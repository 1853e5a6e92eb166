"""The command line of every node of a run (what scripts/run_formation.sh starts), and the truncated scenario of
``--duration``."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import yaml

from ..core.scenario import Scenario, read_yaml, truncate_document

__all__ = ["NODE_REPORTS", "node_commands", "python_node", "recorder_command", "truncate_scenario"]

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
    """A parameter value as ``-p name:=VALUE`` spells it (YAML: true/false, .inf, repr of a float)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (".inf" if v > 0 else "-.inf") if math.isinf(v) else repr(v)
    return str(v)


def python_node(module: str, params_file: Path, overrides: dict[str, Any], extra: list[str] | None = None) -> list[str]:
    """argv of ``python -m nmpc_formation.<module> --ros-args --params-file F [extra] -p k:=v ...`` with this
    process's interpreter (``module`` e.g. ``ros.follower_node``)."""
    argv = [sys.executable, "-m", f"nmpc_formation.{module}", "--ros-args", "--params-file", str(params_file)]
    argv += list(extra or [])
    for k, v in overrides.items():
        argv += ["-p", f"{k}:={_param_text(v)}"]
    return argv


def recorder_command(bag_path: Path) -> list[str]:
    """argv of the recorder of ``--record``: its defaults (no params file), ready on /diagnostics, writes
    ``bag_path``."""
    return [sys.executable, "-m", "nmpc_formation.bag.recorder_node", "--ros-args", "-p", f"path:={bag_path}",
            "-p", "announce_ready:=true"]


def node_commands(sc_path: str, sc: Scenario, mode: str, realtime: bool, no_intent: bool,
                  comm_failure_at: float | None, run_dir: Path,
                  also_wait_for: tuple[str, ...] = (), trigger: str = "arrival",
                  config: Path | None = None, viz: bool = False,
                  foxglove: bool = False, foxglove_port: int | None = None) -> list[tuple[str, list[str]]]:
    """(name, argv) of every node of a run, simulator last (it waits for the others and ``also_wait_for``).

    ``config``: the config folder whose ros/*.yaml params files the nodes get (default ``paths.config_dir()``);
    ``viz``: also the viz node (``foxglove``: serving its scene on the Foxglove WebSocket protocol, on
    ``foxglove_port`` when given, else viz.yaml's)."""
    from .paths import config_dir

    ros = (config or config_dir()) / "ros"
    timing = "realtime" if realtime else "lockstep"
    common: dict[str, Any] = {"scenario": sc_path, "timing": timing}
    fail: dict[str, Any] = {} if comm_failure_at is None else {"comm_failure_at_s": comm_failure_at}
    out = [("sensor_emulator", python_node("ros.sensor_emulator_node", ros / "sensor_emulator.yaml",
                                           {**common, "report_path": str(run_dir / NODE_REPORTS["sensor_emulator"])})),
           ("leader", python_node("ros.leader_node", ros / "leader.yaml",
                                  {**common, "intent_enabled": not no_intent, **fail,
                                   "report_path": str(run_dir / NODE_REPORTS["leader"])}))]
    for f in sc.followers:
        out.append((f"follower {f.name}", python_node(
            "ros.follower_node", ros / "follower.yaml",
            {**common, "name": f.name, "mode": mode, "communication": not no_intent, **fail,
             **({} if trigger == "arrival" else {"trigger": trigger}),  # arrival: follower.yaml's default
             "report_path": str(run_dir / f"follower_{f.name}.json")},
            ["-r", f"__ns:=/{f.name}"])))
    if viz or foxglove:
        fox: dict[str, Any] = {"foxglove": True} if foxglove else {}
        if foxglove and foxglove_port is not None:
            fox["foxglove_port"] = foxglove_port
        out.append(("viz", python_node("ros.viz_node", ros / "viz.yaml", {"scenario": sc_path, **fox})))
    sim: dict[str, Any] = {**common, "report_path": str(run_dir / "simulator.npz")}
    if also_wait_for:
        from ..ros.simulator_node import default_wait_set  # (rclpy: only when needed)

        names = default_wait_set(tuple(f.name for f in sc.followers)) + tuple(also_wait_for)
        sim["wait_for"] = "[" + ",".join(f"'{n}'" for n in names) + "]"
    out.append(("simulator", python_node("ros.simulator_node", ros / "simulator.yaml", sim)))
    return out
