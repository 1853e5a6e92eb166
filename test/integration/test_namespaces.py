"""Two teams in one ROS domain, one in the root namespace and one in /team2 (issue 11: relative topic names).

Before, every topic name was absolute: ``-r __ns:=/F1`` did nothing for them, and two runs in one domain would
have written the same /clock, truth and commands. Now the nodes create the team's topics by relative names and a
follower its own relative to ``<team>/<name>``, which also names it (no ``name`` parameter from the launcher).
Asserted, with both launchers flying at once in the same domain (the root team in auto with intents, the
/team2 team in NMPCF-M): each flight equals its in-process run to 1e-6 m, and no node refused anything, so
neither team saw the other's /clock or sensors (a second /clock writer is refused and counted by every reader).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import ros_env, truncate_scenario
from support.paths import ROOT

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")


def test_two_teams_in_one_domain_fly_apart_and_each_equals_its_in_process_run(domain_id: int,
                                                                             tmp_path: Path) -> None:
    sc_path = truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 8.0, tmp_path / "s.yaml")
    sc = load_scenario(sc_path)
    teams = {"": ("auto", []), "/team2": ("nmpcf-m", ["--no-intent"])}
    procs = {}
    for ns, (mode, extra) in teams.items():
        d = tmp_path / (ns.strip("/") or "root")
        args = [RUN, "--scenario", sc_path, "--domain-id", str(domain_id), "--log-dir", str(d), "--mode", mode,
                "--json", str(d / "out.json"), *extra] + (["--namespace", ns] if ns else [])
        procs[ns] = subprocess.Popen(args, env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, cwd=str(ROOT))
    outs = {ns: p.communicate(timeout=240) for ns, p in procs.items()}
    for ns, p in procs.items():
        assert p.returncode == 0, (ns, outs[ns])
    for ns, (mode, _) in teams.items():
        d = tmp_path / (ns.strip("/") or "root")
        ref = run_scenario(sc, mode)
        states = np.load(d / "simulator.npz")["states"]
        print(ns or "/", mode, "max |ROS - in-process| =", float(np.abs(states - ref.states).max()), "m")
        assert np.abs(states - ref.states).max() <= 1e-6
        ros = json.loads((d / "out.json").read_text())["ros"]
        for f in ("F1", "F2"):
            assert ros["followers"][f]["steps_solved"] == sc.steps
            assert ros["followers"][f]["rejected_inputs"] == 0, (ns, f, ros["followers"][f]["rejected_by_input"])
        for node in ("leader", "sensor_emulator"):
            counts = json.loads((d / f"{node}.json").read_text())
            assert counts["rejected_inputs"] == 0, (ns, node, counts)
    # the two flights differ (auto with intents against NMPCF-M): they are not one run seen twice
    a = np.load(tmp_path / "root" / "simulator.npz")["states"]
    b = np.load(tmp_path / "team2" / "simulator.npz")["states"]
    assert np.abs(a - b).max() > 1.0


def test_a_bad_namespace_is_one_line_and_exit_2(tmp_path: Path) -> None:
    res = subprocess.run([RUN, "--namespace", "team 2", "--log-dir", str(tmp_path)], capture_output=True,
                         text=True, timeout=60, cwd=str(ROOT))
    assert res.returncode == 2
    assert "--namespace 'team 2': must be a ROS namespace such as /team2" in res.stderr
    assert "Traceback" not in res.stderr
