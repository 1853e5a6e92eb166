"""Core run -> bag -> arrays: states, commands and Table 4 metrics survive both storages exactly."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from nmpc_formation.bag import load_run, open_bag, series_to_bag
from nmpc_formation.bag.series import MODE_KEY
from nmpc_formation.core.metrics import format_table, mission_metrics
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import canonical_states
from nmpc_formation.interfaces import topics
from support.paths import ROOT


def short_text() -> str:
    """The paper scenario cut to 6 s with three 2 s missions and a 2 s horizon (fast)."""
    data = yaml.safe_load((ROOT / "config/scenarios/paper.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 6.0
    data["controller"]["horizon_steps"] = 20
    for i, m in enumerate(data["missions"]):
        m["start_s"], m["end_s"] = 2.0 * i, 2.0 * (i + 1)
    return yaml.safe_dump(data, sort_keys=False)


@pytest.fixture(scope="module")
def run_nmpcf():
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    return text, sc, run_scenario(sc, "nmpcf")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip_keeps_states_commands_and_metrics(tmp_path, run_nmpcf, storage):
    text, sc, series = run_nmpcf
    bag = series_to_bag(series, sc, text, tmp_path / "run", storage=storage)
    with open_bag(bag) as r:
        info = r.info
    assert info.storage == storage
    assert info.custom_data[MODE_KEY] == "nmpcf"
    k = sc.steps
    assert info.topics[topics.truth("leader")].count == k + 1
    assert info.topics[topics.cmd_accel("F2")].count == k
    assert info.topics[topics.polar("F1")].msgtype == "sensor_msgs/msg/JointState"
    assert info.topics[topics.SCENARIO].count == 1
    run = load_run(bag)
    assert run.mode == "nmpcf" and run.missing == {}
    assert run.scenario_text == text
    np.testing.assert_array_equal(run.states[..., :3], series.states[..., :3])
    dg = (run.states[..., 3] - series.states[..., 3] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(dg).max() < 1e-12
    np.testing.assert_array_equal(run.commands, series.commands)
    ours = mission_metrics(run.scenario, run.states, run.commands)
    core = mission_metrics(sc, series.states, series.commands)
    for mo, mc in zip(ours, core):  # gamma travels as a quaternion: the slot error may differ by 1 ulp
        assert mo["team_min_distance_m"] == mc["team_min_distance_m"]
        for f, e in mo["followers"].items():
            for key, value in e.items():
                assert value == pytest.approx(mc["followers"][f][key], rel=1e-12), (mo["name"], f, key)
            assert e["terminal_range_error_m"] == mc["followers"][f]["terminal_range_error_m"]
    assert format_table(run.scenario, ours, "nmpcf") == format_table(sc, core, "nmpcf")


def test_mode_from_folder_name_when_metadata_has_none(tmp_path, run_nmpcf):
    text, sc, series = run_nmpcf
    series.meta.pop("mode")
    try:
        bag = series_to_bag(series, sc, text, tmp_path / "paper_nmpcf-m")
    finally:
        series.meta["mode"] = "nmpcf"
    assert load_run(bag).mode == "nmpcf-m"
    assert load_run(bag, mode="nmpcf-zero").mode == "nmpcf-zero"


def test_a_bag_keeps_the_sign_of_v_and_counts_refused_truth(tmp_path, run_nmpcf):
    """bag/series used to read V as hypot(twist.x, twist.y): a vehicle flying backwards came back forwards.
    Now the nodes' codec reads it, sign and all; a truth message the codec refuses is counted, not used."""
    text, sc, series = run_nmpcf
    back = copy.deepcopy(series)
    back.states[:, 1, 2] *= -1.0  # F1 flies backwards (the core point mass allows V < 0)
    bag = series_to_bag(back, sc, text, tmp_path / "back")
    run = load_run(bag)
    assert (run.states[:, 1, 2] < 0).all()
    np.testing.assert_array_equal(run.states[..., :3], back.states[..., :3])
    assert run.refused == {}


def test_a_bag_with_an_intruder_and_a_failed_follower_reads_back_as_the_core_run(tmp_path):
    """intruder_head_on.yaml to 34 s (X1 passes F1 at 30 s) with F2 failing at 20 s: the bag holds X1's truth and
    no command of X1; read back, the states and applied commands are the core run's (X1 by
    its profile, F2 straight on, core.noncooperative), and formation-report counts X1 in the separations and
    reports its closest approach as in-process (before: the bag's rows were the team's, X1 was not counted)."""
    import json

    from nmpc_formation.bag.report import main as report_main

    data = yaml.safe_load((ROOT / "config/scenarios/intruder_head_on.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 34.0
    data["controller"]["horizon_steps"] = 20
    data["missions"] = data["missions"][:1]
    data["missions"][0]["end_s"] = 34.0
    data["followers"]["F2"]["fails_at_s"] = 20.0
    text = yaml.safe_dump(data, sort_keys=False)
    sc = parse_scenario(yaml.safe_load(text))
    series = run_scenario(sc, "nmpcf-m")
    bag = series_to_bag(series, sc, text, tmp_path / "run")
    with open_bag(bag) as r:
        info = r.info
    assert info.topics[topics.truth("X1")].count == sc.steps + 1
    assert topics.cmd_accel("X1") not in info.topics and topics.nav("X1") not in info.topics
    assert info.topics[topics.cmd_accel("F2")].count == sc.steps  # its command 0 after it failed, as its node
    run = load_run(bag)
    assert run.names == sc.all_names == series.names and run.missing == {}
    np.testing.assert_array_equal(run.states[..., :3], series.states[..., :3])
    np.testing.assert_array_equal(run.commands, series.commands)
    ours = mission_metrics(run.scenario, run.states, run.commands)
    core = mission_metrics(sc, series.states, series.commands)
    assert ours[0]["team_min_distance_m"] == core[0]["team_min_distance_m"]
    x1 = series.meta["intruders"]["X1"]
    assert x1["follower"] == "F1" and 30.0 < x1["min_distance_m"] < 60.0, x1
    assert core[0]["followers"]["F1"]["min_distance_m"] == x1["min_distance_m"]  # F1's nearest is X1
    out = tmp_path / "report"
    assert report_main([str(bag), "--out", str(out), "--index", "t"]) == 0
    doc = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    (got,) = doc.values()
    assert got["intruders"] == {"X1": x1}
    assert got["missions"][0]["followers"]["F1"]["min_distance_m"] == x1["min_distance_m"]
    assert f"intruder X1: closest approach {x1['min_distance_m']:.2f} m to F1" in (out / "table.txt").read_text()
    assert "intruder X1" in (out / "index.md").read_text(encoding="utf-8")


def test_a_jsbsim_run_goes_into_a_bag_with_its_poses_and_the_report_shows_the_airframes(tmp_path):
    """Issue 26: a core run on J3Cubs records its 6-DOF pose per step (Series.poses); the bag carries it in the truth
    messages as the ROS simulator writes them, load_run reads it back, and formation-report draws bank and altitude."""
    from nmpc_formation.bag.report import write_report

    data = yaml.safe_load((ROOT / "config/scenarios/paper_jsbsim.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 6.0
    data["controller"]["horizon_steps"] = 20
    for i, m in enumerate(data["missions"]):
        m["start_s"], m["end_s"] = 2.0 * i, 2.0 * (i + 1)
    text = yaml.safe_dump(data, sort_keys=False)
    sc = parse_scenario(yaml.safe_load(text))
    series = run_scenario(sc, "nmpcf-m")
    assert series.poses is not None and series.poses.shape == (61, 3, 10)
    assert run_scenario(parse_scenario(yaml.safe_load(short_text())), "nmpcf").poses is None  # the point mass
    bank = np.degrees(np.abs(series.poses[:, :, 1])).max()
    assert bank > 5.0 and np.abs(series.poses[:, :, 0] - 300.0).max() < 10.0  # the leader turns; altitude held
    run = load_run(series_to_bag(series, sc, text, tmp_path / "cubs"))
    assert np.array_equal(run.states, np.stack([canonical_states(s) for s in series.states]))  # gamma as sensed
    assert np.array_equal(run.commands, series.commands) and run.poses is not None
    np.testing.assert_allclose(run.poses, series.poses, rtol=0, atol=1e-12)  # attitude through the quaternion
    result = write_report([run], tmp_path / "report")
    air = next(iter(result.values()))["airframes"]
    assert set(air) == {"leader", "F1", "F2"}
    assert max(a["bank_max_deg"] for a in air.values()) == pytest.approx(bank, abs=1e-9)
    assert (tmp_path / "report" / "airframes_nmpcf-m.png").stat().st_size > 10_000
