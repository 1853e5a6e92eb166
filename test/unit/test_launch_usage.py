"""The launcher's CPU and memory per process (launch.usage, /proc): what a busy node used, and the report's line."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

from nmpc_formation.launch.process import NodeProcess
from nmpc_formation.launch.report import usage_text
from nmpc_formation.launch.usage import Usage

BURN = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.4: pass\nx = bytearray(80 << 20)\n" \
       "time.sleep(30)\n"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_busy_process_is_sampled_with_its_cpu_and_peak_memory(tmp_path: Path) -> None:
    p = NodeProcess("follower F1", [sys.executable, "-c", BURN], tmp_path / "f1.log")
    p.start(dict(os.environ))
    try:
        usage = Usage()
        end = time.monotonic() + 20.0
        while time.monotonic() < end:
            usage.sample([p], force=True)
            s = usage.summary().get("follower F1")
            if s and s["cpu_s"] >= 0.4 and s["peak_rss_mib"] >= 80:
                break
            time.sleep(0.1)
        s = usage.summary()["follower F1"]
        assert 0.4 <= s["cpu_s"] < 5.0 and 80 <= s["peak_rss_mib"] < 400, s
        assert usage.summary()["launcher"]["cpu_s"] > 0
    finally:
        assert p.proc is not None
        p.proc.kill()
        p.proc.wait()
    usage.sample([p], force=True)  # a dead process keeps its last sample
    assert usage.summary()["follower F1"]["cpu_s"] >= 0.4
    usage.write(tmp_path / "processes.json")
    assert '"follower F1"' in (tmp_path / "processes.json").read_text()


def test_the_report_line_names_each_node_and_the_followers_median_and_max() -> None:
    line = usage_text({"simulator": {"cpu_s": 3.9, "peak_rss_mib": 180.2}, "follower F1": {"cpu_s": 7.0,
                       "peak_rss_mib": 194.0}, "follower F2": {"cpu_s": 8.5, "peak_rss_mib": 196.0},
                       "follower F3": {"cpu_s": 6.0, "peak_rss_mib": 190.0}})
    assert line == ("CPU and peak memory per process: simulator 3.9 s 180 MiB; followers median 7.0 s, max 8.5 s, "
                    "196 MiB each at most")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_process_caught_exiting_keeps_its_peak_memory(tmp_path: Path) -> None:
    """Issue 25: the report printed the simulator's peak memory as 0 MiB: read between poll() (alive) and its exit,
    /proc/PID/status has no VmHWM (memory released, or a zombie) and that sample replaced the good one."""
    p = NodeProcess("simulator", [sys.executable, "-c", "x = bytearray(60 << 20)\nimport time\ntime.sleep(30)\n"],
                    tmp_path / "sim.log")
    p.start(dict(os.environ))
    assert p.proc is not None
    try:
        usage = Usage()
        end = time.monotonic() + 20.0
        while time.monotonic() < end and usage.summary().get("simulator", {}).get("peak_rss_mib", 0.0) < 60:
            usage.sample([p], force=True)
            time.sleep(0.05)
        alive = usage.summary()["simulator"]["peak_rss_mib"]
        assert alive >= 60
        os.kill(p.proc.pid, 9)
        while Path(f"/proc/{p.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
            time.sleep(0.01)
        p.proc.poll = lambda: None  # type: ignore[method-assign]  # the race: poll() said alive just before
        usage.sample([p], force=True)
        assert usage.summary()["simulator"]["peak_rss_mib"] == alive
    finally:
        del p.proc.poll
        p.proc.kill()
        p.proc.wait()


def test_a_node_never_sampled_with_its_memory_is_n_a_not_0_mib() -> None:
    line = usage_text({"simulator": {"cpu_s": 0.0, "peak_rss_mib": 0.0}, "leader": {"cpu_s": 1.0,
                       "peak_rss_mib": 150.4}})
    assert line == ("CPU and peak memory per process: simulator 0.0 s memory n/a (not sampled alive); "
                    "leader 1.0 s 150 MiB")
