"""The launcher's reaper: stops every process group the launcher started once the launcher is gone, however it died.

    python -m nmpc_formation.launch.reaper        (started by the launcher, its own session, stdin a pipe)

The launcher writes the process-group id of every node it starts, one per line, and ``done`` once it
has stopped them itself. When stdin ends without ``done`` (the launcher died, even by SIGKILL) the
reaper sends each group SIGTERM and SIGCONT, waits up to 3 s, then SIGKILL. PR_SET_PDEATHSIG alone is not
enough: the SIGTERM it sends a node stays pending while the node is stopped (SIGSTOP, Ctrl-Z), and a
stopped follower outlived its launcher for good.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time

__all__ = ["main", "stop_groups"]


def _alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except (ProcessLookupError, PermissionError):
        return False
    return True


def stop_groups(pgids: list[int], grace_s: float = 3.0) -> None:
    """SIGTERM + SIGCONT to every group (a stopped process then handles the SIGTERM), SIGKILL after ``grace_s``."""
    for g in pgids:
        for sig in (signal.SIGTERM, signal.SIGCONT):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(g, sig)
    end = time.monotonic() + grace_s
    while time.monotonic() < end and any(_alive(g) for g in pgids):
        time.sleep(0.05)
    for g in pgids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(g, signal.SIGKILL)


def main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # only the end of stdin ends the reaper
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # (its parent's death signal too: it must outlive the launcher)
    pgids: list[int] = []
    for line in sys.stdin:
        word = line.strip()
        if word == "done":
            return 0
        if word.isdigit():
            pgids.append(int(word))
    stop_groups(pgids)
    return 0


if __name__ == "__main__":
    sys.exit(main())
