"""Neighbour-limited sensing across processes (issue 14): a follower listens only to the intents of the followers it
sees, and its intent subscriptions follow what it sees in flight.

The paper's team with ``sensors.follower_range_m: 250``: F1 and F2 start 400 m apart, so neither subscribes to the
other's intent at the start (core ``world.seen_at_start``: only the leader); from t = 6.6 s they are within 250 m,
are measured, and each subscribes, the other's intent history (TRANSIENT_LOCAL) bringing what it missed.
Asserted: the lockstep ROS flight equals the in-process run (which takes the same intents by core ``listening``)
to 1e-6 m, each follower changed its subscriptions exactly once and logged it, and took every step's intents
after it (no lost link, no refusal). (Dropping a subscription when a follower goes out of sight is the same code
path in reverse; core ``IntentInbox.listen`` is unit-tested both ways.)
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import ros_env, truncate_scenario
from support.paths import ROOT

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")


def test_a_follower_subscribes_to_an_intent_when_the_other_enters_its_sight(domain_id: int,
                                                                                      tmp_path: Path) -> None:
    path = Path(truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 10.0, tmp_path / "s.yaml"))
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    doc["sensors"] = {**(doc.get("sensors") or {}), "follower_range_m": 250.0}
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    sc = load_scenario(path)
    logs = tmp_path / "logs"
    res = subprocess.run([RUN, "--scenario", str(path), "--domain-id", str(domain_id), "--log-dir", str(logs),
                          "--json", str(tmp_path / "out.json")], env=ros_env(domain_id), capture_output=True,
                         text=True, timeout=240, cwd=str(ROOT))
    assert res.returncode == 0, res.stdout + res.stderr
    ref = run_scenario(sc, "auto")
    states = np.load(logs / "simulator.npz")["states"]
    print("max |ROS - in-process| =", float(np.abs(states - ref.states).max()), "m")
    assert np.abs(states - ref.states).max() <= 1e-6
    heard = ref.meta["intents_heard_mean"]
    assert min(heard) > 0.1 and max(heard) < 0.9  # in-process too: the other's intent only for part of the flight
    ros = json.loads((tmp_path / "out.json").read_text())["ros"]
    for f, other in (("F1", "F2"), ("F2", "F1")):
        s = ros["followers"][f]
        assert s["steps_solved"] == sc.steps and s["rejected_inputs"] == 0, s
        assert s["listening_changes"] == 1, s
        assert [e for e in s["switches"] if "link" in e] == []  # a follower out of sight is not a lost link
        log = (logs / f"follower_{f}.log").read_text(encoding="utf-8")
        assert "listening to ['leader']" in log and f"(+{other})" in log
