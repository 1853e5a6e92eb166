"""CPU time and peak memory of every process of a run, read from /proc while it runs (``processes.json``).

The launcher samples each live node every ``PERIOD_S``; a node's figure is its largest sample (CPU and peak RSS only
grow), so a node that exits (the simulator at the end) loses at most the last period of CPU. A process caught
exiting (its memory already released, or a zombie) has no ``VmHWM`` in /proc: that read keeps the memory of the
sample before it (issue 25: it was taken as 0 MiB). A node never sampled with its memory is reported ``n/a``.
Linux only: elsewhere nothing is recorded.
"""

from __future__ import annotations

import json
import os
import resource
import time
from pathlib import Path

from .process import NodeProcess

__all__ = ["Usage", "PERIOD_S"]

PERIOD_S = 0.5
"""How often the launcher reads /proc [s, wall]."""

_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _read(pid: int) -> tuple[float, float | None] | None:
    """(CPU s, user + system, of the process and its waited-for children; peak RSS MiB, None when /proc has none: an
    exiting process) of a pid, or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        status = Path(f"/proc/{pid}/status").read_text()
    except (OSError, IndexError):
        return None
    cpu = sum(int(v) for v in stat[11:15]) / _TICK  # utime, stime, cutime, cstime
    hwm = next((int(line.split()[1]) for line in status.splitlines() if line.startswith("VmHWM:")), None)
    return cpu, None if hwm is None else hwm / 1024.0


class Usage:
    """The last CPU and memory sample of every node process, by launcher name (a restarted node: summed)."""

    def __init__(self) -> None:
        self._last: dict[tuple[str, int], tuple[float, float]] = {}
        self._next = 0.0

    def sample(self, procs: list[NodeProcess], force: bool = False) -> None:
        now = time.monotonic()
        if not force and now < self._next:
            return
        self._next = now + PERIOD_S
        for p in procs:
            if p.proc is not None and p.proc.poll() is None:
                got = _read(p.proc.pid)
                if got is not None:
                    key = (p.name, p.proc.pid)
                    cpu, rss = self._last.get(key, (0.0, 0.0))
                    self._last[key] = (max(cpu, got[0]), rss if got[1] is None else max(rss, got[1]))

    def summary(self) -> dict[str, dict[str, float]]:
        """Per node: cpu_s and peak_rss_mib; and the launcher's own (its monitor node) as 'launcher'."""
        out: dict[str, dict[str, float]] = {}
        for (name, _), (cpu, rss) in self._last.items():
            d = out.setdefault(name, {"cpu_s": 0.0, "peak_rss_mib": 0.0})
            d["cpu_s"] += cpu
            d["peak_rss_mib"] = max(d["peak_rss_mib"], rss)
        me = resource.getrusage(resource.RUSAGE_SELF)
        out["launcher"] = {"cpu_s": me.ru_utime + me.ru_stime, "peak_rss_mib": me.ru_maxrss / 1024.0}
        return {k: {kk: round(v, 3) for kk, v in d.items()} for k, d in out.items()}

    def write(self, path: Path) -> None:
        path.write_text(json.dumps(self.summary()), encoding="utf-8")
