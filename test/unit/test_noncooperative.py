"""core.noncooperative: the one rule of intruders and failed followers, used by run_scenario and the simulator node."""

from __future__ import annotations

import dataclasses

import numpy as np
import yaml

from nmpc_formation.core.noncooperative import FAILED_COMMAND, has_failed, uncommanded
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario


def _scenario(root, fails_at: float | None):
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["followers"]["F2"]["fails_at_s"] = fails_at
    raw["intruders"] = {"X1": {"initial": [30, 0, 0, 500],
                               "acceleration": {"normal": {"type": "constant", "value": 2.0}}}}
    return parse_scenario(raw, "paper.yaml")


def test_a_follower_has_failed_from_its_fails_at_on_and_never_without_one() -> None:
    assert not has_failed(None, 1e9)
    assert not has_failed(2.0, 1.9)
    assert has_failed(2.0, 2.0) and has_failed(2.0, 2.0 - 1e-12) and has_failed(2.0, 50.0)  # k dt rounding


def test_uncommanded_writes_the_intruders_profiles_and_the_failed_followers_straight_on(root) -> None:
    sc = _scenario(root, 3.0)
    assert sc.all_names == ("leader", "F1", "F2", "X1")
    cmd = np.full((4, 2), 7.0)
    assert uncommanded(sc, 2.9, cmd) == ()
    assert cmd[:3].tolist() == [[7.0, 7.0]] * 3 and cmd[3].tolist() == [0.0, 2.0]  # the team's rows untouched
    assert uncommanded(sc, 3.0, cmd) == (2,)
    assert cmd[2].tolist() == list(FAILED_COMMAND) and cmd[1].tolist() == [7.0, 7.0]


def test_run_scenario_flies_the_rule(root) -> None:
    """In-process: from fails_at the follower's applied command is the rule's and it solves nothing; the
    intruder's is its profile's at every step."""
    sc = dataclasses.replace(_scenario(root, 1.0), duration=2.0)
    s = run_scenario(sc, "nmpcf-m")
    k = int(round(1.0 / sc.controller.dt))
    assert np.all(s.commands[k:, 2] == FAILED_COMMAND) and np.all(s.iterations[k:, 1] == 0)
    assert np.any(s.commands[:k, 2] != 0.0) and np.all(s.iterations[:k, 1] > 0)
    assert np.all(s.commands[:, 3] == [0.0, 2.0])
