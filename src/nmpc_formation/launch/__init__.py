"""Launching a formation: every node in its own process (scripts/run_formation.sh, ``python -m
nmpc_formation.launch``), and the pieces tools and tests reuse to start nodes the same way.

    paths       where config/ is (explicit, $NMPC_FORMATION_CONFIG, a checkout, or the installed share/)
    domain      ROS_DOMAIN_ID reservation and the nodes' environment
    process     NodeProcess, stop_all, the reaper
    commands    every node of a run (NodeSpec), its command line, the truncated scenario of --duration
    supervisor  deaths, restarts and --kill
    monitor     the launcher's rclpy node (/clock, /diagnostics)
    report      the table, refusals, outages and JSON of a finished run
    args, run   the command line and the main loop

Imports go down only: core, interfaces, ros, bag - never cli. Importing this package starts no rclpy.
"""

from __future__ import annotations

from .commands import (
           NODE_REPORTS,
           NodeSpec,
           node_commands,
           node_specs,
           python_node,
           recorder_command,
           truncate_scenario,
)
from .domain import MAX_DOMAIN_ID, env_domain, reserve_domain, ros_env
from .paths import CONFIG_ENV, ConfigNotFoundError, config_dir, find_config, params_file
from .process import NodeProcess, Reaper, stop_all

__all__ = ["CONFIG_ENV", "MAX_DOMAIN_ID", "NODE_REPORTS", "ConfigNotFoundError", "NodeProcess", "NodeSpec", "Reaper",
           "config_dir", "env_domain", "find_config", "node_commands", "node_specs", "params_file", "python_node",
           "recorder_command", "reserve_domain", "ros_env", "stop_all", "truncate_scenario"]
