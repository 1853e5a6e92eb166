"""Start a whole formation (every node its own process) the way scripts/run_formation.sh does, with hooks
for faults: extra ROS arguments per node, a command prefix per node (network namespaces), extra processes.

It reuses the launcher's own pieces (``launch.node_commands``, ``NodeProcess``, ``stop_all``,
``reserve_domain``), so what is tested is what ``run_formation.sh`` starts.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.launch import NodeProcess, node_commands, reserve_domain, ros_env, stop_all

__all__ = ["ROOT", "Domain", "FormationRun", "RunReport", "python_module"]

ROOT = Path(__file__).resolve().parents[3]
"""The checkout these test tools run from (they start scripts/*.sh; the launcher itself needs no checkout)."""


def python_module(module: str, *args: str) -> list[str]:
    """argv of ``python -m module args`` with the interpreter of this process (the venv's)."""
    return [sys.executable, "-m", module, *args]


class Domain:
    """A ROS_DOMAIN_ID reserved for this test run (released on close), and the environment that uses it."""

    _KEYS = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")

    def __init__(self, discovery_range: str = "LOCALHOST") -> None:
        self.id, self._lock = reserve_domain()
        self.env = ros_env(self.id)
        self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery_range
        self._saved: dict[str, str | None] | None = None

    def apply(self) -> None:
        """Put this domain into os.environ (for the rclpy context of the test process itself) until close()."""
        if self._saved is None:
            self._saved = {k: os.environ.get(k) for k in self._KEYS}
        os.environ["ROS_DOMAIN_ID"] = str(self.id)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"]

    def close(self) -> None:
        """Release the id and give os.environ back what it had."""
        if self._saved is not None:
            for k, v in self._saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
            self._saved = None
        self._lock.close()


@dataclass
class RunReport:
    """What a finished run left behind: the simulator's .npz and each follower's JSON summary."""

    states: np.ndarray
    """(K+1, V, 4) true states."""
    commands: np.ndarray
    """(K, V, 2) applied commands."""
    source: np.ndarray
    """(K, V) 0 fresh, 1 held last command, 2 straight (simulator's command_source)."""
    followers: dict[str, dict[str, Any]]

    @classmethod
    def load(cls, run_dir: Path, sc: Scenario) -> RunReport:
        rep = np.load(run_dir / "simulator.npz")
        fol = {}
        for f in sc.followers:
            p = run_dir / f"follower_{f.name}.json"
            fol[f.name] = json.loads(p.read_text(encoding="utf-8")) if p.exists() else {}
        return cls(states=rep["states"], commands=rep["commands"], source=rep["command_source"], followers=fol)


@dataclass
class FormationRun:
    """One run of every node in its own process; ``extra_args[name]`` are appended after --ros-args,
    ``prefix[name]`` is put before the command (e.g. ``netns_hosts.sh exec PREFIX 2``)."""

    scenario_path: str
    run_dir: Path
    env: dict[str, str]
    mode: str = "auto"
    timing: str = "lockstep"
    extra_args: dict[str, list[str]] = field(default_factory=dict)
    prefix: dict[str, list[str]] = field(default_factory=dict)
    extra_procs: list[tuple[str, list[str]]] = field(default_factory=list)
    wait_for: tuple[str, ...] = ()
    """Observers the simulator waits for before step 0 (an ``Observer``'s ``name``: it must see every step)."""
    procs: list[NodeProcess] = field(default_factory=list)

    @property
    def scenario(self) -> Scenario:
        return load_scenario(self.scenario_path)

    def commands(self) -> list[tuple[str, list[str]]]:
        sc = self.scenario
        cmds = node_commands(self.scenario_path, sc, self.mode, self.timing == "realtime", False, None, self.run_dir,
                             self.wait_for)
        out = []
        for name, argv in cmds:
            out.append((name, self.prefix.get(name, []) + argv + self.extra_args.get(name, [])))
        return self.extra_procs + out

    def start(self) -> None:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        for name, argv in self.commands():
            p = NodeProcess(name, argv, self.run_dir / f"{name.replace(' ', '_')}.log")
            p.start(self.env)
            self.procs.append(p)

    def proc(self, name: str) -> NodeProcess:
        return next(p for p in self.procs if p.name == name)

    def wait(self, timeout: float, poll: Callable[[], None] | None = None) -> int:
        """Wait for the simulator to exit (call ``poll`` meanwhile); its exit code, or raise on timeout."""
        sim = self.proc("simulator")
        end = time.monotonic() + timeout
        while sim.returncode is None:
            if time.monotonic() > end:
                msg = f"run did not finish within {timeout} s; simulator log:\n{sim.tail(20)}"
                raise TimeoutError(msg)
            if poll is not None:
                poll()
            else:
                time.sleep(0.1)
        return int(sim.returncode)

    def wait_reports(self, timeout: float = 5.0) -> None:
        """Followers write their JSON when they solved the last step; wait for them (bounded)."""
        want = [self.run_dir / f"follower_{f.name}.json" for f in self.scenario.followers]
        end = time.monotonic() + timeout
        while time.monotonic() < end and not all(w.exists() for w in want):
            time.sleep(0.05)

    def report(self) -> RunReport:
        return RunReport.load(self.run_dir, self.scenario)

    def logs(self) -> str:
        return "\n".join(f"--- {p.name} (exit {p.returncode})\n{p.tail(15)}" for p in self.procs)

    def stop(self) -> None:
        stop_all(self.procs)

    def kill(self, name: str) -> int:
        """SIGKILL one process (its whole process group); returns the pid that was killed."""
        p = self.proc(name)
        assert p.proc is not None
        pid = p.proc.pid
        p.signal(signal.SIGKILL)
        p.proc.wait(5.0)
        return pid

