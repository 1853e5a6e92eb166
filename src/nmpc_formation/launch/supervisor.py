"""What the launcher does when a vehicle's node dies mid-run, and the scripted kills that test it.

Default: a dead node ends the run (exit 1). With ``--keep-going`` a dead leader or follower does not:
the simulator holds its last command for ``command_hold_s`` and then flies its vehicle straight, the
others fly on; with ``--restart-after S`` the node is started again S s (wall) after the death with
the same command line, at most ``MAX_RESTARTS`` times per node. ``--kill VEHICLE@T`` sends SIGKILL to a
vehicle's node once /clock reached T s (the fault of RELIABILITY.md item 4, flown by the launcher itself). The
simulator, the sensor emulator and the recorder are never optional: their death ends the run.
"""

from __future__ import annotations

import signal
import sys
import time
from dataclasses import dataclass
from typing import Any

from ..core.scenario import Scenario
from .process import NodeProcess

__all__ = ["Kill", "parse_kill", "Supervisor", "MAX_RESTARTS"]

MAX_RESTARTS = 3
"""Restarts per node in one run: a node that keeps dying is a bug to read in its log, not to loop on."""


@dataclass
class Kill:
    vehicle: str
    t: float
    """Simulated time [s] from which the vehicle's node is killed."""
    done: bool = False


def parse_kill(text: str, vehicles: tuple[str, ...]) -> Kill:
    """``VEHICLE@T`` -> Kill; ValueError naming what is wrong and what is allowed."""
    name, sep, t = text.partition("@")
    if not sep or name not in vehicles:
        msg = f"--kill {text!r}: must be VEHICLE@T with VEHICLE one of {list(vehicles)} and T in s"
        raise ValueError(msg)
    try:
        when = float(t)
    except ValueError:
        when = float("nan")
    if not when >= 0.0 or when == float("inf"):
        msg = f"--kill {text!r}: T = {t!r} must be a finite time >= 0 s"
        raise ValueError(msg)
    return Kill(name, when)


def _at(t_sim: float) -> str:
    return f"at t = {t_sim:.1f} s" if t_sim >= 0 else "before step 0"


def _say(msg: str) -> None:
    print(f"run_formation: {msg}", file=sys.stderr, flush=True)


class Supervisor:
    """Watches the node processes of a run (``procs``, changed in place when a node is restarted)."""

    def __init__(self, sc: Scenario, procs: list[NodeProcess], keep_going: bool, restart_after: float | None,
                 kills: list[Kill]) -> None:
        self.sc = sc
        self.procs = procs
        self.keep_going = keep_going or restart_after is not None
        self.restart_after = restart_after
        self.kills = kills
        self.events: list[dict[str, Any]] = []
        """{"t_s", "node", "event": killed | died | restarted, "exit"?}: for the report and the JSON."""
        self.retired: list[NodeProcess] = []
        """Dead processes replaced by a restart (their logs stay on disk)."""
        self._due: dict[str, float] = {}  # node name -> wall time of its restart
        self._restarts: dict[str, int] = {}
        self._gone: set[str] = set()  # dead and handled (restarting or not)
        self._killed: set[str] = set()

    def node_of(self, vehicle: str) -> str:
        """Launcher name of the process that guides ``vehicle``."""
        return "leader" if vehicle == self.sc.leader.name else f"follower {vehicle}"

    def _proc(self, name: str) -> NodeProcess | None:
        return next((p for p in self.procs if p.name == name), None)

    def tick(self, t_sim: float, env: dict[str, str]) -> list[NodeProcess]:
        """Kills that are due, deaths, restarts that are due; returns the dead nodes that end the run."""
        for k in self.kills:
            p = self._proc(self.node_of(k.vehicle))
            if not k.done and t_sim >= k.t and p is not None and p.returncode is None:
                k.done = True
                p.signal(signal.SIGKILL)
                self._killed.add(p.name)
                self.events.append({"t_s": t_sim, "node": p.name, "event": "killed"})
                _say(f"--kill: SIGKILL to '{p.name}' {_at(t_sim)}")
        fatal = []
        now = time.monotonic()
        for p in list(self.procs):
            if p.returncode is None or p.name in self._gone or p.name == "simulator":
                continue
            optional = p.name == "leader" or p.name.startswith("follower ")
            if not (self.keep_going and optional):
                fatal.append(p)
                continue
            self._gone.add(p.name)
            why = " (--kill)" if p.name in self._killed else ""
            self.events.append({"t_s": t_sim, "node": p.name, "event": "died", "exit": p.returncode})
            n = self._restarts.get(p.name, 0)
            then = ""
            if self.restart_after is not None and n < MAX_RESTARTS:
                self._due[p.name] = now + self.restart_after
                then = f"; restarting it in {self.restart_after:g} s"
            elif self.restart_after is not None:
                then = f"; not restarted again (it died {n + 1} times, at most {MAX_RESTARTS} restarts)"
            _say(f"node '{p.name}' died {_at(t_sim)} (exit {p.returncode}){why}; the run goes on, "
                 f"its vehicle holds its last command, then flies straight{then}; log {p.log_path}")
        for name, when in list(self._due.items()):
            if now >= when:
                del self._due[name]
                self._restart(name, t_sim, env)
        return fatal

    def _restart(self, name: str, t_sim: float, env: dict[str, str]) -> None:
        old = self._proc(name)
        assert old is not None
        n = self._restarts[name] = self._restarts.get(name, 0) + 1
        log = old.log_path.with_name(f"{name.replace(' ', '_')}_restart{n}.log")
        new = old.again(log)
        new.start(env)
        self.procs[self.procs.index(old)] = new
        self.retired.append(old)
        self._gone.discard(name)
        self._killed.discard(name)
        self.events.append({"t_s": t_sim, "node": name, "event": "restarted"})
        _say(f"restarted '{name}' {_at(t_sim)} (restart {n}, log {log})")

    def down(self) -> set[str]:
        """Names of nodes that are dead now and not waiting for a restart."""
        return {n for n in self._gone if n not in self._due}
