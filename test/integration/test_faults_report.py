"""The launcher's final report lists every refusal of every node (issue 10, item 3).

The followers and the simulator always left their counts in a report file; the leader's and the sensor
emulator's reached the launcher only through the last /diagnostics its monitor happened to get (on a busy
machine it can miss them, and a status published before the last refusal says nothing of it). Now every node
writes its final counts, per input and reason, into the run's folder when it stops (``leader.json``,
``sensor_emulator.json``), and the report reads them after every node has stopped. Here a forger sends the
leader a /clock jump and its "confirmation" and a rogue sends the simulator 30 commands for F1 (10 pre-stamped
50+ steps ahead, 10 of 1e300 m/s^2, 10 with a NaN): the report must name both nodes, the input and the reason,
with the exact counts, in its lines and in its JSON.

    scripts/test.sh test/integration/test_faults_report.py -s
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from nmpc_formation.launch import truncate_scenario
from support.faults.system import Domain, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")


def test_the_final_report_names_every_refusal_of_the_leader_and_the_simulator(tmp_path: Path) -> None:
    d = Domain()
    sc_path = truncate_scenario(PAPER, 10.0, tmp_path / "scenario.yaml")
    procs = []
    try:
        # 4 matches: the leader, F1, F2 and the launcher's monitor read /clock
        procs.append(subprocess.Popen(python_module(
            "support.faults.forge", "--scenario", sc_path, "--after-step", "20", "--clock", "98", "99",
            "--matches", "4", "--wait-s", "90"), env=d.env, stdout=subprocess.PIPE, text=True, cwd=str(ROOT)))
        procs.append(subprocess.Popen(python_module(
            "support.faults.rogue", "--scenario", sc_path, "--vehicle", "F1", "--mode", "command", "--count",
            "30", "--rate", "100", "--stamp-offset", "50", "--after-step", "10", "--wait-s", "90"),
            env=d.env, stdout=subprocess.PIPE, text=True, cwd=str(ROOT)))
        res = subprocess.run([sys.executable, "-m", "nmpc_formation.launch", "--scenario", sc_path,
                              "--domain-id", str(d.id), "--wait-for", "/forger", "--wait-for", "/rogue",
                              "--log-dir", str(tmp_path / "run"),
                              # steps spaced 0.1 s apart (the rogue's 30 commands take 0.3 s from step 10): a flat
                              # out lockstep flight of 10 s had ended after 18 of them on a fast machine (and 29 before)
                              "--pace", "1",
                              "--json", str(tmp_path / "out.json")],
                             env=d.env, capture_output=True, text=True, timeout=180, cwd=str(ROOT))
        sent = [json.loads(p.communicate(timeout=60)[0].strip().splitlines()[-1]) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
        d.close()
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("  refused by")]
    print("\n".join(lines), "\nforger", sent[0], "\nrogue", sent[1])
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert sent[0]["clock_sent"] == 2 and sent[0]["acked"] is True
    assert sent[1]["sent"] == 30 and sent[1]["sent_by_kind"] == {"future": 10, "huge": 10, "nan": 10}
    assert sent[1]["acked"] is True
    assert "  refused by leader: clock: not_the_source 2" in lines
    assert "  refused by simulator: commands of F1: beyond_u_max 10, future_step 10, malformed 10" in lines
    refusals = json.loads((tmp_path / "out.json").read_text())["ros"]["refusals"]
    assert refusals["leader"] == {"refused_by_input": {"clock": {"not_the_source": 2}}}
    assert refusals["simulator"] == {"commands": {"F1": {"beyond_u_max": 10, "future_step": 10, "malformed": 10}}}
    assert "sensor_emulator" not in refusals  # nothing was sent on the truth: a file that says 0, not a guess
    for f in ("F1", "F2"):
        assert refusals[f]["rejected_by_input"] == {"clock": 2}
    leader = json.loads((tmp_path / "run" / "leader.json").read_text())
    assert leader["rejected_inputs"] == 2 and leader["step"] == 99
    emulator = json.loads((tmp_path / "run" / "sensor_emulator.json").read_text())
    assert emulator["rejected_inputs"] == 0 and emulator["refused_by_input"] == {}
