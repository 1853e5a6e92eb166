"""replay_follower without ROS: what it reads from a bag, the lockstep order of the inputs, the comparison."""

from __future__ import annotations

import math

import pytest
import yaml
from test_bag_series import short_text

from nmpc_formation.bag import BagContentError, open_bag, series_to_bag
from nmpc_formation.bag.replay_follower import compare, recorded_follower, step_order
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.interfaces import topics


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    s = run_scenario(sc, "nmpcf-m")
    return s, series_to_bag(s, sc, text, tmp_path_factory.mktemp("rf") / "run")


def test_recorded_follower_reads_mode_inputs_and_commands(bag):
    series, path = bag
    with open_bag(path) as r:
        rec = recorded_follower(r, "F2")
    assert (rec.name, rec.leader, rec.mode, rec.timing, rec.communication) == ("F2", "leader", "nmpcf-m",
                                                                               "lockstep", False)
    assert set(rec.inputs) == {topics.nav("F2"), topics.polar("F2"), topics.CLOCK, topics.SCENARIO,
                               topics.intent("leader")}
    assert len(rec.commands) == 60
    assert rec.commands[int(round(2.3e9))] == tuple(series.commands[23, 2])


def test_inputs_go_out_step_by_step_sensors_last(bag):
    _, path = bag
    with open_bag(path) as r:
        rec = recorded_follower(r, "F1")
        order = step_order(r, rec, 100_000_000)
        by_id = {c.id: c.topic for c in r.connections}
    assert by_id[order[0][3]] == topics.SCENARIO
    steps = [(k, by_id[cid]) for k, _, _, cid, _ in order[1:]]
    assert steps[:4] == [(0, topics.CLOCK), (0, topics.intent("leader")), (0, topics.polar("F1")),
                         (0, topics.nav("F1"))]
    assert [k for k, _ in steps] == sorted(k for k, _ in steps)
    assert sum(1 for _, t in steps if t == topics.nav("F1")) == 61


def test_unknown_follower_is_named(bag):
    _, path = bag
    with open_bag(path) as r, pytest.raises(BagContentError, match="'F9' is not in its scenario"):
        recorded_follower(r, "F9")


def test_compare_reports_worst_and_missing():
    rec = {0: (1.0, 2.0), 100: (0.5, -0.5), 200: (0.0, 0.0)}
    assert compare(rec, dict(rec)) == (0.0, 0, 3, [])
    worst, at, n, missing = compare(rec, {0: (1.0, 2.0), 100: (0.5, -0.25)})
    assert (worst, at, n, missing) == (0.25, 100, 2, [200])
    assert compare(rec, {0: (math.nan, 2.0)})[0] == math.inf
