"""Bytes that are no message on the subscriptions rclpy used to decode itself (issue 25): "dropped uncounted and each
writes a multi-line rcutils error (about 34 KB per node log in 10 s)". The leader's and the followers' /clock and
the simulator's /diagnostics (its readiness phase) were decoded by rclpy: rmw dropped what it could not
deserialize, counted nowhere, and left its error set, which rcutils reported in a 12-line "This error state is
being overwritten" block on stderr (the node log) at every next one. Now they are taken raw and read by the
project's codecs: each one is refused, counted per input (the leader's report, each follower's rejected_by_input,
the simulator's rejected_inputs) and logged in one line at most every 5 s; the flight is the fault-free one.

    .venv/bin/python -m pytest -q -s -p no:cacheprovider test/integration/test_faults_malformed_bytes.py
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.system import Domain, FormationRun, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
CLOCK_N, DIAG_N = 120, 30


def test_malformed_bytes_on_clock_and_diagnostics_are_refused_counted_and_logged_once(tmp_path: Path,
                                                                                      domain: Domain) -> None:
    sc_path = truncate_scenario(PAPER, 30.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    run = FormationRun(sc_path, tmp_path, domain.env, wait_for=("/rogue",))
    rogue = None
    try:
        run.start()
        rogue = subprocess.Popen(python_module("support.faults.rogue", "--scenario", sc_path, "--mode", "bytes",
                                               "--count", str(CLOCK_N), "--count-diag", str(DIAG_N), "--rate", "200",
                                               "--after-step", "5", "--wait-s", "60", "--slots"),
                                 env=domain.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 cwd=str(ROOT))
        code = run.wait(120.0)
        out, err = rogue.communicate(timeout=60.0)
        run.wait_reports()
    finally:
        if rogue is not None and rogue.poll() is None:
            rogue.kill()
            rogue.wait()
        run.stop()
    assert code == 0, run.logs()
    got = json.loads(out.strip().splitlines()[-1])
    print("rogue", got)
    assert got["sent_by_kind"] == {"/diagnostics": DIAG_N, "/clock": CLOCK_N, "/formation/slots": CLOCK_N,
                                   "/leader/slots": CLOCK_N} and got["acked"] is True, err
    leader = json.loads((tmp_path / "leader.json").read_text())
    print("leader refused", leader["refused_by_input"])
    assert leader["refused_by_input"]["clock"] == {"malformed": CLOCK_N}  # before: none (dropped by rmw)
    rep = run.report()
    for f in ("F1", "F2"):
        print(f, "rejected", rep.followers[f]["rejected_by_input"])
        assert rep.followers[f]["rejected_by_input"]["clock"] == CLOCK_N  # before: none
    sim = np.load(tmp_path / "simulator.npz")
    assert int(sim["rejected"]) == DIAG_N  # before: 0
    # one line per 5 s at most, never rcutils' 12-line block. (The slot topics, still decoded by rclpy, are where
    # rmw still drops garbage uncounted; alone they no longer alternate two errors, so rcutils prints nothing.)
    for log in sorted(tmp_path.glob("*.log")):
        text = log.read_text(encoding="utf-8", errors="replace")
        assert "rcutils" not in text and "error state is being overwritten" not in text, (log.name, text[:2000])
        lines = [ln for ln in text.splitlines()
                 if "not a valid serialized message" in ln or "refused /diagnostics" in ln]
        assert len(lines) <= 3, (log.name, lines)
        assert all(len(ln) <= 300 for ln in lines), lines
    ref = run_scenario(sc, "auto")
    assert (rep.source == 0).all()
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)
