"""The scenario's truth block: defaults, what is refused (one line naming the key), an aircraft of one's own, and
formation-sim's exit codes (2: the file is wrong; 1: the flight failed)."""

from __future__ import annotations

import copy
import dataclasses
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.cli import sim
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.scenario.aircraft import find_aircraft, jsbsim_root, shipped_aircraft
from nmpc_formation.core.truth import make_truth
from support.paths import PAPER


def _doc(**truth: Any) -> dict[str, Any]:
    d = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    d["truth"] = truth
    return d


def _refused(d: dict[str, Any]) -> str:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(copy.deepcopy(d), "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    return msg


def test_the_truth_block_defaults_to_the_point_mass_and_reads_every_key() -> None:
    sc = parse_scenario(_doc(model="jsbsim", aircraft="c172p", altitude_m=500.0, energy_band_m=25.0))
    assert (sc.truth.model, sc.truth.aircraft, sc.truth.altitude, sc.truth.energy_band) == ("jsbsim", "c172p", 500.0,
                                                                                            25.0)
    assert parse_scenario(_doc()).truth.model == "point_mass"
    assert parse_scenario(_doc(model="jsbsim")).truth.energy_band == 0.0


@pytest.mark.parametrize(("truth", "expected"), [
    ({"model": "xplane"}, "key 'truth.model' = 'xplane': must be 'point_mass' (the controller's own model) or "),
    ({"model": "jsbsim", "aircraft": "Spitfire"}, "key 'truth.aircraft' = 'Spitfire': must be a JSBSim aircraft: one "
                                                  "the jsbsim package ships (J3Cub, c172p, ..."),
    ({"model": "jsbsim", "aircraft": "./no/such/dir"}, "key 'truth.aircraft' = './no/such/dir': must be a JSBSim"),
    ({"model": "jsbsim", "altitude_m": -5}, "key 'truth.altitude_m' = -5: must be a number in (0, 20000] (m above"),
    ({"model": "jsbsim", "altitude_m": "high"}, "key 'truth.altitude_m' = 'high'"),
    ({"model": "jsbsim", "energy_band_m": -1}, "key 'truth.energy_band_m' = -1: must be a number in [0, 500] (m, 0"),
    ({"model": "jsbsim", "rate_hz": 60}, "unknown key 'truth.rate_hz' (allowed here: model, aircraft, altitude_m, "
                                         "energy_band_m)"),
])
def test_bad_truth_keys_are_refused_in_one_line_naming_the_key(truth: dict[str, Any], expected: str) -> None:
    assert expected in _refused(_doc(**truth))


def test_the_aircraft_is_not_checked_when_the_point_mass_flies() -> None:
    assert parse_scenario(_doc(model="point_mass", aircraft="Spitfire")).truth.aircraft == "Spitfire"


def test_the_wheel_ships_the_aircraft_the_docs_name() -> None:
    assert jsbsim_root() is not None
    assert {"J3Cub", "c172p"} <= set(shipped_aircraft())


def test_an_aircraft_directory_of_ones_own_relative_to_the_scenario_file(tmp_path: Path) -> None:
    """A copy of the J3Cub as 'MyCub' (folder MyCub/MyCub.xml with its Engines/ and Systems/) beside the scenario."""
    root = jsbsim_root()
    assert root is not None
    mine = tmp_path / "planes" / "MyCub"
    shutil.copytree(root / "aircraft" / "J3Cub", mine)
    (mine / "J3Cub.xml").rename(mine / "MyCub.xml")
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(_doc(model="jsbsim", aircraft="planes/MyCub")), encoding="utf-8")
    sc = load_scenario(path)
    files = find_aircraft(sc.truth.aircraft, tmp_path)
    assert files is not None and files.model == "MyCub" and files.aircraft_path == tmp_path / "planes"
    truth = make_truth(sc)
    truth.step(np.zeros((3, 2)))
    assert truth.states[:, 2] == pytest.approx([30.0, 30.0, 30.0], abs=0.1)


def _write(tmp_path: Path, d: dict[str, Any]) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(d), encoding="utf-8")
    return path


def test_formation_sim_exits_2_on_a_bad_truth_key_in_one_line(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    rc = sim.main(["--scenario", str(_write(tmp_path, _doc(model="jsbsim", aircraft="Spitfire"))), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "key 'truth.aircraft' = 'Spitfire'" in err and "Traceback" not in err


def test_formation_sim_exits_1_when_an_aircraft_hits_the_ground(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    d = _doc(model="jsbsim", altitude_m=3.0)
    d["duration_s"] = 20.0
    d["missions"] = d["missions"][:1]
    d["missions"][0]["end_s"] = 20.0
    d.pop("reference")
    rc = sim.main(["--scenario", str(_write(tmp_path, d)), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1 and "(J3Cub) hit the ground" in err and "Traceback" not in err


def test_paper_jsbsim_is_the_paper_but_for_the_cubs_and_the_leaders_a_t_amplitude() -> None:
    """docs/jsbsim.md: the changes to the paper's scenario are the leader's tangential amplitude (3 -> 0.5 m/s^2),
    the Cub's envelope in the controller (a_T in [-0.5, 0.7], abs(a_N) <= 9.81 m/s^2), its response in the
    prediction (a first-order lag, 0.6 s on a_T and 0.7 s on a_N) and the collision buffer (5 -> 15 m)."""
    cubs = load_scenario(PAPER.parent / "paper_jsbsim.yaml")
    paper = load_scenario(PAPER)
    assert (cubs.truth.model, cubs.truth.aircraft, cubs.truth.altitude) == ("jsbsim", "J3Cub", 300.0)
    assert cubs.leader_profile.tangential.amplitude == 0.5 and paper.leader_profile.tangential.amplitude == 3.0
    assert cubs.controller.envelope == (-0.5, 0.7, -9.81, 9.81) and paper.controller.a_t_min is None
    c = cubs.controller
    assert (c.airframe_lag_t, c.airframe_lag_n, c.collision_buffer) == (0.6, 0.7, 15.0)
    assert (paper.controller.airframe_lag_n, paper.controller.collision_buffer) == (0.0, 5.0)
    same = dataclasses.replace(cubs, name=paper.name, truth=paper.truth, source=paper.source,
                               leader_profile=paper.leader_profile,
                               controller=dataclasses.replace(c, a_t_min=None, a_t_max=None, a_n_max=None,
                                                              airframe_lag_t=0.0, airframe_lag_n=0.0,
                                                              collision_buffer=paper.controller.collision_buffer))
    assert same == paper and not cubs.reference
    assert all(np.array_equal(a.initial, b.initial) for a, b in zip(cubs.followers + (cubs.leader,),
                                                                   paper.followers + (paper.leader,)))


def test_paper_jsbsim_energy_is_paper_jsbsim_but_for_the_energy_trade_and_its_envelope() -> None:
    """docs/jsbsim.md, "Trading height for speed": 40 m of height, the controller's a_T within +-1.0 m/s^2 and the
    braking-aware terminal term (1000 x rho_d), the closing margin (0.5 s)."""
    cubs = load_scenario(PAPER.parent / "paper_jsbsim.yaml")
    trade = load_scenario(PAPER.parent / "paper_jsbsim_energy.yaml")
    assert trade.truth.energy_band == 40.0 and cubs.truth.energy_band == 0.0
    assert trade.controller.envelope == (-1.0, 1.0, -9.81, 9.81) and trade.controller.terminal_braking_weight == 1000.0
    assert trade.controller.closing_margin == 0.5
    throttle_only = dataclasses.replace(trade.controller, a_t_min=-0.5, a_t_max=0.7, terminal_braking_weight=0.0,
                                        closing_margin=0.0)
    same = dataclasses.replace(trade, name=cubs.name, source=cubs.source, truth=cubs.truth, controller=throttle_only)
    assert same == cubs


def test_formation_sim_json_carries_what_the_flight_asked_of_each_airframe(tmp_path: Path) -> None:
    d = _doc(model="jsbsim")
    d["duration_s"] = 10.0
    d["missions"] = d["missions"][:1]
    d["missions"][0]["end_s"] = 10.0
    d.pop("reference")
    out = tmp_path / "out.json"
    assert sim.main(["--scenario", str(_write(tmp_path, d)), "--quiet", "--json", str(out)]) == 0
    truth = json.loads(out.read_text(encoding="utf-8"))["truth"]
    assert truth["model"] == "jsbsim" and set(truth["vehicles"]) == {"leader", "F1", "F2"}
    f1 = truth["vehicles"]["F1"]
    assert 280.0 < f1["altitude_min_m"] <= f1["altitude_max_m"] < 320.0
    assert set(f1["saturated_share"]) == {"aileron", "elevator", "throttle", "rudder"}


def test_the_progress_meter_shows_on_a_terminal_only(monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """A slow flight (a JSBSim step on a loaded machine) once put the meter's line before a one-line error."""
    clock = iter([0.0, 5.0, 0.0, 9.0])  # each meter reads its start, then one step
    monkeypatch.setattr(sim.time, "perf_counter", lambda: next(clock))
    quiet = sim._Progress()  # capsys: stderr is not a terminal
    quiet(1, 10)
    assert capsys.readouterr().err == "" and not quiet.shown
    monkeypatch.setattr(sim.sys.stderr, "isatty", lambda: True)
    shown = sim._Progress()
    shown(10, 10)
    assert capsys.readouterr().err == "\r  step 10/10 (100 %), 9.0 s\n" and shown.shown
