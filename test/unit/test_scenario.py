"""Scenario files: the paper's tables read exactly, invalid entries refused with one clear message."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.scenario import Scenario, load_scenario, parse_scenario
from support.paths import ROOT

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"


def test_paper_yaml_holds_tables_1_to_3_and_eq_37(paper: Scenario) -> None:
    assert paper.duration == 150.0
    np.testing.assert_allclose(paper.leader.initial, [120.0, 0.0, 30.0, 0.0])
    np.testing.assert_allclose([f.initial for f in paper.followers], [[50, -200, 30, 0], [50, 200, 30, 0]])
    t = np.array([0.0, 1.3, 7.0])
    np.testing.assert_allclose(paper.leader_profile.tangential(t), 3 * np.exp(-t / 10) * np.sin(t))
    np.testing.assert_allclose(paper.leader_profile.normal(t), 1 + 10 * np.exp(-t / 10) * np.sin(t))
    slots = [(m.name, m.start, m.end, {k: (r, round(math.degrees(th))) for k, (r, th) in m.slots.items()})
             for m in paper.missions]
    assert slots == [("I", 0, 40, {"F1": (70, -45), "F2": (70, 45)}),
                     ("II", 40, 100, {"F1": (70, 0), "F2": (140, 0)}),
                     ("III", 100, 150, {"F1": (70, 45), "F2": (70, -45)})]
    assert paper.controller.u_max == pytest.approx(2 * 9.81)
    assert paper.controller.p0_diag == (1.0, 5000.0)
    assert paper.controller.collision_radius == 30.0


def _raw() -> dict:
    return yaml.safe_load(PAPER.read_text())


def _bad(edit) -> str:
    data = copy.deepcopy(_raw())
    edit(data)
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda d: d.update(duration=1), "unknown key 'duration'"),
    (lambda d: d["controller"].update(horizon_steps=-5), "key 'controller.horizon_steps' = -5: must be an integer in [1, 1000]"),
    (lambda d: d["controller"].update(dt_s=0), "key 'controller.dt_s' = 0: must be a number in [0.001, 1] (s)"),
    (lambda d: d["controller"].update(horizn=3), "unknown key 'controller.horizn' (allowed here: dt_s, horizon_steps"),
    (lambda d: d["missions"][1]["slots"].pop("F2"), "key 'missions[1].slots.F2' = None: must be a slot"),
    (lambda d: d["missions"][0]["slots"].update(F9={"rho_d_m": 1, "theta_d_deg": 0}), "missions[0].slots.F9"),
    (lambda d: d["missions"][2].update(start_s=90.0), "key 'missions[2].start_s' = 90.0: must be the previous mission's end"),
    (lambda d: d["leader"]["acceleration"]["normal"].update(type="wobble"), "leader.acceleration.normal.type' = 'wobble'"),
    (lambda d: d["followers"]["F1"].update(initial=[0, 0, 1, 2]), "followers.F1.initial"),
    (lambda d: d["sensors"].update(dropout_probability=1.5), "sensors.dropout_probability' = 1.5: must be a number in [0, 1)"),
    (lambda d: d["controller"].update(method="newton"), "controller.method' = 'newton'"),
    (lambda d: d.pop("missions"), "key 'missions' is missing"),
    (lambda d: d["controller"].update(mu="lots"), "key 'controller.mu' = 'lots'"),
    (lambda d: d.update(duration_s=149.95), "key 'duration_s' = 149.95: must be a whole number of sampling times"),
])
def test_invalid_scenarios_are_refused_naming_key_value_and_allowed(edit, expected: str) -> None:
    assert expected in _bad(edit)


def test_unreadable_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML at line"):
        load_scenario(bad)


def _load_msg(path: Path) -> str:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"scenario {path}: "), msg
    return msg


@pytest.mark.parametrize(("content", "expected"), [
    ("name: caf\xe9\n".encode("latin-1"), "byte 0xe9 at offset 9 is not UTF-8: must be a UTF-8 text file"),
    (b"\x7fELF\x02\x01\x01\x00\x00\x00\xd0\x11", "byte 0xd0 at offset 10 is not UTF-8: must be a UTF-8 text file"),
    (b"name: a\x00b\n", "character #x0000 at offset 7: must be a YAML text file"),
    (b"a: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested too deeply to read"),
    (b"a: " + b"{a: " * 5000 + b"1" + b"}" * 5000 + b"\n", "nested too deeply to read"),
    (b"x" * (1 << 20) + b"yz", "larger than 1048576 bytes: must be a scenario YAML file"),
], ids=["latin-1", "binary", "nul", "deep-list", "deep-map", "huge"])
def test_files_that_are_not_yaml_text_are_refused_in_one_line(content: bytes, expected: str, tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_bytes(content)
    assert expected in _load_msg(f)


def test_duplicate_keys_are_refused_naming_the_key_and_both_lines(tmp_path: Path) -> None:
    lines = PAPER.read_text(encoding="utf-8").splitlines()
    at = next(i for i, x in enumerate(lines) if x.startswith("  horizon_steps:"))
    lines.insert(at + 2, "  horizon_steps: 80")  # PyYAML alone keeps the last one, silently
    f = tmp_path / "dup.yaml"
    f.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert _load_msg(f) == (f"scenario {f}: key 'horizon_steps' at line {at + 3} is given twice (first at line "
                            f"{at + 1}): each key must appear once in its mapping")


def test_exponent_without_a_dot_is_a_number_and_a_quoted_one_a_string(tmp_path: Path) -> None:
    text = PAPER.read_text(encoding="utf-8").replace("tolerance: 1.0e-7", "tolerance: 1e-6")
    assert "tolerance: 1e-6" in text
    f = tmp_path / "exp.yaml"
    f.write_text(text, encoding="utf-8")
    assert load_scenario(f).controller.tol == 1e-6
    f.write_text(text.replace("tolerance: 1e-6", "tolerance: '1e-6'"), encoding="utf-8")
    assert "key 'controller.tolerance' = '1e-6': must be" in _load_msg(f)


def _more_followers(d: dict, n: int) -> None:
    for i in range(len(d["followers"]) + 1, n + 1):
        d["followers"][f"F{i}"] = {"initial": [30.0, 0.0, 0.0, 100.0 * i]}
        for m in d["missions"]:
            m["slots"][f"F{i}"] = {"rho_d_m": 70.0, "theta_d_deg": 0.0}


def _one_step(d: dict) -> None:
    d.update(duration_s=1e-9)
    d["missions"] = [dict(d["missions"][0], end_s=1e-9)]


@pytest.mark.parametrize(("edit", "expected"), [
    # each once accepted: 131 TiB asked for, 20 s per solve, a simulator that never ends step 0
    (lambda d: d["controller"].update(dt_s=1e-10), "key 'controller.dt_s' = 1e-10: must be a number in [0.001, 1] (s)"),
    (lambda d: d["controller"].update(dt_s=1e-300), "key 'controller.dt_s' = 1e-300: must be a number in [0.001, 1] (s)"),
    (lambda d: d["controller"].update(dt_s=2.0), "key 'controller.dt_s' = 2.0: must be a number in [0.001, 1] (s)"),
    (lambda d: d["controller"].update(horizon_steps=10**9), "key 'controller.horizon_steps' = 1000000000: must be an integer in [1, 1000]"),
    (lambda d: d["controller"].update(horizon_steps=100000), "key 'controller.horizon_steps' = 100000: must be an integer in [1, 1000]"),
    (lambda d: d.update(truth_substeps=10**9), "key 'truth_substeps' = 1000000000: must be an integer in [1, 100]"),
    (lambda d: d.update(duration_s=86400.1), "key 'duration_s' = 86400.1: must be a number in (0, 86400] (s, a day)"),
    (_one_step, "key 'duration_s' = 1e-09: must be at least one sampling time (controller.dt_s = 0.1 s)"),
    (lambda d: d["controller"].update(dt_s=0.001) or d.update(duration_s=1500.0) or d["missions"][-1].update(end_s=1500.0),
     "key 'duration_s' = 1500.0: must be at most 1000000 sampling times (controller.dt_s = 0.001 s): this is 1500000"),
    (lambda d: _more_followers(d, 4) or d["controller"].update(dt_s=0.001) or d.update(duration_s=600.0)
     or d["missions"][-1].update(end_s=600.0),
     "key 'duration_s' = 600.0: must be at most 2000000 steps x followers: 600000 steps (controller.dt_s = 0.001 s)"
     " x 4 followers is 2400000"),
    (lambda d: d["controller"].update(speed_min_mps=70.0), "key 'controller.speed_min_mps' = 70.0: must be below controller.speed_max_mps (60 m/s)"),
    (lambda d: d["controller"].update(speed_min_mps=60.0), "key 'controller.speed_min_mps' = 60.0: must be below controller.speed_max_mps (60 m/s)"),
    (lambda d: d["controller"].update(speed_max_mps=400.0), "key 'controller.speed_max_mps' = 400.0: must be a number in (0, 340] (m/s)"),
    (lambda d: d["controller"].update(horizon_steps=1001), "must be an integer in [1, 1000]"),
    (lambda d: d["controller"].update(max_iterations=10**6), "key 'controller.max_iterations' = 1000000: must be an integer in [1, 1000]"),
    (lambda d: d["controller"].update(u_max_g=11.0), "key 'controller.u_max_g' = 11.0: must be a number in (0, 10]"),
    (lambda d: d["controller"].update(collision_radius_m=1e4), "key 'controller.collision_radius_m' = 10000.0: must be a number in [0, 1000] (m)"),
    (lambda d: d["controller"].update(mu=1e9), "key 'controller.mu' = 1000000000.0: must be a number in [0, 1e+08]"),
    (lambda d: d["controller"].update(mu_speed=1e9), "key 'controller.mu_speed' = 1000000000.0: must be a number in [0, 1e+08]"),
    (lambda d: d["controller"].update(p0_diag=[1.0, 1e9]), "key 'controller.p0_diag' = [1.0, 1000000000.0]: must be two numbers in [0, 1e+08]"),
    (lambda d: d["sensors"].update(range_noise_m=1e4), "key 'sensors.range_noise_m' = 10000.0: must be a number in [0, 1000] (m)"),
    (lambda d: d["sensors"].update(los_noise_deg=31.0), "key 'sensors.los_noise_deg' = 31.0: must be a number in [0, 30] (deg)"),
    (lambda d: d.update(seed=2**32), "key 'seed' = 4294967296: must be an integer in [0, 2^32 - 1]"),
    (lambda d: d.update(communication={"failure_at_s": 1e6}), "key 'communication.failure_at_s' = 1000000.0: must be a time in [0, 86400] (s) or null"),
    (lambda d: d["followers"]["F1"].update(initial=[400.0, 0.0, 0.0, 0.0]), "key 'followers.F1.initial' = [400.0, 0.0, 0.0, 0.0]: must be a list [Vx (m/s), Vy (m/s), X (m), Y (m)] with speed in (0, 340] m/s"),
    (lambda d: d["followers"]["F1"].update(initial=[30.0, 0.0, 2e5, 0.0]), "abs(X), abs(Y) <= 100000 m"),
    (lambda d: d["missions"][0]["slots"]["F1"].update(rho_d_m=2e4), "key 'missions[0].slots.F1.rho_d_m' = 20000.0: must be a number in (0, 10000] (m)"),
    (lambda d: d["leader"]["acceleration"]["normal"].update(amplitude=1e3), "key 'leader.acceleration.normal.amplitude' = 1000.0: must be a number in [-100, 100] (m/s^2)"),
    (lambda d: d["leader"]["acceleration"]["normal"].update(omega_radps=1e3), "key 'leader.acceleration.normal.omega_radps' = 1000.0: must be a number in [-100, 100] (rad/s)"),
    (lambda d: d["leader"]["acceleration"]["normal"].update(phi_rad=7.0), "key 'leader.acceleration.normal.phi_rad' = 7.0: must be a number in [-2 pi, 2 pi] (rad)"),
    (lambda d: d["leader"]["acceleration"].update(tangential={"type": "piecewise_constant", "times_s": [0.0, 1e6], "values": [0.0, 1.0]}),
     "key 'leader.acceleration.tangential.times_s' = [0.0, 1000000.0]: must be a list of at most 10000 increasing times from 0 to 86400 (s)"),
    (lambda d: d["leader"]["acceleration"].update(tangential={"type": "constant", "value": -200.0}),
     "key 'leader.acceleration.tangential.value' = -200.0: must be a number in [-100, 100] (m/s^2)"),
])
def test_every_value_has_an_upper_bound_named_in_the_message(edit, expected: str) -> None:
    assert expected in _bad(edit)


def test_speed_min_above_speed_max_is_a_scenario_error_not_a_solver_one() -> None:
    # was SolverSettings' ValueError without the file or the key (a traceback in the launcher)
    assert _bad(lambda d: d["controller"].update(speed_min_mps=70.0)) == (
        "scenario x.yaml: key 'controller.speed_min_mps' = 70.0: must be below controller.speed_max_mps (60 m/s)")


def _rename(new: object):
    def edit(d: dict) -> None:
        d["followers"][new] = d["followers"].pop("F1")
        for m in d["missions"]:
            m["slots"][new] = m["slots"].pop("F1")
        d.pop("reference")
    return edit


ROS_NAME = ("a ROS name token: 1 to 63 letters, digits or '_', not starting with a digit, without '__' "
            "(reserved by ROS, as in __ns)")


@pytest.mark.parametrize("name", ["F 1", "F-1", "1F", "", "Fé", "F__1", "F/1", "F" * 64, 7])
def test_follower_names_that_are_not_ros_names_are_refused_at_load(name: object) -> None:
    # each once flew in-process and crashed the ROS nodes (namespace /<name>)
    assert _bad(_rename(name)) == f"scenario x.yaml: key 'followers.{name}' = {name!r}: must be a follower name that is {ROS_NAME}"


@pytest.mark.parametrize("name", ["lead er", "1L", "", True])
def test_leader_names_that_are_not_ros_names_are_refused_at_load(name: object) -> None:
    assert _bad(lambda d: d["leader"].update(name=name)) == f"scenario x.yaml: key 'leader.name' = {name!r}: must be {ROS_NAME}"


@pytest.mark.parametrize("name", ["F1_b", "_F1", "f", "F" * 63])
def test_ros_names_are_accepted(name: str) -> None:
    d = copy.deepcopy(_raw())
    _rename(name)(d)
    assert parse_scenario(d, "x.yaml").names == ("leader", "F2", name)


@pytest.mark.parametrize(("reference", "expected"), [
    ("hello", "key 'reference' = 'hello': must be a mapping mode -> mission -> follower -> metrics"),
    ([["nmpcf", 1]], "key 'reference' = [['nmpcf', 1]]: must be a mapping mode -> mission -> follower -> metrics"),
    ({"fast": {}}, "key 'reference.fast' = 'fast': must be a mode, one of nmpcf, nmpcf-m, nmpcf-zero"),
    ({"nmpcf": {"IV": {}}}, "key 'reference.nmpcf.IV' = 'IV': must be a mission name, one of I, II, III"),
    ({"nmpcf": {"I": 5}}, "key 'reference.nmpcf.I' = 5: must be a mapping of keys"),
    ({"nmpcf": {"I": {"F9": {}}}}, "key 'reference.nmpcf.I.F9' = 'F9': must be a follower name, one of F1, F2"),
    ({"nmpcf-m": {"I": {"F1": {"terminal_distance_m": "x"}}}},
     "key 'reference.nmpcf-m.I.F1.terminal_distance_m' = 'x': must be a number in [0, 1e+06] (m) or absent"),
    ({"nmpcf": {"I": {"F1": {"slot_m": 1.0}}}}, "unknown key 'reference.nmpcf.I.F1.slot_m' (allowed here: terminal_distance_m, min_distance_m)"),
])
def test_malformed_reference_is_refused_at_load_not_at_the_end_of_the_run(reference: object, expected: str) -> None:
    assert expected in _bad(lambda d: d.update(reference=reference))


def test_reference_is_read_as_given(paper: Scenario) -> None:
    assert paper.reference["nmpcf-m"]["II"]["F2"] == {"terminal_distance_m": 0.34, "min_distance_m": 51.50}


def test_too_many_followers_are_refused() -> None:
    assert "key 'followers' = '65 followers': must be a mapping of 1 to 64 follower names" in _bad(
        lambda d: _more_followers(d, 65))
    d = copy.deepcopy(_raw())
    _more_followers(d, 64)
    assert len(parse_scenario(d, "x.yaml").followers) == 64
