"""Campaigns on real Dask processes: a `dask scheduler` and two `dask worker` processes started here give
the LocalCluster's rows bit for bit; a worker SIGKILLed mid-campaign loses no row and doubles none; Ctrl-C
leaves a consistent Parquet store that the next run completes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from nmpc_formation.campaign import TIMING_COLUMNS, ResultStore

BIN = Path(sys.executable).parent
CAMPAIGN = """\
name: dask-test
scenario: {scenario}
duration_s: 60.0
modes: [nmpcf, nmpcf-m]
seeds: {{start: 0, stop: 8}}
noise:
  - {{name: 1x, range_noise_m: 1.0, los_noise_deg: 0.5, dropout_probability: 0.1}}
"""


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory: pytest.TempPathFactory, root: Path) -> Path:
    path = tmp_path_factory.mktemp("campaign") / "c.yaml"
    path.write_text(CAMPAIGN.format(scenario=root / "config" / "scenarios" / "paper.yaml"))
    return path


def _cli(campaign: Path, out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "nmpc_formation.cli.campaign", str(campaign), "--out", str(out),
                             "--no-plots", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _rows(out: Path) -> dict[str, dict]:
    rows = ResultStore(out / "runs").rows()
    assert len(rows) == len({r["run_key"] for r in rows})
    return {r["run_key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


def _wait_for(predicate, what: str, timeout: float = 120.0) -> None:  # noqa: ANN001 - a test helper
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.2)


@pytest.fixture(scope="module")
def local_rows(campaign_file: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    out = tmp_path_factory.mktemp("local")
    proc = _cli(campaign_file, out, "--workers", "2")
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    rows = _rows(out)
    assert len(rows) == 16 and all(r["status"] == "ok" for r in rows.values())
    return rows


class _Cluster:
    def __init__(self, folder: Path) -> None:
        self.file = folder / "scheduler.json"
        common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
        self.scheduler = subprocess.Popen([str(BIN / "dask"), "scheduler", "--scheduler-file", str(self.file),
                                           "--host", "127.0.0.1", "--port", "0", "--no-dashboard"], **common)
        _wait_for(self.file.exists, "the scheduler file")
        self.workers = [subprocess.Popen([str(BIN / "dask"), "worker", "--scheduler-file", str(self.file),
                                          "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--host",
                                          "127.0.0.1", "--death-timeout", "60"], **common) for _ in range(2)]
        from distributed import Client

        with Client(self.address, timeout="30s") as c:
            _wait_for(lambda: len(c.scheduler_info()["workers"]) == 2, "two workers")

    @property
    def address(self) -> str:
        return str(json.loads(self.file.read_text())["address"])

    def close(self) -> None:
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[_Cluster]:
    c = _Cluster(tmp_path)
    try:
        yield c
    finally:
        c.close()


def test_a_real_scheduler_and_two_workers_give_the_local_rows_bit_for_bit(
        campaign_file: Path, local_rows: dict, cluster: _Cluster, tmp_path: Path) -> None:
    proc = _cli(campaign_file, tmp_path / "out", "--scheduler", cluster.address)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert _rows(tmp_path / "out") == local_rows


def test_a_worker_killed_mid_campaign_loses_and_doubles_no_row(
        campaign_file: Path, local_rows: dict, cluster: _Cluster, tmp_path: Path) -> None:
    proc = _cli(campaign_file, tmp_path / "out", "--scheduler", cluster.address)
    assert proc.stderr is not None
    line = ""
    while "flights," not in line:  # the first progress line: at least one flight done
        line = proc.stderr.readline()
        assert line or proc.poll() is None, "the campaign ended before any progress line"
    done = int(line.split(": ")[1].split("/")[0])
    os.killpg(cluster.workers[0].pid, signal.SIGKILL)  # the worker and its nanny, mid-campaign
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, line + err
    assert done < 16, f"the kill came after the last flight ({line.strip()})"
    assert _rows(tmp_path / "out") == local_rows


def test_ctrl_c_keeps_a_consistent_store_that_the_next_run_completes(
        campaign_file: Path, local_rows: dict, tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _cli(campaign_file, out, "--workers", "2")
    _wait_for(lambda: bool(ResultStore(out / "runs").parts()) or proc.poll() is not None, "the first saved rows")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    partial = _rows(out)
    if proc.returncode == 0:  # the campaign had finished before the signal: nothing to resume
        assert len(partial) == 16
    else:
        # the signal may come while the last rows are written or the cluster closes (both seen in CI: a traceback, -2)
        assert proc.returncode == 130 and "run the same command again" in err and "Traceback" not in err, err
        assert 0 < len(partial) <= 16 and all(local_rows[k] == r for k, r in partial.items())
    again = _cli(campaign_file, out, "--workers", "2")
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    assert _rows(out) == local_rows
