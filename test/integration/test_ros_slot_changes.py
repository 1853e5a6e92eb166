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
from support.faults.system import python_module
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


HOSTILE = """
import sys, time, rclpy
from nmpc_formation.ros import convert, qos
from nmpc_formation.interfaces import topics
from sensor_msgs.msg import JointState
big_n, flood_n, a1, a2, b1, b2 = int(sys.argv[1]), int(sys.argv[2]), *map(float, sys.argv[3:7])
orig, swap = {"F1": (a1, a2), "F2": (b1, b2)}, {"F1": (b1, b2), "F2": (a1, a2)}
big = {f"X{i:07d}": (100.0, 0.1) for i in range(big_n)}
rclpy.init()
node = rclpy.create_node("hostile_ground_station")
req = node.create_publisher(JointState, topics.relative(topics.FORMATION_SLOTS), qos.SLOTS)
rogue = node.create_publisher(JointState, topics.relative(topics.slots("leader")), qos.SLOTS)
end = time.monotonic() + 60
while (req.get_subscription_count() < 1 or rogue.get_subscription_count() < 2) and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
req.publish(convert.slots_to_msg("leader", 5_000_000_000, swap))  # valid: the one change flown, from 5 s
rogue.publish(convert.slots_to_msg("leader", 0, big))  # oversized, on the followers' relay topic
rogue.publish(convert.slots_to_msg("leader", 8_000_000_000, orig))  # a valid relay the leader never made
time.sleep(0.2)
req.publish(convert.slots_to_msg("leader", 0, big))  # oversized
time.sleep(0.5)  # (delivered before the flood: a keep-last writer would drop it for the flood's samples)
sent = 0
t0 = time.monotonic()
for i in range(flood_n):  # valid requests at 1 kHz, stamped 5.1 .. 14.9 s: each too soon after the first
    req.publish(convert.slots_to_msg("leader", 5_100_000_000 + (i % 98) * 100_000_000, orig if i % 2 else swap))
    sent += 1
    time.sleep(max(0.0, t0 + (i + 1) * 1e-3 - time.monotonic()))
print(f"sent {sent} flood requests in {time.monotonic() - t0:.2f} s", flush=True)
time.sleep(3.0)
"""


def test_the_slot_channel_under_attack_changes_nothing_but_the_one_valid_change(domain_id: int,
                                                                               tmp_path: Path) -> None:
    """Issue 25, in one lockstep flight of 15 s (auto): a valid side swap from 5 s through the leader; on the
    followers' /leader/slots a 20,000-name relay and a valid relay from 8 s that the leader never made; then a
    request of 20,000 names (640 KB) to the leader and 2,000 valid requests at 1 kHz (each within 10 s of the swap,
    or after the flight's end by the time it comes).

    The flight equals the in-process one with the swap alone; the leader relayed once and counted the rest; the
    followers refused the oversized relay and the unannounced one; no log grew beyond 20 KB."""
    sc_path = truncate_scenario(str(PAPER), 15.0, tmp_path / "s.yaml")
    sc = parse_scenario(read_yaml(sc_path))
    (a, b) = (sc.missions[0].slots["F1"], sc.missions[0].slots["F2"])
    swap = {"F1": b, "F2": a}
    hostile = subprocess.Popen([str(ROOT / ".venv" / "bin" / "python"), "-c", HOSTILE, "20000", "2000",
                                *(str(v) for v in (*a, *b))], env=ros_env(domain_id), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    run = subprocess.run([RUN, "--scenario", sc_path, "--domain-id", str(domain_id), "--log-dir", str(tmp_path),
                          "--mode", "auto"], env=ros_env(domain_id), capture_output=True, text=True, timeout=240,
                         cwd=str(ROOT))
    h_out, h_err = hostile.communicate(timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert hostile.returncode == 0 and "sent 2000 flood requests" in h_out, h_err[-2000:]
    leader = json.loads((tmp_path / "leader.json").read_text())
    refused = leader["refused_by_input"].get("slots", {})
    reports = {f.name: json.loads((tmp_path / f"follower_{f.name}.json").read_text()) for f in sc.followers}
    logs = {p.name: p.stat().st_size for p in sorted(tmp_path.glob("*.log"))}
    states = np.load(tmp_path / "simulator.npz")["states"]
    ref = run_scenario(sc, "auto", slot_requests=[(5.0, swap)])
    diff = float(np.abs(states - ref.states).max())
    print(f"leader: relayed {len(leader['slot_relays'])} (kept), refused {refused}; report "
          f"{(tmp_path / 'leader.json').stat().st_size} bytes; followers flew "
          f"{ {n: [r['step'] for r in rep['slot_requests']] for n, rep in reports.items()} }, refused "
          f"{ {n: rep['rejected_by_input'] for n, rep in reports.items()} }; logs {logs}; max |ROS - in-process with "
          f"the swap alone| = {diff:.3g} m; {h_out.strip()}")
    assert [r["step"] for r in leader["slot_relays"]] == [50] and leader["slot_requests_relayed"] == 1
    assert refused["too_large"] == 1 and refused["too_soon"] >= 1
    assert set(refused) <= {"too_large", "too_soon", "after_the_end"}
    assert (tmp_path / "leader.json").stat().st_size < 5000
    text = (tmp_path / "leader.log").read_text()
    assert "flying on: slot request of 640056 bytes: at most 704 bytes for 2 followers" in text
    assert "X0000001" not in text
    for name, rep in reports.items():
        assert [r["step"] for r in rep["slot_requests"]] == [50] and rep["slot_requests_flown"] == 1, name
        assert rep["rejected_by_input"] == {"slots": 1, "slots_not_announced": 1}, rep["rejected_by_input"]
    assert max(logs.values()) < 20_000, logs
    assert np.abs(ref.states[-1] - run_scenario(sc, "auto").states[-1]).max() > 10.0  # the swap is flown ...
    assert diff <= 1e-6  # ... and nothing else


def test_without_a_rate_limit_a_flood_of_valid_changes_keeps_reports_and_logs_bounded(domain_id: int,
                                                                                      tmp_path: Path) -> None:
    """Issue 25: 10,000 valid requests at 1 kHz grew the leader's report to 1.40 MB and each follower log to 1.25 MB.
    With the rate limit off (``slot_min_interval_s: 0``, a --config-dir) 2,000 at 1 kHz in a realtime flight: every
    one relayed and flown is counted, the reports keep the last MAX_KEPT (64), no log grows beyond 20 KB."""
    import shutil

    from nmpc_formation.core.slot_changes import MAX_KEPT

    cfg = tmp_path / "cfg"
    shutil.copytree(ROOT / "config", cfg)
    leader_yaml = cfg / "ros" / "leader.yaml"
    leader_yaml.write_text(leader_yaml.read_text().replace("slot_min_interval_s: 10.0", "slot_min_interval_s: 0.0"))
    sc_path = truncate_scenario(str(PAPER), 8.0, tmp_path / "s.yaml")
    flood = subprocess.Popen(python_module("support.faults.slot_attack", "flood", "--domain-id", str(domain_id),
                                           "--scenario", sc_path, "--count", "2000", "--rate", "1000", "--after", "1"),
                             env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             cwd=str(ROOT))
    run = subprocess.run([RUN, "--scenario", sc_path, "--domain-id", str(domain_id), "--log-dir", str(tmp_path),
                          "--mode", "auto", "--realtime", "--config-dir", str(cfg)], env=ros_env(domain_id),
                         capture_output=True, text=True, timeout=240, cwd=str(ROOT))
    out, err = flood.communicate(timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "slot_attack flood: sent 2000" in out, err[-2000:]
    leader = json.loads((tmp_path / "leader.json").read_text())
    logs = {p.name: p.stat().st_size for p in sorted(tmp_path.glob("*.log"))}
    flown = {f: json.loads((tmp_path / f"follower_{f}.json").read_text()) for f in ("F1", "F2")}
    print(f"relayed {leader.get('slot_requests_relayed')}, kept {len(leader['slot_relays'])} (report "
          f"{(tmp_path / 'leader.json').stat().st_size} B), flown "
          f"{ {f: (r.get('slot_requests_flown'), len(r['slot_requests'])) for f, r in flown.items()} }; logs {logs}")
    assert leader["slot_requests_relayed"] > 500  # (reliable keep-last 10: a writer this fast loses some)
    assert len(leader["slot_relays"]) == MAX_KEPT and (tmp_path / "leader.json").stat().st_size < 20_000
    for rep in flown.values():
        assert rep["slot_requests_flown"] > 500 and len(rep["slot_requests"]) == MAX_KEPT
    assert max(logs.values()) < 20_000, logs
