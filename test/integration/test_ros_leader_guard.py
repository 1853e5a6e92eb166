"""leader.safety_filter across processes: the sensor emulator measures for the leader too, the leader node screens
its nav and polar and flies its profile through its filter; lockstep equals run_scenario bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from support.paths import ROOT
from support.procs import command_lines_of

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")
SCENARIO = ROOT / "config" / "scenarios" / "failed_follower_leader.yaml"


def _run(args: list[str], dom: int, run_dir: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(dom), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.run([RUN, "--domain-id", str(dom), "--log-dir", str(run_dir), *args], env=env,
                          capture_output=True, text=True, timeout=240.0, cwd=str(ROOT))


def _closest(states: np.ndarray) -> float:
    return float(np.hypot(*(states[:, 0, :2] - states[:, 1, :2]).T).min())


def test_the_leader_avoids_the_failed_follower_across_processes_as_in_process(domain_id: int, tmp_path: Path) -> None:
    """failed_follower_leader.yaml (ideal sensors): the leader keeps R_c from the failed F1, and the flight is
    run_scenario's, every state and command; its report counts what its filter did, no dropout."""
    out_json = tmp_path / "metrics.json"
    res = _run(["--scenario", str(SCENARIO), "--json", str(out_json)], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(SCENARIO)
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    assert _closest(rep["states"]) > 30.0
    lead = json.loads((tmp_path / "leader.json").read_text())
    assert lead["safety_interventions"] == ref.meta["leader_safety"]["safety_interventions"] > 0
    assert lead["safety_infeasible"] == 0 and lead["sensor_dropouts"] == 0 and lead["rejected_inputs"] == 0
    doc = json.loads(out_json.read_text())
    assert doc["leader_safety"]["safety_interventions"] == lead["safety_interventions"]
    assert command_lines_of(str(tmp_path)) == []


def test_noisy_late_sensing_of_the_leader_across_processes_equals_in_process(domain_id: int, tmp_path: Path) -> None:
    """The same on noisy sensors (1 m, 0.5 deg, 10 % dropout, rates estimated) delivered 0.1 s late at 5 Hz: the
    leader's own draws, its late polar compensated and its steps without one, as in-process, bit for bit."""
    raw = yaml.safe_load(SCENARIO.read_text(encoding="utf-8"))
    raw["sensors"] = {"range_noise_m": 1.0, "los_noise_deg": 0.5, "dropout_probability": 0.1, "rates": "estimated",
                      "latency_s": 0.1, "rate_hz": 5.0}
    path = tmp_path / "noisy.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    res = _run(["--scenario", str(path), "--mode", "nmpcf-m"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    ref = run_scenario(load_scenario(path), "nmpcf-m")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    lead = json.loads((tmp_path / "leader.json").read_text())
    assert lead["safety_interventions"] == ref.meta["leader_safety"]["safety_interventions"]
    assert lead["sensor_dropouts"] == 0


def test_a_pursuer_at_the_leader_is_avoided_across_processes_as_in_process(domain_id: int, tmp_path: Path) -> None:
    """intruder_pursuit_leader.yaml: the simulator node flies X1's pursuit of the leader by the core's rule, the
    leader node avoids it as run_scenario's leader does, every state and command; the launcher says what the
    leader's filter did and how close X1 came to the leader."""
    path = ROOT / "config" / "scenarios" / "intruder_pursuit_leader.yaml"
    res = _run(["--scenario", str(path), "--mode", "nmpcf-m"], domain_id, tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    ref = run_scenario(load_scenario(path), "nmpcf-m")
    rep = np.load(tmp_path / "simulator.npz")
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    saf, x1 = ref.meta["leader_safety"], ref.meta["intruders"]["X1"]
    assert x1["leader_distance_m"] > 30.0 and saf["safety_interventions"] > 0
    assert (f"leader: safety filter: {saf['safety_interventions']} steps changed, {saf['safety_infeasible']} "
            "infeasible, sensor dropouts 0") in res.stdout, res.stdout
    assert f"; to the leader {x1['leader_distance_m']:.2f} m at t = " in res.stdout, res.stdout
