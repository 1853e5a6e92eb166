"""launch/formation.launch.py declares the nodes our launcher starts (issue 11: a ros2-launch description).

There is no ``launch`` / ``launch_ros`` on this machine (no PyPI wheel of them), so the file is run against
stand-ins that record what it builds: the Node actions (package, console script, namespace, params file,
parameters) must be exactly ``node_specs``' - the list scripts/run_formation.sh starts - each console script
must exist in pyproject.toml and run the node's module, and the simulator's exit must shut the launch down.
What this cannot show is that ros2 launch itself accepts the file (API names are those of Jazzy's launch 3.4
and launch_ros 0.26; docs/packaging.md says so).
"""

from __future__ import annotations

import importlib.util
import sys
import tomllib
import types
from pathlib import Path
from typing import Any

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch import node_specs
from support.paths import ROOT

LAUNCH_FILE = ROOT / "launch" / "formation.launch.py"


class _Action:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


class _Config:
    values: dict[str, str] = {}

    def __init__(self, name: str) -> None:
        self.name = name

    def perform(self, context: object) -> str:
        return self.values[self.name]


def _stand_ins(monkeypatch: pytest.MonkeyPatch) -> None:
    mods = {name: types.ModuleType(name) for name in (
        "launch", "launch.actions", "launch.event_handlers", "launch.events", "launch.substitutions",
        "launch_ros", "launch_ros.actions")}
    mods["launch"].LaunchDescription = _Action  # type: ignore[attr-defined]
    for n in ("DeclareLaunchArgument", "EmitEvent", "OpaqueFunction", "RegisterEventHandler"):
        setattr(mods["launch.actions"], n, type(n, (_Action,), {}))
    mods["launch.event_handlers"].OnProcessExit = type("OnProcessExit", (_Action,), {})  # type: ignore[attr-defined]
    mods["launch.events"].Shutdown = type("Shutdown", (_Action,), {})  # type: ignore[attr-defined]
    mods["launch.substitutions"].LaunchConfiguration = _Config  # type: ignore[attr-defined]
    mods["launch_ros.actions"].Node = type("Node", (_Action,), {})  # type: ignore[attr-defined]
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)


def _run(monkeypatch: pytest.MonkeyPatch, **values: str) -> tuple[list[_Action], list[_Action]]:
    _stand_ins(monkeypatch)
    spec = importlib.util.spec_from_file_location("formation_launch", LAUNCH_FILE)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    desc = mod.generate_launch_description()
    declared = [a for a in desc.args[0] if type(a).__name__ == "DeclareLaunchArgument"]
    _Config.values = {a.args[0]: a.kwargs["default_value"] for a in declared} | values
    (opaque,) = [a for a in desc.args[0] if type(a).__name__ == "OpaqueFunction"]
    return declared, opaque.kwargs["function"](object())


def test_the_launch_description_starts_the_nodes_the_launcher_starts(monkeypatch: pytest.MonkeyPatch) -> None:
    sc_path = str(ROOT / "config" / "scenarios" / "four_followers.yaml")
    declared, actions = _run(monkeypatch, scenario=sc_path, mode="nmpcf-m", timing="realtime",
                             config=str(ROOT / "config"))
    assert {a.args[0] for a in declared} == {"scenario", "mode", "timing", "intent", "comm_failure_at", "config",
                                             "followers_per_process"}
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    want = node_specs(sc_path, load_scenario(sc_path), "nmpcf-m", True, False, None, None, config=ROOT / "config")
    assert len(nodes) == len(want) == 7  # emulator, leader, four followers, simulator
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    for node, spec in zip(nodes, want, strict=True):
        kw = node.kwargs
        assert kw["package"] == "nmpc_formation" and kw["executable"] == spec.executable
        assert scripts[spec.executable] == f"nmpc_formation.{spec.module}:main"
        assert kw["namespace"] == (spec.namespace or None)
        params_file, params = kw["parameters"]
        assert Path(params_file).is_file() and params == spec.parameters
        assert "report_path" not in params  # nothing writes into a run folder under ros2 launch
    followers = [n.kwargs for n in nodes if n.kwargs["executable"] == "nmpc-formation-follower"]
    assert [f["namespace"] for f in followers] == ["/F1", "/F2", "/F3", "/F4"]
    assert all(f["parameters"][1]["mode"] == "nmpcf-m" and f["parameters"][1]["timing"] == "realtime"
               for f in followers)
    (handler,) = [a for a in actions if type(a).__name__ == "RegisterEventHandler"]
    on_exit = handler.args[0].kwargs
    assert on_exit["target_action"] is nodes[-1] and nodes[-1].kwargs["executable"] == "nmpc-formation-simulator"
    assert type(on_exit["on_exit"][0].kwargs["event"]).__name__ == "Shutdown"


def test_the_radio_arguments_reach_leader_and_followers(monkeypatch: pytest.MonkeyPatch) -> None:
    _, actions = _run(monkeypatch, intent="false", comm_failure_at="20", config=str(ROOT / "config"))
    params = {a.kwargs["executable"]: a.kwargs["parameters"][1] for a in actions if type(a).__name__ == "Node"}
    assert params["nmpc-formation-leader"]["intent_enabled"] is False
    assert params["nmpc-formation-leader"]["comm_failure_at_s"] == 20.0
    assert params["nmpc-formation-follower"]["communication"] is False
    assert params["nmpc-formation-simulator"]["scenario"].endswith("config/scenarios/paper.yaml")


def test_a_bad_intent_argument_is_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ValueError, match=r"launch argument intent:='maybe': must be true or false"):
        _run(monkeypatch, intent="maybe", config=str(ROOT / "config"))


def test_followers_per_process_starts_the_groups_the_launcher_starts(monkeypatch: pytest.MonkeyPatch) -> None:
    sc_path = str(ROOT / "config" / "scenarios" / "sixteen_followers.yaml")
    _, actions = _run(monkeypatch, scenario=sc_path, followers_per_process="8", config=str(ROOT / "config"))
    nodes = [a.kwargs for a in actions if type(a).__name__ == "Node"]
    want = node_specs(sc_path, load_scenario(sc_path), "auto", False, False, None, None, config=ROOT / "config",
                      followers_per_process=8)
    groups = [n for n in nodes if n["executable"] == "nmpc-formation-follower-group"]
    assert [g["arguments"] for g in groups] == [[f"F{i}" for i in range(1, 9)], [f"F{i}" for i in range(9, 17)]]
    assert [g["arguments"] for g in groups] == [list(s.args) for s in want if s.args]
    assert all(g["namespace"] is None for g in groups)  # each member sets its own, /<name>
    assert len(nodes) == len(want) == 5 and "arguments" not in nodes[0]


@pytest.mark.parametrize("value", ["0", "x", "65", "-1"])
def test_a_bad_followers_per_process_is_one_clear_error(monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    want = rf"launch argument followers_per_process:='{value}': must be an integer in 1\.\.64"
    with pytest.raises(ValueError, match=want):
        _run(monkeypatch, followers_per_process=value, config=str(ROOT / "config"))
