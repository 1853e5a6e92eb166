"""formation-bag info / export / reindex on known bags (no ROS): the fields against known counts, the CSVs against
``series.load_run`` and ``report.outputs``, one line and exit 2 for a bad bag; sim time from the stamps; the
replayed depth of latched topics."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml
from test_bag_series import short_text

from nmpc_formation.bag import load_run, open_bag, series_to_bag
from nmpc_formation.bag.export import DERIVED_COLUMNS, flatten, topic_file_name
from nmpc_formation.bag.report import outputs
from nmpc_formation.bag.simtime import first_sim_time, stamp_of_raw, stamped_types, with_sim_time
from nmpc_formation.cli.bag import main
from nmpc_formation.core.metrics import slot_errors
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.interfaces import qos


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    return series_to_bag(run_scenario(sc, "nmpcf-m"), sc, text, tmp_path_factory.mktemp("cli") / "run_nmpcf-m")


def test_info_prints_what_ros2_bag_info_does(bag, capsys):
    assert main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    fields = {ln[:19].rstrip(": "): ln[19:] for ln in out.splitlines() if ln[:19].strip()}
    assert fields["Files"] == "run_nmpcf-m.mcap" and fields["Storage id"] == "mcap"
    assert fields["Duration"] == "6.000000000s"  # series_to_bag: bag time = sim time, steps 0..60 at 0.1 s
    assert fields["Start"].endswith("(0.000000000)") and fields["End"].endswith("(6.000000000)")
    # truth, commands, clock, scenario, the leader's intent, two followers' nav and polar
    assert fields["Messages"] == str(61 * 3 + 60 * 3 + 61 + 1 + 60 + 61 * 4)
    assert fields["Sim time"].startswith("0.000 s to 6.000 s (6.000 s of flight")
    size = sum(f.stat().st_size for f in bag.glob("*.mcap"))
    assert fields["Bag size"] == f"{size / 1024:.1f} KiB"
    topic_lines = [ln[19:] for ln in out.splitlines()[out.splitlines().index(
        next(ln for ln in out.splitlines() if ln.startswith("Topic information"))):]]
    assert len(topic_lines) == 13
    clock = next(t for t in topic_lines if t.startswith("Topic: /clock "))
    assert clock == ("Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 61 | Serialization Format: cdr | "
                     "QoS: reliable, volatile, keep_last 10")
    scen = next(t for t in topic_lines if t.startswith("Topic: /scenario "))
    assert scen.endswith("Count: 1 | Serialization Format: cdr | QoS: reliable, transient_local, keep_last 1")


def test_export_writes_every_topic_and_the_derived_series(bag, tmp_path, capsys):
    out = tmp_path / "csv"
    assert main(["export", str(bag), "--csv", str(out)]) == 0
    with open_bag(bag) as r:
        counts = {t: s.count for t, s in r.info.topics.items()}
    for topic, n in counts.items():
        with (out / "topics" / topic_file_name(topic)).open() as f:
            assert sum(1 for _ in csv.DictReader(f)) == n, topic
    with (out / "topics" / "F1.sensors.polar.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert (rows[10]["header.stamp.sec"], rows[10]["header.stamp.nanosec"]) == ("1", "0")  # step 10: t = 1.0 s
    assert rows[0]["name[0]"] == "leader/range" and rows[0]["name[1]"] == "leader/los"
    run = load_run(bag)
    ref = outputs(run)
    slot = slot_errors(run.scenario, run.states)
    for i, f in enumerate(run.scenario.followers):
        with (out / "derived" / f"{f.name}.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        assert list(rows[0]) == list(DERIVED_COLUMNS) and len(rows) == len(run.t) == 61
        for key, col in (("rho", "rho_m"), ("rho_d", "rho_d_m"), ("rho_err", "rho_err_m"),
                         ("theta_err", "theta_err_rad")):
            np.testing.assert_array_equal([float(r[col]) for r in rows], ref[key][:, i])
        np.testing.assert_array_equal([float(r["slot_err_m"]) if r["slot_err_m"] else math.nan for r in rows],
                                      slot[:, i])
        # lambda: the polar sensor's LOS to the leader (noise-free here), to the last bits
        with (out / "topics" / f"{f.name}.sensors.polar.csv").open() as fh:
            los = [float(r["position[1]"]) for r in csv.DictReader(fh)]
        np.testing.assert_allclose([float(r["lambda_rad"]) for r in rows], los, atol=1e-12)
        np.testing.assert_array_equal([float(r["leader_a_T_mps2"]) for r in rows[:60]], run.commands[:, 0, 0])
    assert "derived series of F1, F2 (61 steps)" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["info", "reindex", "export"])
def test_a_bad_bag_is_one_line_and_exit_2(tmp_path, command):
    bad = tmp_path / "nope"
    argv = [sys.executable, "-m", "nmpc_formation.cli.bag", command, str(bad)]
    argv += ["--csv", str(tmp_path / "o")] if command == "export" else []
    res = subprocess.run(argv, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and str(bad) in res.stderr and "does not exist" in res.stderr


def test_flatten_names_nested_fields_and_array_elements(bag):
    with open_bag(bag) as r:
        c, _, raw = next(r.messages(["/F1/sensors/polar"]))
        cols = dict(flatten(r.decode(raw, c.msgtype)))
    assert cols["header.frame_id"] == "world" and cols["name[3]"] == "F2/los" and isinstance(cols["position[0]"], float)


def test_sim_time_from_the_stamps_keeps_bag_order(bag):
    with open_bag(bag) as r:
        stamped = stamped_types(r.typestore(), {c.msgtype for c in r.connections})
        assert "std_msgs/msg/String" not in stamped and "rosgraph_msgs/msg/Clock" in stamped
        first = first_sim_time(r.messages(), stamped)
        times = [s for *_, s in with_sim_time(r.messages(), stamped, first or 0)]
        clocks = [stamp_of_raw(raw) for _, _, raw in r.messages(["/clock"])]
    assert first == 0 and times == sorted(times) and times[-1] == 6 * 10**9
    assert clocks == [k * 10**8 for k in range(61)]


def test_latched_topics_replay_at_their_live_depth():
    unknown = qos.QosSpec(qos.History.UNKNOWN, 0, qos.Reliability.RELIABLE, qos.Durability.TRANSIENT_LOCAL)
    assert qos.replay_spec([unknown], 1000, qos.CLOCK).depth == 10  # what DDS discovery reports of /clock
    assert qos.replay_spec([unknown], 1000).depth == 1  # a foreign latched topic: its latest sample
    assert qos.replay_spec([qos.SCENARIO], 1000, qos.CLOCK).depth == 1  # a recorded depth wins
    assert qos.replay_spec([qos.STATE], 1000, qos.CLOCK).depth == 1000  # volatile: deep, as before
