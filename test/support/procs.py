"""Live processes by command line (/proc): what a test kills, stops, or must find gone after a run."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

__all__ = ["processes", "pids_of", "command_lines_of", "wait_until_ready", "run_formation"]


def processes() -> dict[int, str]:
    """pid -> command line (arguments joined by spaces) of every live process but this one."""
    out: dict[int, str] = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            out[int(pid)] = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue  # gone meanwhile
    return out


def pids_of(marker: str, *words: str) -> list[int]:
    """Pids of the processes whose command line holds ``marker`` (a run's folder) and every one of ``words``."""
    return [pid for pid, cmd in processes().items() if marker in cmd and all(w in cmd for w in words)]


def command_lines_of(marker: str) -> list[str]:
    """Command lines of the processes that mention ``marker``: none must be left after a run."""
    return [cmd for cmd in processes().values() if marker in cmd]


def wait_until_ready(proc: subprocess.Popen[str]) -> None:
    """Read run_formation.sh's stdout up to its "every node ready" line (fails if it ends before)."""
    assert proc.stdout is not None
    line = ""
    while "every node ready" not in line:
        line = proc.stdout.readline()
        assert line, "run_formation.sh ended before every node was ready"


def run_formation(args: list[str], dom: int, run_dir: Path, timeout: float = 240.0) -> subprocess.CompletedProcess[str]:
    """``scripts/run_formation.sh`` on ROS domain ``dom`` (localhost discovery only) with its logs in ``run_dir``;
    its stdout and stderr captured."""
    from .paths import ROOT

    env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run([str(ROOT / "scripts" / "run_formation.sh"), "--domain-id", str(dom), "--log-dir",
                           str(run_dir), *args], env=env, capture_output=True, text=True, timeout=timeout,
                          cwd=str(ROOT))
