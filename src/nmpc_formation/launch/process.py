"""Node processes of a run: start each in its own process group (and session), signal it, stop them all; the reaper
that stops them when the launcher itself dies."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

__all__ = ["NodeProcess", "Reaper", "stop_all"]


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL (Linux prctl)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class Reaper:
    """``python -m nmpc_formation.launch.reaper`` in its own session: told every group the launcher starts, it
    stops them if the launcher dies without saying ``done`` (even by SIGKILL, even a stopped node)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "nmpc_formation.launch.reaper"], stdin=subprocess.PIPE,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    def _say(self, line: str) -> None:
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.write(f"{line}\n".encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            pass

    def watch(self, pgid: int) -> None:
        """Stop the process group ``pgid`` if the launcher dies."""
        self._say(str(pgid))

    def done(self) -> None:
        """Every group was stopped by the launcher itself: the reaper ends without touching any."""
        self._say("done")
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(5.0)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()


@dataclass
class NodeProcess:
    """One node of a run: its launcher name, command line and log file; ``start`` runs it in a new session with
    stdout and stderr to the log (``cwd`` None: the launcher's own working directory)."""

    name: str
    argv: list[str]
    log_path: Path
    reaper: Reaper | None = field(default=None, repr=False)
    """Told the process group at start (the launcher's; None in tools and tests)."""
    cwd: Path | None = None
    proc: subprocess.Popen[bytes] | None = None
    started: float = 0.0
    log: IO[bytes] | None = field(default=None, repr=False)

    def start(self, env: dict[str, str]) -> None:
        self.log = self.log_path.open("wb")
        self.started = time.monotonic()
        self.proc = subprocess.Popen(self.argv, stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     env=env, cwd=None if self.cwd is None else str(self.cwd),
                                     start_new_session=True, preexec_fn=_die_with_parent)
        if self.reaper is not None:
            self.reaper.watch(self.proc.pid)

    def again(self, log_path: Path) -> NodeProcess:
        """A fresh, not yet started copy with the same command line, logging to ``log_path`` (a restart)."""
        return NodeProcess(self.name, list(self.argv), log_path, self.reaper, self.cwd)

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def signal(self, sig: int) -> None:
        """``sig`` to the process group; SIGINT and SIGTERM are followed by SIGCONT: they stay pending on a
        stopped process (SIGSTOP), which then never ends (SIGKILL needs no SIGCONT)."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
                if sig in (signal.SIGINT, signal.SIGTERM):
                    os.killpg(self.proc.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass

    def tail(self, n: int = 8) -> str:
        """The last ``n`` lines of the log, indented."""
        try:
            lines = self.log_path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    " + x for x in lines[-n:])


def stop_all(procs: list[NodeProcess], timeout: float = 5.0) -> None:
    """SIGINT every process group, then SIGTERM, then SIGKILL, waiting for each (each SIGINT and SIGTERM
    followed by SIGCONT, for a stopped process); none is left behind."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs if p.returncode is None]
        if not alive:
            break
        for p in alive:
            p.signal(sig)
        end = time.monotonic() + wait
        for p in alive:
            assert p.proc is not None
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.proc.wait(max(0.0, end - time.monotonic()))
    for p in procs:  # the process group may hold children (a prefix such as netns_hosts.sh -> python)
        if p.proc is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.proc.pid, signal.SIGKILL)
        if p.log is not None:
            p.log.close()
