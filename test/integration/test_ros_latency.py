"""Realtime latency as the simulator measures it (core ``step_latency``): truth of step k published -> command of
step k arrived, on the simulator's monotonic clock. Figures exist for every vehicle and agree with the commands
the simulator applied; a follower frozen by SIGSTOP misses exactly the steps it was frozen for. Bounds are
generous: the machine is shared, so nothing here depends on its speed."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nmpc_formation.core.step_latency import LATE, MISSING, ON_TIME
from support.paths import ROOT
from support.procs import pids_of, wait_until_ready

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")
BOUND_MS = 5000.0
"""No command of a 10 Hz run comes 5 s after its truth unless something is broken (a generous bound)."""


def _env(dom: int) -> dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _check_record(run_dir: Path, doc: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """Every vehicle has figures, positive and bounded, and missing <=> the simulator applied no command of k."""
    rep = np.load(run_dir / "simulator.npz")
    names = [str(n) for n in rep["names"]]
    lat = doc["ros"]["latency"]
    assert lat == json.loads(str(rep["latency"]))
    assert lat["deadline_ms"] == pytest.approx(100.0)
    st, stamp = rep["command_status"], rep["command_stamp"]
    steps = st.shape[0]
    k = np.arange(steps)[:, None]
    assert ((st == MISSING) == (stamp != k)).all()  # missing exactly where no command of the step was applied
    assert ((st == MISSING) | (rep["command_source"] == 0)).all()  # not missing: a fresh command was flown
    d = rep["command_arrival_wall_s"] - rep["step_publish_wall_s"][:-1, None]
    for i, n in enumerate(names):
        s = lat["vehicles"][n]
        assert s["steps"] == steps
        assert 0.0 < s["latency_p50_ms"] <= s["latency_p99_ms"] <= s["latency_max_ms"] < BOUND_MS
        assert s["missed_deadlines"] == s["late_commands"] + s["missing_commands"]
        assert s["missing_commands"] == int((st[:, i] == MISSING).sum())
        assert s["late_commands"] == int((st[:, i] == LATE).sum())
        on = st[:, i] == ON_TIME
        assert (d[on, i] <= 0.1).all() and (d[st[:, i] == LATE, i] > 0.1).all()
        assert s["latency_p50_ms"] == pytest.approx(np.nanpercentile(d[:, i], 50) * 1e3)
    return rep, lat


def test_realtime_latency_per_vehicle_from_the_simulators_clock(domain_id: int, tmp_path: Path) -> None:
    out_json = tmp_path / "metrics.json"
    res = subprocess.run([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path), "--realtime",
                          "--duration", "6", "--json", str(out_json)], env=_env(domain_id), capture_output=True,
                         text=True, timeout=240.0, cwd=str(ROOT))
    assert res.returncode == 0, res.stdout + res.stderr
    assert "on the simulator's clock" in res.stdout
    doc = json.loads(out_json.read_text())
    _check_record(tmp_path, doc)
    assert set(doc["ros"]["latency"]["vehicles"]) == {"leader", "F1", "F2"}
    for s in doc["ros"]["followers"].values():  # the followers' own figures: solve time, no second latency
        assert "latency_p50_ms" not in s and "missed_deadlines" not in s and s["solve_time_p50_ms"] > 0


def test_a_follower_frozen_for_a_second_misses_exactly_those_steps(domain_id: int, tmp_path: Path) -> None:
    out_json = tmp_path / "metrics.json"
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path), "--realtime",
                             "--duration", "12", "--json", str(out_json)], env=_env(domain_id),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    victims: list[int] = []
    try:
        wait_until_ready(proc)
        victims = pids_of(str(tmp_path), "follower_node", "follower_F2.json")
        assert len(victims) == 1
        time.sleep(0.3 + 3.0)  # the settle (settle_s), then 3 s of flight
        t_stop = time.monotonic()
        os.kill(victims[0], signal.SIGSTOP)
        time.sleep(1.5)
        t_cont = time.monotonic()
        os.kill(victims[0], signal.SIGCONT)
        out, err = proc.communicate(timeout=120)
    finally:
        for pid in victims:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out + err
    rep, lat = _check_record(tmp_path, json.loads(out_json.read_text()))
    t0 = float(rep["run_start_wall_s"])
    pub, app = rep["step_publish_wall_s"][:-1] + t0, rep["step_applied_wall_s"] + t0
    missing = set(np.flatnonzero(rep["command_status"][:, 2] == MISSING).tolist())  # column 2: F2
    frozen = set(np.flatnonzero((pub > t_stop) & (app < t_cont)).tolist())
    assert len(frozen) >= 5, (t_stop - t0, t_cont - t0)  # 1.5 s at 10 Hz, even on a busy machine
    assert frozen <= missing  # every step published and applied while F2 was frozen: missing
    near = set(range(min(frozen) - 3, max(frozen) + 4))  # a solve cut by the stop, the catch-up after it
    f1 = set(np.flatnonzero(rep["command_status"][:, 1] == MISSING).tolist())
    # elsewhere F2 misses about as often as F1, which shares the machine's load (a loaded run missed more of both)
    assert len(missing - near) <= len(f1) + 6, (sorted(missing - near), sorted(f1))
    assert lat["vehicles"]["F2"]["missing_commands"] == len(missing)
    assert len(f1 & frozen) <= 2  # F1 flew on meanwhile


def test_a_killed_follower_misses_every_step_after_its_death(domain_id: int, tmp_path: Path) -> None:
    """Realtime, --kill F2@3 --keep-going: every command of F2 from its death to the end is missing, none late."""
    out_json = tmp_path / "metrics.json"
    res = subprocess.run([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path), "--realtime",
                          "--duration", "8", "--kill", "F2@3", "--keep-going", "--json", str(out_json)],
                         env=_env(domain_id), capture_output=True, text=True, timeout=240.0, cwd=str(ROOT))
    assert res.returncode == 0, res.stdout + res.stderr
    doc = json.loads(out_json.read_text())
    rep = np.load(tmp_path / "simulator.npz")
    st = rep["command_status"]
    missing = np.flatnonzero(st[:, 2] == MISSING)
    first = int(missing[missing >= 25].min())  # the kill at /clock 3 s, seen by the launcher a little later
    assert 25 <= first <= 45, missing
    assert (st[first:, 2] == MISSING).all()  # dead: nothing after
    assert (rep["command_source"][first + 6:, 2] == 2).all()  # held 0.5 s, then straight to the end
    s = doc["ros"]["latency"]["vehicles"]["F2"]
    assert s["missing_commands"] == len(missing) and s["missing_commands"] >= 80 - first
    assert s["latency_max_ms"] < BOUND_MS
    _check_record(tmp_path, doc)
