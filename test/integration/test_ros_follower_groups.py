"""--followers-per-process: followers that share a process fly exactly as when each has its own.

    scripts/test.sh test/integration/test_ros_follower_groups.py -s
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.observer import Observer
from support.faults.system import Domain
from support.paths import ROOT
from support.procs import command_lines_of, run_formation

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")


def _run(args: list[str], dom: int, run_dir: Path, timeout: float = 400.0) -> subprocess.CompletedProcess[str]:
    return run_formation(args, dom, run_dir, timeout)


def test_two_followers_in_one_process_equal_the_in_process_flight(domain_id: int, tmp_path: Path) -> None:
    res = _run(["--followers-per-process", "2", "--duration", "60", "--json", str(tmp_path / "m.json")],
               domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (tmp_path / "followers_F1,F2.log").exists() and not (tmp_path / "follower_F1.log").exists()
    sc = load_scenario(truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 60.0,
                                         tmp_path / "ref.yaml"))
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert (rep["command_source"] == 0).all()
    doc = json.loads((tmp_path / "m.json").read_text())
    for f in ("F1", "F2"):  # each member its own report, as in a process of its own
        s = json.loads((tmp_path / f"follower_{f}.json").read_text())
        assert s["name"] == f and s["steps_solved"] == sc.steps and s["rejected_inputs"] == 0
        assert doc["ros"]["followers"][f]["steps_solved"] == sc.steps
    assert command_lines_of(str(tmp_path)) == []


def test_realtime_a_group_holds_its_intents_loses_none_and_ends_quietly_on_ctrl_c(domain: Domain,
                                                                                  tmp_path: Path) -> None:
    """Realtime, the paper's two followers in one process (ros.slack): the member that answers first holds its
    intent until the other has answered too, and the intents that come in meanwhile wait raw (ros.intent_hub).
    Each follower still gets every intent the other sent (one a step solved; the last one or two may still be on
    their way at Ctrl-C) and never loses the link after the first step. Ctrl-C mid-flight, once both have solved
    MIN_SOLVED steps (their /diagnostics say so; a loaded machine solves fewer a second, so the test waits for the
    traffic instead of counting what a fixed time gave): the reports are written and no member prints a traceback
    on the way out (nothing is taken from DDS once the context is shut down)."""
    min_solved = 30
    obs = Observer(0.1)
    try:
        proc = subprocess.Popen([RUN, "--domain-id", str(domain.id), "--log-dir", str(tmp_path), "--realtime",
                                 "--followers-per-process", "2"], env=domain.env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, cwd=str(ROOT))

        def solved(f: str) -> int:
            seen = obs.values(f"/{f}/follower")
            return int(seen[max(seen)].get("steps_solved", 0)) if seen else 0

        obs.spin_until(lambda: min(solved("F1"), solved("F2")) >= min_solved or proc.poll() is not None, 120.0,
                       f"both followers to solve {min_solved} steps")
        assert proc.poll() is None, "run_formation.sh ended before the followers had solved enough steps"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        obs.close()
    assert proc.returncode == 130, err
    logs = {p.name: p.read_text() for p in tmp_path.glob("*.log")}
    assert "followers_F1,F2.log" in logs and not [n for n, text in logs.items() if "Traceback" in text]
    rep = {f: json.loads((tmp_path / f"follower_{f}.json").read_text()) for f in ("F1", "F2")}
    for me, other in (("F1", "F2"), ("F2", "F1")):
        sent = rep[other]["steps_solved"]
        got = rep[me]["received_by_input"][f"intent:{other}"]
        print(me, "got", got, "of", sent, "from", other, "slack", rep[me]["slack_runs"], rep[me]["slack_forced"])
        assert sent >= min_solved and sent - 2 <= got <= sent
        assert not [s for s in rep[me]["switches"] if s.get("state") == "lost" and s["step"] > 1]
    runs = rep["F1"]["slack_runs"]
    assert runs == rep["F2"]["slack_runs"] >= rep["F1"]["steps_solved"] // 2  # one Slack for the process


def test_thirty_two_followers_eight_to_a_process_connect_and_equal_in_process(domain_id: int, tmp_path: Path) -> None:
    """One process each, 32 followers are 36 DDS participants, more than LOCALHOST discovery's 32 (3 were never
    matched); 8 to a process they are 8. The first 10 s, lockstep, against the in-process flight."""
    path = str(ROOT / "config" / "scenarios" / "thirty_two_followers.yaml")
    res = _run(["--scenario", path, "--followers-per-process", "8", "--duration", "10"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert len(list(tmp_path.glob("followers_*.log"))) == 4
    sc = load_scenario(truncate_scenario(path, 10.0, tmp_path / "ref.yaml"))
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "simulator.npz")
    assert rep["states"].shape == (101, 33, 4)
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert (rep["command_source"] == 0).all()


def test_a_group_shares_its_intent_readers_and_a_late_listener_flies_as_in_process(domain_id: int,
                                                                                       tmp_path: Path) -> None:
    """16 followers, 8 to a process (ros.intent_hub: one reader per intent topic for the group). In the first 5 s
    members begin to listen to followers another member of their group already reads (t = 3.1, 3.8 s): the hub
    hands them the intents it kept, as a TRANSIENT_LOCAL writer would a new reader (stopping is unit-tested,
    test_intent_hub). The flight equals the in-process one bit for bit."""
    path = str(ROOT / "config" / "scenarios" / "sixteen_followers.yaml")
    res = _run(["--scenario", path, "--followers-per-process", "8", "--duration", "5"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(truncate_scenario(path, 5.0, tmp_path / "ref.yaml"))
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert (rep["command_source"] == 0).all()
    reports = [json.loads((tmp_path / f"follower_F{i}.json").read_text()) for i in range(1, 17)]
    assert all(r["steps_solved"] == sc.steps and r["rejected_inputs"] == 0 for r in reports)
    replayed = {r["name"]: r["intents_replayed"] for r in reports if r["intents_replayed"]}
    changes = sum(r["listening_changes"] for r in reports)
    print("intents replayed", replayed, "listening changes", changes)
    assert len(replayed) >= 4 and all(n > 0 for n in replayed.values())
    assert changes >= len(replayed)  # each of them began to listen in flight


def test_a_group_with_a_member_not_in_the_scenario_is_one_line_and_exit_2(domain_id: int) -> None:
    import sys

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    res = subprocess.run([sys.executable, "-m", "nmpc_formation.ros.follower_group", "F1", "F9", "--ros-args", "-p",
                          f"scenario:={ROOT / 'config' / 'scenarios' / 'paper.yaml'}"], env=env, capture_output=True,
                         text=True, timeout=120, cwd=str(ROOT))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines()[-1] == ("follower_group: parameter 'name' = 'F9': must be one of F1, F2 "
                                                   "(the scenario's followers)")
    assert "Traceback" not in res.stderr
