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

PAPER = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "paper.yaml"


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
    (lambda d: d["controller"].update(horizon_steps=-5), "key 'controller.horizon_steps' = -5: must be an integer >= 1"),
    (lambda d: d["controller"].update(dt_s=0), "key 'controller.dt_s' = 0: must be a number > 0"),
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
