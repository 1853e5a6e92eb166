"""JSBSim truth across processes (issue 26): the simulator node flies the scenario's aircraft through
``make_truth`` as ``run_scenario`` does, lockstep equal to the in-process flight bit for bit; the truth topics carry
the FDM's altitude, attitude and body rates; a truth that cannot go on ends the run in one line, exit 1."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("jsbsim")

from nmpc_formation.bag import load_run  # noqa: E402
from nmpc_formation.bag.reader import open_bag  # noqa: E402
from nmpc_formation.core.scenario import load_scenario  # noqa: E402
from nmpc_formation.core.simulator import run_scenario  # noqa: E402
from nmpc_formation.core.world import canonical_states  # noqa: E402
from nmpc_formation.interfaces import codec, topics  # noqa: E402
from nmpc_formation.launch import truncate_scenario  # noqa: E402
from support.paths import ROOT  # noqa: E402
from support.procs import command_lines_of, run_formation  # noqa: E402

pytestmark = pytest.mark.ros

JSBSIM = ROOT / "config" / "scenarios" / "paper_jsbsim.yaml"


_run = run_formation


def test_lockstep_cubs_equal_in_process_and_the_truth_topic_carries_the_bank(domain_id: int, tmp_path: Path) -> None:
    """paper_jsbsim cut to 15 s (mission I, the leader's turn: a_N up to 10.5 m/s^2), recorded: the simulator's
    states and commands are run_scenario's bit for bit, so is what the bag's truth topics decode to, and the
    leader's truth attitude banks left as it turns."""
    bag = tmp_path / "bag"
    res = _run(["--scenario", str(JSBSIM), "--duration", "15", "--record", str(bag)], domain_id, tmp_path / "run")
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(truncate_scenario(str(JSBSIM), 15.0, tmp_path / "ref.yaml"))
    assert sc.truth.model == "jsbsim" and sc.steps == 150
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "run" / "simulator.npz")
    assert rep["states"].shape == ref.states.shape and rep["commands"].shape == ref.commands.shape
    assert np.array_equal(rep["states"], ref.states)  # bit for bit (the point-mass tests allow 1e-6 m)
    assert np.array_equal(rep["commands"], ref.commands)
    assert (rep["command_source"] == 0).all()  # every command fresh: nothing held, nothing lost
    assert command_lines_of(str(tmp_path)) == []

    b = load_run(bag)  # the ground track the truth topics carry is the simulator's, float for float
    assert b.missing == {} and b.refused == {}
    assert np.array_equal(b.states[:, :, :2], ref.states[:, :, :2])
    assert np.array_equal(b.states[:, :, 2], ref.states[:, :, 2])
    assert np.array_equal(b.states[:, :, 3], np.stack([canonical_states(s) for s in ref.states])[:, :, 3])
    with open_bag(bag) as r:
        poses = {n: np.full((sc.steps + 1, 10), np.nan) for n in sc.names}
        for conn, _, raw in r.messages([topics.truth(n) for n in sc.names]):
            name = next(n for n in sc.names if topics.truth(n) == conn.topic)
            k, pose = codec.truth_pose_from_msg(r.decode(raw, conn.msgtype), name, sc.controller.dt)
            poses[name][k] = pose
    assert all(np.isfinite(p).all() for p in poses.values())  # every step of every vehicle
    lead = poses["leader"]
    roll = np.degrees(lead[:, 1])
    assert roll.min() < -30.0  # a left bank (a_N > 0: counter-clockwise) of 30+ deg in the turn
    assert roll.max() < 50.0 + 1.0  # inside the autopilot's 50 deg
    assert np.abs(lead[:, 0] - 300.0).max() < 30.0  # altitude as z: held about 300 m
    assert lead[:, 6].max() > 0.1  # yaw rate about body z (up) of the counter-clockwise turn [rad/s]
    # the heading (yaw of the attitude) follows the ground track within a few degrees (sideslip, no wind)
    d = np.degrees(np.angle(np.exp(1j * (lead[:, 3] - ref.states[:, 0, 3]))))
    assert np.abs(d).max() < 10.0, np.abs(d).max()
    # the velocity in the twist is the ground track's: V and gamma from it (math.hypot and atan2, as the FDM
    # wrapper; numpy's hypot may differ in the last bit) are the states'
    assert [math.hypot(vn, ve) for ve, vn in lead[:, 7:9]] == ref.states[:, 0, 2].tolist()
    assert [math.atan2(vn, ve) for ve, vn in lead[:, 7:9]] == ref.states[:, 0, 3].tolist()



def test_lockstep_cubs_trading_height_for_speed_equal_in_process(domain_id: int, tmp_path: Path) -> None:
    """paper_jsbsim_energy cut to 8 s: F1 dives to join (the autopilot's energy trade, inside the simulator node's
    truth as in-process); states and commands bit for bit, and the truth topic's altitude shows the dive."""
    energy = JSBSIM.parent / "paper_jsbsim_energy.yaml"
    bag = tmp_path / "bag"
    res = _run(["--scenario", str(energy), "--duration", "8", "--record", str(bag)], domain_id, tmp_path / "run")
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(truncate_scenario(str(energy), 8.0, tmp_path / "ref.yaml"))
    assert sc.truth.energy_band == 40.0
    ref = run_scenario(sc, "auto")
    rep = np.load(tmp_path / "run" / "simulator.npz")
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    assert ref.commands[:, 1, 0].max() > 0.9  # F1 asks more a_T than the Cub's throttle gives (0.7)
    with open_bag(bag) as r:
        h = [codec.truth_pose_from_msg(r.decode(raw, conn.msgtype), "F1", sc.controller.dt)[1][0]
             for conn, _, raw in r.messages([topics.truth("F1")])]
    # measured 6.2 m below by 8 s: it dived for it, within the 40 m band
    assert len(h) == sc.steps + 1 and 300.0 - min(h) > 3.0
    assert 300.0 - min(h) < 40.0 + 3.0


def test_lockstep_intruder_cub_equals_in_process(domain_id: int, tmp_path: Path) -> None:
    """intruder_crossing_jsbsim cut to 31 s (X1, a J3Cub of its own, crosses F1's path at 30 s): the simulator node
    flies the intruder's FDM as run_scenario does, states and commands bit for bit, and its report gives X1's
    closest approach as the in-process flight's meta."""
    src = ROOT / "config" / "scenarios" / "intruder_crossing_jsbsim.yaml"
    res = _run(["--scenario", str(src), "--duration", "31", "--mode", "nmpcf-m"], domain_id, tmp_path / "run")
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(truncate_scenario(str(src), 31.0, tmp_path / "ref.yaml"))
    assert sc.truth.model == "jsbsim" and sc.all_names[-1] == "X1"
    ref = run_scenario(sc, "nmpcf-m")
    rep = np.load(tmp_path / "run" / "simulator.npz")
    assert rep["states"].shape == ref.states.shape == (311, 4, 4)
    assert np.array_equal(rep["states"], ref.states)
    assert np.array_equal(rep["commands"], ref.commands)
    assert abs(float(ref.states[:, -1, 2].min()) - 40.0) < 0.5  # X1 flew at its own speed
    assert command_lines_of(str(tmp_path)) == []


def test_a_cub_flown_into_the_ground_ends_the_run_in_one_line(domain_id: int, tmp_path: Path) -> None:
    """truth.altitude_m 3: the leader's turn puts it on the ground within seconds: run_formation.sh exits 1 with one
    line naming the vehicle, the other nodes are stopped, no traceback anywhere."""
    doc = yaml.safe_load(JSBSIM.read_text(encoding="utf-8"))
    doc["truth"]["altitude_m"] = 3.0
    low = tmp_path / "low.yaml"
    low.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    run_dir = tmp_path / "run"
    res = _run(["--scenario", str(low), "--duration", "20"], domain_id, run_dir)
    assert res.returncode == 1, res.stdout + res.stderr
    said = [line for line in res.stdout.splitlines() if "the flight failed" in line]
    assert len(said) == 1, res.stdout
    assert said[0].startswith("run_formation: the flight failed: truth: leader (J3Cub) hit the ground"), said
    sim = (run_dir / "simulator.log").read_text(encoding="utf-8")
    assert sum("the flight failed: truth: leader (J3Cub) hit the ground" in x for x in sim.splitlines()) == 1
    assert not (run_dir / "simulator.npz").exists()  # no results of a flight that failed
    for text in [res.stdout, res.stderr, *(p.read_text(encoding="utf-8") for p in run_dir.glob("*.log"))]:
        assert "Traceback" not in text and "Exception" not in text, text
    assert command_lines_of(str(tmp_path)) == []
    t = float(said[0].rsplit("t = ", 1)[1].split()[0])
    assert 0.0 < t < 20.0 and math.isfinite(t)
