"""scripts/run_formation.sh end to end: lockstep equals the in-process run, comm failure, four followers,
realtime, Ctrl-C. Every run in its own ROS_DOMAIN_ID with localhost discovery; values asserted, not timing."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.paths import ROOT
from support.procs import command_lines_of, pids_of, wait_until_ready

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")
POSITION_KEYS = ("terminal_range_error_m", "terminal_slot_error_m", "min_distance_m", "max_abs_u_mps2")



def _env(dom: int) -> dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _run(args: list[str], dom: int, run_dir: Path, timeout: float = 240.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([RUN, "--domain-id", str(dom), "--log-dir", str(run_dir), *args], env=_env(dom),
                          capture_output=True, text=True, timeout=timeout, cwd=str(ROOT))


def _assert_same_metrics(ros: list[dict[str, Any]], ref: list[dict[str, Any]]) -> None:
    assert [m["name"] for m in ros] == [m["name"] for m in ref]
    for a, b in zip(ros, ref):
        assert a["team_min_distance_m"] == pytest.approx(b["team_min_distance_m"], abs=1e-6)
        for f, e in b["followers"].items():
            for key in POSITION_KEYS:
                assert a["followers"][f][key] == pytest.approx(e[key], abs=1e-6), (a["name"], f, key)


def test_lockstep_paper_equals_in_process_and_leaves_no_process(domain_id: int, tmp_path: Path) -> None:
    out_json = tmp_path / "metrics.json"
    res = _run(["--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].startswith("run_formation: scenario paper")
    assert any(line.startswith("mission follower") for line in lines)  # the format_table header
    assert sum(1 for line in lines if line.split()[:2] in (["I", "F1"], ["III", "F2"])) == 2
    assert command_lines_of(str(tmp_path)) == []

    sc = load_scenario(ROOT / "config" / "scenarios" / "paper.yaml")
    ref = run_scenario(sc, "auto")
    doc = json.loads(out_json.read_text())
    assert doc["scenario"] == "paper" and doc["mode"] == "auto"
    _assert_same_metrics(doc["missions"], mission_metrics(sc, ref.states, ref.commands))
    rep = np.load(tmp_path / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert doc["ros"]["held_commands"] == 0 and doc["ros"]["straight_commands"] == 0
    for f in ("F1", "F2"):
        s = doc["ros"]["followers"][f]
        assert s["steps_solved"] == sc.steps
        assert s["rejected_inputs"] == 0
        assert [e for e in s["switches"] if "mode_to" in e] == []  # the link never dropped: NMPCF throughout


class _DiagListener:
    """An rclpy node in the test's domain collecting the followers' /diagnostics statuses; a run that must be heard
    from step 0 passes ``--wait-for`` ``NAME`` (it says ready once it heard the paper's nodes: ros.ready_beacon)."""

    NAME = "/test_diag_listener"

    def __init__(self, dom: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        from nmpc_formation.interfaces import topics
        from nmpc_formation.ros import qos
        from nmpc_formation.ros.ready_beacon import ReadyBeacon

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=dom)
        self.node = rclpy.create_node("test_diag_listener", context=self.ctx)
        self.statuses: list[tuple[str, dict[str, str]]] = []
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on, qos.DIAGNOSTICS)
        self.beacon = ReadyBeacon(self.node, ("/simulator", "/leader", "/sensor_emulator", "/F1/follower",
                                              "/F2/follower"))
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _on(self, msg: Any) -> None:
        for st in msg.status:
            self.beacon.heard(st.name)
            if st.name.endswith("/follower"):  # its level under "_level" (0 OK, 1 WARN, 2 ERROR)
                self.statuses.append((st.name, {"_level": str(ord(st.level)), **{kv.key: kv.value
                                                                                for kv in st.values}}))

    def _spin(self) -> None:
        while not self.stop:
            self.ex.spin_once(timeout_sec=0.1)
            self.beacon.tick()

    def close(self) -> None:
        import rclpy

        self.stop = True
        self.thread.join(5.0)
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def test_comm_failure_at_20s_switches_to_nmpcf_m_within_one_step(domain_id: int, tmp_path: Path) -> None:
    listener = _DiagListener(domain_id)
    try:
        out_json = tmp_path / "metrics.json"
        res = _run(["--comm-failure-at", "20", "--duration", "40", "--json", str(out_json),
                    "--wait-for", _DiagListener.NAME], domain_id, tmp_path)
    finally:
        listener.close()
    assert res.returncode == 0, res.stdout + res.stderr
    assert "nmpcf -> nmpcf-m" in res.stdout
    doc = json.loads(out_json.read_text())
    assert doc["ros"]["team_min_distance_m"] >= 30.0
    for f in ("F1", "F2"):
        seen = [(int(v["step"]), v["active_mode"], v["link"]) for name, v in listener.statuses
                if name == f"/{f}/follower" and int(v["step"]) >= 0]
        assert seen, f"no /diagnostics of {f}"
        before = {m for k, m, _ in seen if k < 200}
        after = [(k, m, link) for k, m, link in seen if k >= 200]
        assert before == {"nmpcf"}
        assert after[0][0] <= 201 and after[0][1] == "nmpcf-m" and after[0][2].startswith("lost")
        assert {m for _, m, _ in after} == {"nmpcf-m"}
        switches = [e for e in doc["ros"]["followers"][f]["switches"] if "mode_to" in e]
        assert switches == [{"t_s": 20.0, "step": 200, "mode_from": "nmpcf", "mode_to": "nmpcf-m"}]
    # and the run is still the in-process one with the same radio failure
    sc = load_scenario(truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 40.0,
                                         tmp_path / "ref.yaml"))
    ref = run_scenario(dataclasses.replace(sc, comm_failure_at=20.0), "auto")
    _assert_same_metrics(doc["missions"], mission_metrics(sc, ref.states, ref.commands))


SCENARIOS = ROOT / "config" / "scenarios"


def _intruder_scenario(tmp_path: Path, **controller: object) -> Path:
    """intruder_head_on.yaml to 40 s (X1 passes F1 at 30 s), with ``controller`` keys changed."""
    import yaml

    path = Path(truncate_scenario(str(SCENARIOS / "intruder_head_on.yaml"), 40.0, tmp_path / "intruder.yaml"))
    raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    raw["controller"].update(controller)
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def _assert_lockstep_is_in_process(sc: Any, run_dir: Path, doc: dict[str, Any]) -> Any:
    """simulator.npz equals run_scenario bit for bit (states and applied commands, intruders included); the JSON's
    separations, intruders and safety counts are the in-process document's. Returns the in-process Series."""
    from nmpc_formation.core.results import results_json

    ref = run_scenario(sc, "auto")
    rep = np.load(run_dir / "simulator.npz")
    assert tuple(rep["names"]) == sc.all_names == ref.names
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    want = results_json(sc, ref, "auto")
    assert doc["intruders"] == want["intruders"] and doc["safety"] == want["safety"]
    assert [m["team_min_distance_m"] for m in doc["missions"]] == [m["team_min_distance_m"] for m in want["missions"]]
    return ref


def test_lockstep_with_an_intruder_equals_in_process_bit_for_bit_and_records_it(domain_id: int,
                                                                                 tmp_path: Path) -> None:
    """intruder_head_on.yaml as shipped (mu = 1e4, filter on: the NMPC alone keeps X1 at 43.5 m): the simulator
    flies X1, the emulator measures it for both followers, the recorder has its truth, the report its approach."""
    path = _intruder_scenario(tmp_path)
    out_json, bag = tmp_path / "metrics.json", tmp_path / "bag"
    res = _run(["--scenario", str(path), "--json", str(out_json), "--record", str(bag)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(path)
    doc = json.loads(out_json.read_text())
    ref = _assert_lockstep_is_in_process(sc, tmp_path, doc)
    x1 = doc["intruders"]["X1"]
    assert x1["follower"] == "F1" and x1["min_distance_m"] > 40.0, x1
    # the separations count X1: mission I's closest pair is F1 and X1
    assert doc["missions"][0]["team_min_distance_m"] == pytest.approx(x1["min_distance_m"])
    assert f"intruder X1: closest approach {x1['min_distance_m']:.2f} m to F1" in res.stdout
    assert ref.meta["safety"]["F1"]["safety_interventions"] == 0  # the filter idle, across processes too
    assert "/X1/truth/odom" in (bag / "metadata.yaml").read_text(encoding="utf-8")
    from nmpc_formation.bag import load_run
    from nmpc_formation.core.metrics import intruder_approach

    b = load_run(bag)  # read back, the bag has X1's truth and what it flew: the in-process run's
    assert b.names == sc.all_names and b.missing == {}
    assert np.array_equal(b.states[..., :3], ref.states[..., :3]) and np.array_equal(b.commands, ref.commands)
    assert np.abs((b.states[..., 3] - ref.states[..., 3] + np.pi) % (2 * np.pi) - np.pi).max() < 1e-12  # quaternion
    assert intruder_approach(b.states, len(sc.followers), b.names) == doc["intruders"]
    assert command_lines_of(str(tmp_path)) == []


def test_lockstep_with_a_pursuing_intruder_equals_in_process_bit_for_bit(domain_id: int, tmp_path: Path) -> None:
    """intruder_pursuit.yaml to 30 s: X1 steers at the nearest follower (core noncooperative.pursuit_command, of the
    simulator's truth), so its command depends on the team's flight: lockstep flies it as run_scenario does."""
    path = Path(truncate_scenario(str(SCENARIOS / "intruder_pursuit.yaml"), 30.0, tmp_path / "pursuit.yaml"))
    out_json = tmp_path / "metrics.json"
    res = _run(["--scenario", str(path), "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(path)
    ref = _assert_lockstep_is_in_process(sc, tmp_path, json.loads(out_json.read_text()))
    assert np.any(ref.commands[:, 3, 1] != 0.0)  # it turned: a pursuit, not a straight line


def test_the_safety_filter_status_is_on_the_followers_diagnostics_and_in_the_report(domain_id: int,
                                                                                    tmp_path: Path) -> None:
    """mu = 0: only the filter keeps X1 from F1 (in-process 30.9 m, 19 steps changed, 8 infeasible, auto):
    F1's /diagnostics counts them, says WARN while infeasible, the launcher's report and JSON count them. Teammates
    bounded at 1 g: the leader's intent plans harder at times (F1 33 steps, F2 69 raised to 2 g; X1 is at 2 g
    throughout, so the filter's own counts are those without the bound), and the monitor's count crosses too."""
    path = _intruder_scenario(tmp_path, mu=0.0, safety_teammate_accel_max_mps2=9.81)
    listener = _DiagListener(domain_id)
    try:
        out_json = tmp_path / "metrics.json"
        res = _run(["--scenario", str(path), "--json", str(out_json), "--wait-for", _DiagListener.NAME],
                   domain_id, tmp_path)
    finally:
        listener.close()
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(path)
    doc = json.loads(out_json.read_text())
    ref = _assert_lockstep_is_in_process(sc, tmp_path, doc)
    counts = ref.meta["safety"]["F1"]
    assert counts["safety_interventions"] > 0 and counts["safety_infeasible"] > 0, counts
    assert counts["safety_raised"] > 0 and ref.meta["safety"]["F2"]["safety_raised"] > 0, ref.meta["safety"]
    assert doc["intruders"]["X1"]["min_distance_m"] > 30.0
    f1 = [v for name, v in listener.statuses if name == "/F1/follower" and int(v["step"]) >= 0]
    assert f1 and {"safety_interventions", "safety_infeasible", "safety_active", "safety_barrier_min_m"} <= set(f1[-1])
    assert int(f1[-1]["safety_interventions"]) == counts["safety_interventions"]
    assert int(f1[-1]["safety_infeasible"]) == counts["safety_infeasible"]
    assert int(f1[-1]["safety_raised"]) == counts["safety_raised"]
    assert any(v["safety_active"] == "true" for v in f1)
    assert all(v["_level"] != "0" for v in f1 if v["safety_infeasible_now"] == "true")  # WARN while infeasible
    assert float(f1[-1]["safety_barrier_min_m"]) < 0.0  # the worst barrier: an infeasible step's
    rep = doc["ros"]["followers"]["F1"]
    assert (rep["safety_interventions"], rep["safety_infeasible"], rep["safety_raised"]) == (
        counts["safety_interventions"], counts["safety_infeasible"], counts["safety_raised"])
    assert ("F1: 400 steps" in res.stdout and f"safety filter: {counts['safety_interventions']} steps changed, "
            f"{counts['safety_infeasible']} infeasible, {counts['safety_raised']} with a teammate at 2 g" in res.stdout)


def test_a_failed_follower_across_processes_flies_as_in_process(domain_id: int, tmp_path: Path) -> None:
    """paper.yaml with followers.F1.fails_at_s: 20 (to 30 s): from step 200 F1 flies straight (core.noncooperative),
    its node solves and sends nothing; F2 loses its link to F1 and flies on; the flight equals run_scenario."""
    import yaml

    path = Path(truncate_scenario(str(SCENARIOS / "paper.yaml"), 30.0, tmp_path / "failed.yaml"))
    raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    raw["followers"]["F1"]["fails_at_s"] = 20.0
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    out_json = tmp_path / "metrics.json"
    res = _run(["--scenario", str(path), "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(path)
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    assert np.all(rep["commands"][200:, 1] == 0.0) and np.any(rep["commands"][:200, 1] != 0.0)
    doc = json.loads(out_json.read_text())
    assert doc["ros"]["followers"]["F1"]["steps_solved"] == 200
    assert doc["ros"]["held_commands"] == 0 and doc["ros"]["straight_commands"] == 0


def test_four_followers_fly_without_collision(domain_id: int, tmp_path: Path) -> None:
    out_json = tmp_path / "metrics.json"
    res = _run(["--scenario", str(ROOT / "config" / "scenarios" / "four_followers.yaml"), "--duration", "100",
                "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    doc = json.loads(out_json.read_text())
    assert set(doc["missions"][0]["followers"]) == {"F1", "F2", "F3", "F4"}
    assert doc["ros"]["team_min_distance_m"] > doc["ros"]["collision_radius_m"] == 30.0
    assert all(s["steps_solved"] == 1000 for s in doc["ros"]["followers"].values())
    assert command_lines_of(str(tmp_path)) == []


def test_realtime_reports_latency_and_deadlines(domain_id: int, tmp_path: Path) -> None:
    out_json = tmp_path / "metrics.json"
    res = _run(["--realtime", "--duration", "6", "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "latency p50" in res.stdout
    doc = json.loads(out_json.read_text())
    assert doc["ros"]["timing"] == "realtime"
    for s in doc["ros"]["followers"].values():
        assert 0 < s["steps_solved"] <= 60
    for s in doc["ros"]["latency"]["vehicles"].values():  # the simulator's (test_ros_latency.py for the rest)
        assert s["latency_p50_ms"] > 0.0 and s["latency_p99_ms"] >= s["latency_p50_ms"]
        assert isinstance(s["missed_deadlines"], int) and s["missed_deadlines"] >= 0
    assert command_lines_of(str(tmp_path)) == []


def test_realtime_at_twice_real_time_the_leader_flies_every_step(domain_id: int, tmp_path: Path) -> None:
    """The leader flies each step /clock announces: at realtime_factor 2 a wall timer at dt flew only about
    half of them (98 of 200 leader commands held before the fix)."""
    res = _run(["--realtime", "--realtime-factor", "2", "--duration", "10"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    src = np.load(tmp_path / "simulator.npz")["command_source"]
    assert src.shape == (100, 3)
    assert (src[10:, 0] == 0).mean() >= 0.95, np.nonzero(src[:, 0])  # after the first second: fresh (old: half)
    assert (src[10:, 1:] == 0).mean() > 0.8  # the followers keep up too (a late one is held for its step)


def test_lockstep_pace_spaces_the_steps_in_wall_time_and_flies_the_same(domain_id: int, tmp_path: Path) -> None:
    """--pace 4: 10 s of the paper in no less than 2.5 s of wall time (unpaced it flies in about 0.5 s here), each
    step published no sooner than dt / 4 after the last, and still every command waited for: the lockstep
    flight equals the in-process one."""
    res = _run(["--pace", "4", "--duration", "10"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    rep = np.load(tmp_path / "simulator.npz")
    gaps = np.diff(rep["step_publish_wall_s"])
    assert gaps.shape == (100,) and gaps.min() >= 0.025 - 1e-3, gaps.min()  # dt / pace, less the timer's grain
    assert float(rep["wall_time_s"]) >= 2.5 - 0.1
    assert (rep["command_source"] == 0).all()
    sc = load_scenario(truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 10.0,
                                         tmp_path / "ref.yaml"))
    ref = run_scenario(sc, "auto")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6


def test_a_node_that_dies_fails_the_run_and_the_rest_is_stopped(domain_id: int, tmp_path: Path) -> None:
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path)], env=_env(domain_id),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    wait_until_ready(proc)
    victims = pids_of(str(tmp_path), "follower_node", "follower_F2.json")
    assert len(victims) == 1
    os.kill(victims[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, out + err
    assert "node 'follower F2' died" in err
    assert command_lines_of(str(tmp_path)) == []


def test_keep_going_flies_on_without_a_killed_follower(domain_id: int, tmp_path: Path) -> None:
    """Lockstep, --kill F2@5 --keep-going: the simulator waits command_timeout_s for F2, then holds, then
    flies it straight to the end; F1 and the leader fly on; the launcher reports the outage, exit 0."""
    out_json = tmp_path / "metrics.json"
    res = _run(["--duration", "12", "--kill", "F2@5", "--keep-going", "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    # the launcher notices the death on its next poll of /clock: 5.0 or 5.1 s (seen both on a clean clone), as the
    # outage's start below may be anywhere in 5.0-5.2 s
    assert re.search(r"node 'follower F2' died at t = 5\.[0-2] s \(exit -9\) \(--kill\); the run goes on",
                     res.stderr), res.stderr
    assert "F2: no report" in res.stdout
    ros = json.loads(out_json.read_text())["ros"]
    assert [(e["node"], e["event"]) for e in ros["node_events"]] == [("follower F2", "killed"),
                                                                     ("follower F2", "died")]
    spells = [o for o in ros["outages"] if o["vehicle"] == "F2"]
    assert len(spells) == 1 and spells[0]["end_s"] is None and spells[0]["back_in_slot_s"] is None
    assert 5.0 <= spells[0]["start_s"] <= 5.2 and spells[0]["held_s"] == pytest.approx(0.5)
    src = np.load(tmp_path / "simulator.npz")["command_source"]
    assert (src[:, :2] == 0).all()  # the leader and F1: every command fresh (lockstep)
    assert ros["followers"]["F1"]["steps_solved"] == 120
    assert command_lines_of(str(tmp_path)) == []


def _wait_gone(marker: str, timeout: float) -> list[str]:
    """Poll until no process mentions ``marker`` (bounded); what is left then."""
    end = time.monotonic() + timeout
    while command_lines_of(marker) and time.monotonic() < end:
        time.sleep(0.2)
    return command_lines_of(marker)


@pytest.mark.parametrize("how", ["SIGKILL to the launcher", "SIGTERM to the launcher"])
def test_a_stopped_follower_does_not_outlive_its_launcher(domain_id: int, tmp_path: Path, how: str) -> None:
    """Issue 10 item 6: F1 frozen with SIGSTOP, then the launcher killed. Its SIGTERM (and the kernel's
    parent-death SIGTERM) stayed pending on the stopped process, which outlived the launcher for good; now the
    launcher follows each SIGINT/SIGTERM with SIGCONT and its reaper stops every group if it dies by SIGKILL."""
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path), "--duration", "60"],
                            env=_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=str(ROOT))
    try:
        wait_until_ready(proc)
        victims = pids_of(str(tmp_path), "follower_node", "follower_F1.json")
        assert len(victims) == 1
        os.kill(victims[0], signal.SIGSTOP)
        proc.send_signal(signal.SIGKILL if how.startswith("SIGKILL") else signal.SIGTERM)
        proc.communicate(timeout=60)
        left = _wait_gone(str(tmp_path), 30.0)
    finally:
        for pid in pids_of(str(tmp_path)):  # never leave a stopped process behind, whatever the outcome
            os.kill(pid, signal.SIGKILL)
    assert left == []


def test_keep_going_with_every_vehicle_dead_ends_the_run(domain_id: int, tmp_path: Path) -> None:
    """Issue 10 item 6: --keep-going and every vehicle's node killed: the lockstep simulator advanced one step per
    command_timeout_s (5 s; the 40 s scenario would take 32 min); now the launcher says so and ends (exit 1)."""
    res = _run(["--duration", "40", "--keep-going", "--kill", "leader@2", "--kill", "F1@2", "--kill", "F2@2"],
               domain_id, tmp_path, timeout=120.0)
    assert res.returncode == 1, res.stdout + res.stderr
    assert ("every vehicle's node is dead (follower F1, follower F2, leader) and none is restarting: "
            "nothing is left to fly, ending the run at t = ") in res.stderr
    assert res.stderr.count("died at t = ") == 3
    assert command_lines_of(str(tmp_path)) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_stops_every_process(domain_id: int, tmp_path: Path, sig: int) -> None:
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path)], env=_env(domain_id),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    assert proc.stdout is not None
    first = proc.stdout.readline()
    assert first.startswith("run_formation: scenario paper")
    ready = ""
    while "every node ready" not in ready:
        ready = proc.stdout.readline()
        assert ready, "run_formation.sh ended before every node was ready"
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    assert "interrupted" in err
    assert command_lines_of(str(tmp_path)) == []


def test_leader_intent_switch_service_off_then_on(domain_id: int, tmp_path: Path) -> None:
    """auto: the leader's intent switched off at runtime -> NMPCF-M; switched on again -> NMPCF."""
    import rclpy
    from std_srvs.srv import SetBool

    from nmpc_formation.interfaces import topics

    listener = _DiagListener(domain_id)
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(tmp_path), "--duration", "60"],
                            env=_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=str(ROOT))
    node = rclpy.create_node("test_switch", context=listener.ctx)
    client = node.create_client(SetBool, topics.LEADER_INTENT_SWITCH)
    calls: list[Any] = []

    def f1_step() -> int:
        steps = [int(v["step"]) for name, v in list(listener.statuses) if name == "/F1/follower"]
        return max(steps, default=-1)

    def switch(on: bool) -> int:
        assert client.wait_for_service(timeout_sec=20.0)
        fut = client.call_async(SetBool.Request(data=on))
        end = time.monotonic() + 20
        while not fut.done() and time.monotonic() < end:
            time.sleep(0.05)
        assert fut.done() and fut.result().success
        calls.append(f1_step())
        return calls[-1]

    try:
        listener.ex.add_node(node)
        end = time.monotonic() + 60
        while f1_step() < 100 and time.monotonic() < end:
            time.sleep(0.05)
        k_off = switch(False)
        while f1_step() < k_off + 100 and time.monotonic() < end + 60:
            time.sleep(0.05)
        k_on = switch(True)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        listener.close()
    assert proc.returncode == 0, err
    modes = [(int(v["step"]), v["active_mode"]) for name, v in listener.statuses
             if name == "/F1/follower" and int(v["step"]) >= 0]
    seq = [m for i, (_, m) in enumerate(modes) if i == 0 or modes[i - 1][1] != m]
    assert seq == ["nmpcf", "nmpcf-m", "nmpcf"]
    k_lost = next(k for k, m in modes if m == "nmpcf-m")
    k_back = next(k for k, m in modes if m == "nmpcf" and k > k_lost)
    assert k_lost >= 100 and k_back - k_lost >= 50  # off after step 100, for about 100 steps
    assert k_on >= k_off + 100


def test_lockstep_with_noise_dropout_and_estimated_rates_equals_in_process(domain_id: int, tmp_path: Path) -> None:
    """Same random numbers in the same order (sensor emulator), dropouts as NaN, the rate filter onboard."""
    res = _run(["--scenario", str(ROOT / "config" / "scenarios" / "paper_noisy.yaml"), "--duration", "30",
                "--mode", "nmpcf-m"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(tmp_path / "scenario.yaml")
    assert sc.sensors.dropout > 0 and sc.sensors.rates == "estimated"
    ref = run_scenario(sc, "nmpcf-m")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert np.abs(rep["commands"] - ref.commands).max() <= 1e-9
