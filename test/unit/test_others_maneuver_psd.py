"""``estimator.others_maneuver_jerk_psd_m2ps5``: the manoeuvring model of every track but the leader's (issues 27, 28:
a teammate flying bang-bang 2 g outran the shipped model; docs/safety_filter.md, "Is the track's sigma true?")."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import yaml

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from support.paths import PAPER


def _doc(**estimator: object) -> dict:
    d = yaml.safe_load(PAPER.read_text())
    d["estimator"] = dict(d.get("estimator") or {}, **estimator)
    return d


def test_absent_or_as_the_leaders_the_flight_is_bit_for_bit() -> None:
    base = yaml.safe_load(PAPER.read_text())
    base["sensors"] = dict(base.get("sensors") or {}, range_noise_m=2.0, los_noise_deg=1.0, dropout_probability=0.2,
                           rates="estimated")
    assert parse_scenario(base, "x").estimator.others_maneuver_jerk_psd is None
    same = copy.deepcopy(base)
    same["estimator"] = dict(same.get("estimator") or {}, others_maneuver_jerk_psd_m2ps5=30.0)  # the shipped model
    other = copy.deepcopy(base)
    other["estimator"] = dict(other.get("estimator") or {}, others_maneuver_jerk_psd_m2ps5=300.0)
    a, b, c = (run_scenario(dataclasses.replace(parse_scenario(d, "x"), duration=60.0), "nmpcf-m", seed=3)
               for d in (base, same, other))
    assert a.states.tobytes() == b.states.tobytes() and a.commands.tobytes() == b.commands.tobytes()
    assert a.commands.tobytes() != c.commands.tobytes()  # (and the key reaches the flight)


@pytest.mark.parametrize(("estimator", "expected"), [
    ({"others_maneuver_jerk_psd_m2ps5": 0}, "key 'estimator.others_maneuver_jerk_psd_m2ps5' = 0: must be a number in "
                                            "(0, 1e4]"),
    ({"others_maneuver_jerk_psd_m2ps5": 2e4}, "key 'estimator.others_maneuver_jerk_psd_m2ps5' = 20000.0"),
    ({"others_maneuver_jerk_psd_m2ps5": "agile"}, "key 'estimator.others_maneuver_jerk_psd_m2ps5' = 'agile'"),
    ({"maneuver_jerk_psd_m2ps5": 0.0, "others_maneuver_jerk_psd_m2ps5": 300.0},
     "key 'estimator.others_maneuver_jerk_psd_m2ps5' = 300.0: must be null with a single filter per track"),
])
def test_bad_values_are_refused_in_one_line(estimator: dict, expected: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_doc(**estimator), "x.yaml")
    assert expected in str(err.value) and "\n" not in str(err.value)
