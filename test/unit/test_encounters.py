"""Encounters with vehicles that do not cooperate (issue 27): the shipped encounter scenarios, and an adversarial
intruder that steers at the nearest follower at the bound the safety filter assumes (``intruders.<X>.pursuit``,
core ``noncooperative.pursuit_command``). docs/safety_filter.md has the figures."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.noncooperative import pursuit_command, uncommanded
from nmpc_formation.core.scenario import Pursuit, load_scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario

G = 9.81
R_C = 30.0
U_MAX = 2.0 * G


def _closest(sc, s) -> tuple[float, int]:
    """(closest approach of any vehicle to a follower [m], follower-steps below R_c)."""
    d = min_pair_distance(s.states)[:, 1:len(sc.followers) + 1]
    return float(d.min()), int((d < sc.controller.collision_radius).sum())


def _with(sc, **controller: object):
    return dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, **controller))


# --- the guidance -------------------------------------------------------------------------------------------------

def test_pursuit_turns_towards_the_nearest_follower_within_its_bound() -> None:
    law = Pursuit(accel=2 * G, gain=4.0)
    own = np.array([0.0, 0.0, 40.0, 0.0])  # east at 40 m/s
    left = np.array([[300.0, 300.0, 30.0, 0.0], [-2000.0, 0.0, 30.0, 0.0]])  # the nearest ahead-left, flying east
    a_t, a_n = pursuit_command(own, left, law)
    assert a_t == 0.0 and 0.0 < a_n <= 2 * G  # turns left (counter-clockwise), speed held
    right = left * np.array([1.0, -1.0, 1.0, 1.0])
    assert pursuit_command(own, right, law)[1] == pytest.approx(-a_n)  # mirrored
    near = np.array([[20.0, 20.0, 30.0, math.pi / 2]])  # close and crossing fast: the bound is what is flown
    assert pursuit_command(own, near, law)[1] == 2 * G
    assert pursuit_command(own, near, Pursuit(accel=5.0, gain=4.0))[1] == 5.0
    assert pursuit_command(own, np.full((2, 4), np.nan), law) == (0.0, 0.0)  # nothing seen: straight on
    assert pursuit_command(np.full(4, np.nan), left, law) == (0.0, 0.0)


def test_pursuit_is_read_validated_and_flown_by_the_one_rule(root) -> None:
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["intruders"] = {"X1": {"initial": [40, 0, -500, 0], "pursuit": {}}}
    (x,) = parse_scenario(raw, "paper.yaml").intruders
    assert x.pursuit == Pursuit(accel=2 * G, gain=4.0)
    for bad, key, value in (({"accel_mps2": 0}, "intruders.X1.pursuit.accel_mps2", 0),
                            ({"gain": -1}, "intruders.X1.pursuit.gain", -1),
                            ({"speed": 3}, "intruders.X1.pursuit.speed", None)):
        raw["intruders"]["X1"]["pursuit"] = bad
        with pytest.raises(ScenarioError) as exc:
            parse_scenario(raw, "paper.yaml")
        assert f"key '{key}'" in str(exc.value) and "\n" not in str(exc.value), str(exc.value)
        if value is not None:
            assert f"= {value!r}: must be" in str(exc.value)
    raw["intruders"]["X1"] = {"initial": [40, 0, -500, 0], "pursuit": {},
                              "acceleration": {"normal": {"type": "constant", "value": 1.0}}}
    with pytest.raises(ScenarioError, match="intruders.X1.pursuit.*absent when acceleration is given"):
        parse_scenario(raw, "paper.yaml")
    raw["intruders"]["X1"].pop("acceleration")
    sc = parse_scenario(raw, "paper.yaml")
    states = np.array([[120.0, 0.0, 30.0, 0.0], [50.0, -200.0, 30.0, 0.0], [50.0, 200.0, 30.0, 0.0],
                       [-500.0, 0.0, 40.0, 0.0]])
    cmd = np.zeros((4, 2))
    uncommanded(sc, 0.0, cmd, states)
    assert cmd[3].tolist() == list(pursuit_command(states[3], states[1:3], x.pursuit))
    with pytest.raises(ValueError, match="X1 pursues"):
        uncommanded(sc, 0.0, cmd)


# --- the shipped encounters ---------------------------------------------------------------------------------------

ENCOUNTERS = ("intruder_head_on", "intruder_crossing", "intruder_overtaking", "intruder_pursuit", "failed_follower",
              "four_followers_swap")


@pytest.mark.parametrize("name", ENCOUNTERS)
def test_each_shipped_encounter_keeps_r_c_as_shipped_and_with_the_filter_alone(root, name: str, margins) -> None:
    """As shipped (mu = 1e4, the filter on) and with the filter alone (mu = 0), NMPCF-M, ideal sensors: no follower
    below R_c (measured as shipped 34.9-43.7 m, the filter alone 30.9-31.7 m). Without either the encounter is one:
    below R_c (0.0-9.9 m; the swap 1.2 m)."""
    sc = load_scenario(root / "config" / "scenarios" / f"{name}.yaml")
    assert sc.controller.safety_filter and sc.controller.mu == 1e4
    closest, below = _closest(sc, run_scenario(sc, "nmpcf-m"))
    assert below == 0
    margins.above(f"{name} as shipped: closest to a follower (m)", closest, R_C)  # (the swap: 35.0-37.2 m by CPU path)
    bare = _with(sc, mu=0.0)
    s = run_scenario(bare, "nmpcf-m")
    closest, below = _closest(bare, s)
    assert below == 0 and sum(v["safety_interventions"] for v in s.meta["safety"].values()) > 0
    margins.above(f"{name}, filter alone: closest to a follower (m)", closest, R_C)
    closest, below = _closest(bare, run_scenario(_with(bare, safety_filter=False), "nmpcf-m"))
    margins.below(f"{name}, neither: closest to a follower (m)", closest, 20.0)


# --- the adversarial intruder ---------------------------------------------------------------------------------------

def _start(speed: float, side: str) -> list[float]:
    """X1's [Vx, Vy, X, Y] at ``speed`` [m/s] from ``side`` of the paper's formation, 500-900 m off."""
    return {"ahead": [-speed, 0.0, 900.0, 0.0], "abeam": [0.0, -speed, 400.0, 700.0],
            "behind": [speed, 0.0, -500.0, 0.0], "crossing": [0.0, speed, 500.0, -700.0]}[side]


def _pursued(root, speed: float, side: str) -> tuple[object, object, list[int], float]:
    """paper.yaml to 60 s, mu = 0 (the filter alone), X1 pursuing at 2 g at ``speed`` from ``side`` of the formation;
    returns (scenario, series, steps at which some follower's filter was infeasible, the first step below R_c
    (inf: none))."""
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"].update(mu=0.0, safety_filter=True)
    raw.pop("reference")
    raw["intruders"] = {"X1": {"initial": _start(speed, side), "pursuit": {"accel_mps2": 2 * G}}}
    sc = dataclasses.replace(parse_scenario(raw, "paper.yaml"), duration=60.0)
    s = run_scenario(sc, "nmpcf-m")
    d = min_pair_distance(s.states)[:, 1:3]
    below = np.flatnonzero((d < R_C).any(axis=1))
    return sc, s, s.infeasible_steps(), float(below[0]) if below.size else math.inf


@pytest.mark.parametrize("speed", [30.0, 45.0, 55.0, 80.0])
@pytest.mark.parametrize("side", ["ahead", "abeam", "behind", "crossing"])
def test_an_adversarial_intruder_at_the_filters_bound(root, speed: float, side: str, margins) -> None:
    """X1 steers at the nearest follower by proportional navigation at 2 g (the bound the filter assumes of any
    other vehicle), the NMPC's collision term off (mu = 0): only the filter keeps it out. Always: every command
    finite and in the box, and no step below R_c before the filter has said it cannot keep R_c (infeasible,
    counted). Where the assumptions hold - slower than a follower's top speed (60 m/s), from behind or abeam,
    seen from 500-800 m - it is kept out (from behind with no infeasible step at all). Measured (docs/
    safety_filter.md): kept out (30.8-31.1 m) in every case but head-on at 45 and 55 m/s (9.6 and 19.2 m) and
    every side at 80 m/s (13.2-25.6 m), each flagged infeasible 1.9-2.8 s before the first step below R_c."""
    sc, s, infeasible, first_below = _pursued(root, speed, side)
    u = s.commands[:, 1:3]
    assert np.isfinite(u).all() and np.abs(u).max() <= U_MAX
    counted = sum(v["safety_infeasible"] for v in s.meta["safety"].values())
    assert counted == len(infeasible)
    if math.isfinite(first_below):
        assert infeasible and infeasible[0] < first_below, (infeasible[:3], first_below)
        margins.above(f"{side} at {speed:g} m/s: infeasible steps before the first below R_c",
                      first_below - infeasible[0], 0.0)
    if speed < 60.0 and side in ("behind", "abeam"):
        closest, below = _closest(sc, s)
        assert below == 0 and (side == "abeam" or not infeasible), infeasible[:3]
        margins.above(f"{side} at {speed:g} m/s: closest to a follower (m)", closest, R_C)


# --- the pursuer at the leader (leader.safety_filter) ----------------------------------------------------------------

def test_a_pursuers_target_is_read_validated_and_chooses_its_rows(root) -> None:
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["intruders"] = {"X1": {"initial": [40, 0, -500, 0], "pursuit": {"target": "nobody"}}}
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(raw, "paper.yaml")
    msg = str(exc.value)
    assert "key 'intruders.X1.pursuit.target' = 'nobody': must be one of followers, leader, everyone" in msg, msg
    assert "\n" not in msg
    # the leader at 120 m ahead of X1, F1 at 90 m, F2 far: each target picks its own nearest
    states = np.array([[120.0, 0.0, 30.0, 0.0], [-410.0, 0.0, 30.0, 0.3], [50.0, 2000.0, 30.0, 0.0],
                       [-500.0, 0.0, 40.0, 0.0]])
    for target, rows in (("followers", states[1:3]), ("leader", states[:1]), ("everyone", states[:3])):
        raw["intruders"]["X1"]["pursuit"] = {"target": target}
        sc = parse_scenario(raw, "paper.yaml")
        assert sc.intruders[0].pursuit == Pursuit(accel=2 * G, gain=4.0, target=target)
        cmd = np.zeros((4, 2))
        uncommanded(sc, 0.0, cmd, states)
        assert cmd[3].tolist() == list(pursuit_command(states[3], rows, sc.intruders[0].pursuit))
    assert pursuit_command(states[3], states[:1], Pursuit(2 * G, 4.0)) != pursuit_command(
        states[3], states[1:2], Pursuit(2 * G, 4.0))  # (the two targets are not steered at alike)
    raw["intruders"]["X1"]["pursuit"] = {}
    assert parse_scenario(raw, "paper.yaml").intruders[0].pursuit.target == "followers"  # absent: as before


def _pursuing_the_leader(root, speed: float, side: str, avoids: bool):  # type: ignore[no-untyped-def]
    """paper.yaml to 60 s, the followers' filter on (mu = 1e4), X1 pursuing the leader at 2 g from ``side``."""
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"].update(safety_filter=True)
    raw["leader"]["safety_filter"] = avoids
    raw.pop("reference")
    raw["intruders"] = {"X1": {"initial": _start(speed, side), "pursuit": {"accel_mps2": 2 * G, "target": "leader"}}}
    sc = dataclasses.replace(parse_scenario(raw, "paper.yaml"), duration=60.0)
    return sc, run_scenario(sc, "nmpcf-m")


def test_the_shipped_pursuer_at_the_leader_is_kept_out_only_by_the_leaders_filter(root, margins) -> None:
    """intruder_pursuit_leader.yaml (X1 at 45 m/s from behind, at the leader, 2 g), NMPCF-M, ideal sensors: as
    shipped the leader keeps X1 out with no infeasible step (measured 34.63 m, 81 commands changed) and the
    followers stay clear (34.57 m); blind (leader.safety_filter off) X1 reaches it (0.58 m): the followers' filters
    protect only the followers. The JSON's intruder entry says both approaches."""
    sc = load_scenario(root / "config" / "scenarios" / "intruder_pursuit_leader.yaml")
    assert sc.leader_safety_filter and sc.intruders[0].pursuit.target == "leader"
    s = run_scenario(sc, "nmpcf-m")
    d = min_pair_distance(s.states)
    saf = s.meta["leader_safety"]
    assert saf["safety_interventions"] > 0 and saf["safety_infeasible"] == 0
    margins.above("shipped: closest to the leader (m)", float(d[:, 0].min()), R_C)
    margins.above("shipped: closest to a follower (m)", float(d[:, 1:3].min()), R_C)
    x1 = s.meta["intruders"]["X1"]
    assert x1["leader_distance_m"] == pytest.approx(float(np.hypot(*(s.states[:, 0, :2] - s.states[:, 3, :2]).T).min()))
    blind = run_scenario(dataclasses.replace(sc, leader_safety_filter=False), "nmpcf-m")
    assert "leader_safety" not in blind.meta
    margins.below("blind leader: closest to the leader (m)", blind.meta["intruders"]["X1"]["leader_distance_m"], 10.0)


@pytest.mark.parametrize("speed", [30.0, 45.0, 55.0, 80.0])
@pytest.mark.parametrize("side", ["ahead", "abeam", "behind", "crossing"])
def test_an_adversarial_intruder_at_the_leader(root, speed: float, side: str, margins) -> None:
    """X1 steers at the leader at 2 g; the leader has no NMPC, so its filter is the one layer. The same invariants
    as a follower's: the leader's command finite and in the box, no step below R_c before its filter has said it
    cannot keep R_c (counted). Where the assumptions hold - slower than the leader's top speed (60 m/s), from behind
    or across, seen from 500-700 m - kept out with no infeasible step; abeam at 30-45 m/s through a few. Measured
    (bench/encounters.py --pursuit --target leader): kept out (30.9-34.6 m) in every case but head-on and abeam at
    55 m/s (19.7, 17.6 m) and every side at 80 m/s (9.5-26.6 m), each flagged infeasible 1.8-3.0 s before the
    first step below R_c; the followers kept 32.7 m or more throughout."""
    sc, s = _pursuing_the_leader(root, speed, side, avoids=True)
    u = s.commands[:, 0]
    assert np.isfinite(u).all() and np.abs(u).max() <= U_MAX
    saf = s.meta["leader_safety"]
    infeasible = saf["infeasible_steps"]
    assert saf["safety_infeasible"] == len(infeasible)
    d = min_pair_distance(s.states)
    below = np.flatnonzero(d[:, 0] < R_C)
    if below.size:
        assert infeasible and infeasible[0] < below[0], (infeasible[:3], below[:3])
        margins.above(f"leader, {side} at {speed:g} m/s: infeasible steps before the first below R_c",
                      float(below[0] - infeasible[0]), 0.0)
    if speed < 60.0 and side in ("behind", "crossing") or (side == "abeam" and speed < 50.0):
        assert not below.size and (side == "abeam" or not infeasible), infeasible[:3]
        margins.above(f"leader, {side} at {speed:g} m/s: closest to the leader (m)", float(d[:, 0].min()), R_C)
        margins.above(f"leader, {side} at {speed:g} m/s: closest to a follower (m)", float(d[:, 1:3].min()), R_C)
