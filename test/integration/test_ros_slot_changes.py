"""Formation change in flight across processes (issue 14 item 4): a ground station (``formation-slots``) asks the
leader of a lockstep flight of a V of 8 for the echelon; the leader relays it, the followers fly it from the
relayed step, and the flight equals the in-process run with the same request; without radio nothing is relayed
and the scenario's missions are flown."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.scenario import load_scenario, parse_scenario, read_yaml, truncate_document
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.slot_changes import mission_slots
from nmpc_formation.launch import ros_env, truncate_scenario
from support.paths import PAPER, ROOT, SCENARIOS

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")
SLOTS = str(ROOT / ".venv" / "bin" / "formation-slots")
ECHELON = "M2 echelon right"


def _v_of_eight(path: Path, duration: float) -> str:
    """v_to_echelon's V alone for ``duration`` s behind a leader flying straight; its echelon stays a mission of
    the file only beyond the flight's end, so that the ground station can name it (``--mission``)."""
    data = read_yaml(SCENARIOS / "v_to_echelon.yaml")
    data["leader"]["acceleration"] = {"tangential": {"type": "constant", "value": 0.0},
                                      "normal": {"type": "constant", "value": 0.0}}
    truncate_document(data, duration)
    data["missions"].append({"name": ECHELON, "start_s": duration, "end_s": duration + 0.1,
                             "slots": read_yaml(SCENARIOS / "v_to_echelon.yaml")["missions"][1]["slots"]})
    data["duration_s"] = duration + 0.1
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return str(path)


def _fly(domain_id: int, sc_path: str, d: Path, request: list[str], extra: list[str],
         timeout_s: float) -> tuple[subprocess.CompletedProcess[str], tuple[int, str, str]]:
    """The ground station first (it publishes once the leader is there), then the launcher; both to their end."""
    env = ros_env(domain_id)
    gs = subprocess.Popen([SLOTS, "--scenario", sc_path, "--domain-id", str(domain_id), "--timeout", str(timeout_s),
                           *request], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          cwd=str(ROOT))
    run = subprocess.run([RUN, "--scenario", sc_path, "--domain-id", str(domain_id), "--log-dir", str(d),
                          *extra], env=env, capture_output=True, text=True, timeout=240, cwd=str(ROOT))
    out, err = gs.communicate(timeout=timeout_s + 30)
    return run, (gs.returncode, out, err)


def test_a_v_of_eight_changes_to_an_echelon_in_flight_as_in_process(domain_id: int, tmp_path: Path) -> None:
    """run_formation.sh --slot-change 2:MISSION: its ground station (formation-slots) asks for the echelon."""
    t0 = time.monotonic()
    sc_path = _v_of_eight(tmp_path / "v8.yaml", 5.0)
    sc = load_scenario(sc_path)
    echelon = mission_slots(sc, ECHELON)
    run = subprocess.run([RUN, "--scenario", sc_path, "--domain-id", str(domain_id), "--log-dir", str(tmp_path),
                          "--mode", "auto", "--slot-change", f"2:{ECHELON}"], env=ros_env(domain_id),
                         capture_output=True, text=True, timeout=240, cwd=str(ROOT))
    assert run.returncode == 0, run.stderr[-3000:]
    assert f"ground station 1: the slots of '{ECHELON}' from t = 2 s requested" in run.stdout
    station = (tmp_path / "ground_station_1.log").read_text()
    assert "relayed by leader: the followers fly the new slots from t = 2.0 s (step 20)" in station, station
    leader = json.loads((tmp_path / "leader.json").read_text())
    assert [r["step"] for r in leader["slot_relays"]] == [20]
    assert leader["rejected_inputs"] == 0
    margins = []
    for f in sc.followers:
        rep = json.loads((tmp_path / f"follower_{f.name}.json").read_text())
        assert [(r["step"], r["from_step"]) for r in rep["slot_requests"]] == [(20, 20)], f.name
        margins.append(rep["slot_requests"][0]["margin_steps"])
        assert rep["rejected_inputs"] == 0, rep["rejected_by_input"]
    states = np.load(tmp_path / "simulator.npz")["states"]
    ref = run_scenario(sc, "auto", slot_requests=[(2.0, echelon)])
    plain = run_scenario(sc, "auto")
    diff = float(np.abs(states - ref.states).max())
    sep = float(min_pair_distance(states).min())
    print(f"max |ROS - in-process| = {diff:.3g} m; min separation {sep:.1f} m; relay ahead of the followers' last "
          f"solved step by {min(margins)}..{max(margins)} steps; test {time.monotonic() - t0:.1f} s")
    assert diff <= 1e-6
    assert np.array_equal(ref.states[:21], plain.states[:21])  # the change applies from step 20 on ...
    assert np.abs(ref.commands[20:] - plain.commands[20:]).max() > 1.0  # ... and changes what is flown
    assert sep >= sc.controller.collision_radius


BAD_REQUEST = """
import sys, time, rclpy
from nmpc_formation.ros import convert, qos
from nmpc_formation.interfaces import topics
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("bad_ground_station")
pub = node.create_publisher(JointState, topics.relative(topics.FORMATION_SLOTS), qos.SLOTS)
end = time.monotonic() + 60
while pub.get_subscription_count() == 0 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
pub.publish(convert.slots_to_msg("leader", 0, {"F1": (100.0, 0.1), "F2": (110.0, 0.1)}))  # 10 m apart
time.sleep(3.0)
"""


def test_without_radio_the_request_is_not_relayed_and_the_missions_are_flown(domain_id: int,
                                                                            tmp_path: Path) -> None:
    """Also a bad request (two slots 10 m apart, R_c 30 m): the leader refuses and counts it and flies on."""
    sc_path = truncate_scenario(str(PAPER), 3.0, tmp_path / "s.yaml")
    sc = parse_scenario(read_yaml(sc_path))
    bad = subprocess.Popen([str(ROOT / ".venv" / "bin" / "python"), "-c", BAD_REQUEST], env=ros_env(domain_id),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    run, (rc, out, err) = _fly(domain_id, sc_path, tmp_path, ["--slots", "F1=100,-20", "F2=100,20", "--at", "1.0"],
                               ["--mode", "nmpcf-m", "--no-intent"], 60.0)
    bad.communicate(timeout=90)
    assert run.returncode == 0, run.stderr[-3000:]
    assert rc == 1 and "not relayed: the leader's intent is off the air" in err, (out, err)
    leader = json.loads((tmp_path / "leader.json").read_text())
    assert leader["slot_relays"] == [] and leader["slot_requests_not_relayed"] == 1
    assert leader["refused_by_input"] == {"slots": {"too_close": 1}}
    assert "slot request refused (1 refusals so far), flying on: slot request: two slots (or a slot and the " \
           "leader) 10.0 m apart: must be at least R_c = 30 m" in (tmp_path / "leader.log").read_text()
    states = np.load(tmp_path / "simulator.npz")["states"]
    assert np.abs(states - run_scenario(sc, "nmpcf-m").states).max() <= 1e-6
