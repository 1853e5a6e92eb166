"""What went wrong in a node log that no report counts: lines with "[FATAL]" (rclpy's EventsExecutor logs an exception
in a callback so, and goes on) and Python tracebacks, per log file of the run folder (issue 25)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["FATAL", "TRACEBACK", "log_faults", "log_fault_lines"]

FATAL = b"[FATAL]"
TRACEBACK = b"Traceback (most recent call last)"
_SHOWN = 160
"""Characters of the first such line printed (a log line can be huge)."""


def log_faults(run_dir: Path) -> dict[str, dict[str, int | str]]:
    """Per ``*.log`` of ``run_dir`` with any: {"fatal": lines with [FATAL], "traceback": tracebacks, "first": the first
    such line, cut to 160 characters}. Read line by line (a flooded node's log is megabytes)."""
    out: dict[str, dict[str, int | str]] = {}
    for path in sorted(run_dir.glob("*.log")):
        fatal = traceback = 0
        first = ""
        try:
            with path.open("rb") as f:
                for line in f:
                    is_fatal, is_tb = FATAL in line, TRACEBACK in line
                    fatal += is_fatal
                    traceback += is_tb
                    if (is_fatal or is_tb) and not first:
                        first = line[:_SHOWN * 4].decode("utf-8", "replace").strip()[:_SHOWN]
        except OSError:
            continue
        if fatal or traceback:
            out[path.name] = {"fatal": fatal, "traceback": traceback, "first": first}
    return out


def log_fault_lines(faults: dict[str, dict[str, int | str]], run_dir: Path) -> list[str]:
    """The report's lines: one per log with a [FATAL] line or a traceback, with the first of them."""
    return [f"  {run_dir / name}: {d['fatal']} [FATAL] line(s), {d['traceback']} traceback(s); first: {d['first']}"
            for name, d in faults.items()]
