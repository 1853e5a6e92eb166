"""ROS 2 launch description of a formation run, for colcon workspaces (``ros2 launch nmpc_formation
formation.launch.py scenario:=... mode:=nmpcf-m``).

The nodes, their console scripts, namespaces and parameters are the ones ``scripts/run_formation.sh`` starts:
both come from one list, ``nmpc_formation.launch.node_specs``. What this file does not do is what our process
launcher adds around the nodes: the results table, refusal report, ``--record``, ``--kill``/``--restart-after``.
The run ends when the simulator has flown the last step (its exit shuts the launch down).

Arguments: ``scenario`` (a scenario YAML; default the installed paper.yaml), ``mode`` (auto | nmpcf | nmpcf-m),
``timing`` (lockstep | realtime), ``intent`` (true | false: the radio), ``comm_failure_at`` (seconds; '' = the
scenario's), ``config`` (a folder with ros/*.yaml; '' = the installed one), ``followers_per_process`` (1 = one
process a follower; N > 1: N followers a process, ``ros.follower_group``, as ``run_formation.sh
--followers-per-process N``: needed for 32 followers under LOCALHOST discovery, docs/ros.md).
"""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "nmpc_formation"
ARGUMENTS = {
    "scenario": ("", "scenario YAML ('' = the installed config/scenarios/paper.yaml)"),
    "mode": ("auto", "information mode of every follower: auto | nmpcf | nmpcf-m"),
    "timing": ("lockstep", "lockstep | realtime"),
    "intent": ("true", "the radio: intents published and listened to (false = NMPCF-M from the start)"),
    "comm_failure_at": ("", "radio failure time [s] ('' = the scenario's)"),
    "config": ("", "folder with ros/*.yaml params files ('' = the installed one)"),
    "followers_per_process": ("1", "followers a process (> 1: groups sharing one DDS participant and executor)"),
}


def nodes(context: object) -> list[object]:
    """The run's Node actions (``node_specs``), with the simulator's exit ending the launch."""
    from pathlib import Path

    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.launch import config_dir, node_specs
    from nmpc_formation.launch.args import MAX_FOLLOWERS_PER_PROCESS

    def arg(name: str) -> str:
        return str(LaunchConfiguration(name).perform(context))

    config = Path(arg("config")) if arg("config") else config_dir()
    scenario = arg("scenario") or str(config / "scenarios" / "paper.yaml")
    intent = arg("intent").lower()
    if intent not in ("true", "false"):
        msg = f"launch argument intent:={intent!r}: must be true or false"
        raise ValueError(msg)
    fail = float(arg("comm_failure_at")) if arg("comm_failure_at") else None
    fpp = arg("followers_per_process")
    if not fpp.isdigit() or not 1 <= int(fpp) <= MAX_FOLLOWERS_PER_PROCESS:
        msg = f"launch argument followers_per_process:={fpp!r}: must be an integer in 1..{MAX_FOLLOWERS_PER_PROCESS}"
        raise ValueError(msg)
    specs = node_specs(scenario, load_scenario(scenario), arg("mode"), arg("timing") == "realtime",
                       intent == "false", fail, None, config=config, followers_per_process=int(fpp))
    actions: list[object] = []
    for spec in specs:
        node = Node(package=PACKAGE, executable=spec.executable, namespace=spec.namespace or None,
                    parameters=[str(spec.params_file), spec.parameters], output="screen",
                    **({"arguments": list(spec.args)} if spec.args else {}))  # a group: its followers
        actions.append(node)
        if spec.label == "simulator":
            actions.append(RegisterEventHandler(OnProcessExit(target_action=node,
                                                              on_exit=[EmitEvent(event=Shutdown())])))
    return actions


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([*(DeclareLaunchArgument(k, default_value=v, description=d)
                                for k, (v, d) in ARGUMENTS.items()),
                              OpaqueFunction(function=nodes)])
