"""The loader's physics checks (issue 25): vehicles inside R_c of each other at the start, a leader profile beyond
u_max. Each is one line naming what and where, in the loader and so in every tool that loads a scenario."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.cli import sim
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.scenario import Vehicle, load_scenario, parse_scenario
from nmpc_formation.core.world import seen_at_start
from nmpc_formation.launch import run as launcher
from support.paths import ROOT

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"


def _doc(**over: object) -> dict:
    """paper.yaml cut to 20 s (one mission), without its reference."""
    d = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    d["duration_s"] = 20.0
    d["missions"] = [dict(d["missions"][0], end_s=20.0)]
    d.pop("reference")
    d.update(copy.deepcopy(over))
    return d


def _refused(doc: dict) -> str:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("scenario x.yaml: ") and len(msg) < 400, msg
    return msg


def _on_leader() -> dict:
    d = _doc()
    d["followers"]["F1"]["initial"] = list(d["leader"]["initial"])  # [30, 0, 120, 0]: on the leader
    return d


def test_a_follower_starting_on_the_leader_is_refused_naming_both_and_their_distance() -> None:
    msg = _refused(_on_leader())
    assert "vehicles leader and F1 start 0 m apart, inside R_c = 30 m (controller.collision_radius_m)" in msg


def test_two_followers_inside_r_c_are_refused_and_r_c_apart_is_flown() -> None:
    d = _doc()
    d["followers"]["F2"]["initial"] = [30.0, 0.0, 50.0, -200.0 + 29.5]  # 29.5 m from F1
    assert "vehicles F1 and F2 start 29.5 m apart, inside R_c = 30 m" in _refused(d)
    d["followers"]["F2"]["initial"] = [30.0, 0.0, 50.0, -200.0 + 30.0]  # exactly R_c: allowed
    assert parse_scenario(d, "x.yaml").followers[1].initial[1] == -170.0


def test_one_point_is_refused_even_with_r_c_zero() -> None:
    d = _on_leader()
    d["controller"]["collision_radius_m"] = 0.0
    assert "vehicles leader and F1 start 0 m apart, closer than 1 m (one point)" in _refused(d)


def test_a_leader_profile_beyond_u_max_is_refused_naming_the_profile_and_its_peak() -> None:
    d = _doc()
    d["leader"]["acceleration"]["normal"]["amplitude"] = 100.0  # the file: u_max 2 g = 19.62 m/s^2
    msg = _refused(d)
    assert "leader leader: profile 'leader.acceleration.normal' peaks at 86.86 m/s^2 (t = 1.5 s)" in msg
    assert "beyond u_max = 19.62 m/s^2 (controller.u_max_g = 2) from t = 0.2 s" in msg


def test_the_profile_is_checked_per_axis_at_the_steps_flown_as_the_simulator_checks_commands() -> None:
    u_max = 2.0 * 9.81
    d = _doc()
    d["leader"]["acceleration"] = {"tangential": {"type": "constant", "value": u_max},  # at u_max on both axes
                                   "normal": {"type": "constant", "value": -u_max}}
    assert parse_scenario(d, "x.yaml").leader_profile.at(0.0).tolist() == [u_max, -u_max]
    d["leader"]["acceleration"]["tangential"] = {"type": "piecewise_constant", "times_s": [0.0, 19.9, 20.0],
                                                 "values": [0.0, 25.0, 99.0]}  # 99 from t = 20 s: never flown
    msg = _refused(d)
    assert "profile 'leader.acceleration.tangential' peaks at 25 m/s^2 (t = 19.9 s)" in msg and "from t = 19.9 s" in msg
    d["leader"]["acceleration"]["tangential"]["values"] = [0.0, 19.0, 99.0]
    assert parse_scenario(d, "x.yaml").duration == 20.0


@pytest.mark.parametrize("path", sorted((ROOT / "config" / "scenarios").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_scenario_still_loads(path: Path) -> None:
    sc = load_scenario(path)
    assert len(sc.followers) >= 1


def test_seen_at_start_does_not_divide_by_zero_for_vehicles_at_one_point() -> None:
    """Defence in depth: a Scenario made without the loader, F1 on the leader."""
    sc = parse_scenario(_doc(), "x.yaml")
    on = dataclasses.replace(sc, followers=(Vehicle("F1", sc.leader.initial.copy()), sc.followers[1]))
    with np.errstate(all="raise"):
        assert seen_at_start(on) == {"F1": ("leader", "F2"), "F2": ("leader", "F1")}


@pytest.mark.parametrize("case", ["on_leader", "beyond_u_max"])
def test_formation_sim_and_the_launcher_exit_2_with_the_one_line_and_start_nothing(
        case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _on_leader() if case == "on_leader" else _doc()
    if case == "beyond_u_max":
        d["leader"]["acceleration"]["normal"]["amplitude"] = 100.0
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(d), encoding="utf-8")
    says = "start 0 m apart" if case == "on_leader" else "beyond u_max = 19.62 m/s^2"
    assert sim.main(["--scenario", str(f), "--quiet", "--json", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"formation-sim: scenario {f}: ") and says in err[0], err
    assert not (tmp_path / "m.json").exists()
    logs = tmp_path / "logs"
    assert launcher.main(["--scenario", str(f), "--log-dir", str(logs), "--domain-id", "0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"run_formation: scenario {f}: ") and says in err[0], err
    assert not logs.exists()  # refused before any folder or node
