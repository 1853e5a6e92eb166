"""Formation templates (core.templates, formation-template): slots against hand-computed values, start states
that keep every pair R_c + margin apart for every team size and shape, documents the loader reads, a flight."""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import shlex
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.cli import template as cli
from nmpc_formation.core.dynamics import slot_position, state_from_velocity
from nmpc_formation.core.metrics import min_pair_distance as team_min_distance
from nmpc_formation.core.metrics import slot_errors
from nmpc_formation.core.scenario import load_scenario, parse_scenario, read_yaml
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.templates import (
    SHAPES,
    FormationTemplate,
    assign_slots,
    make_template,
    min_pair_distance,
    scenario_document,
    shape_slots,
    slot_offsets,
)
from support.paths import PAPER, SCENARIOS

LEADER = [30.0, 0.0, 120.0, 0.0]
"""The paper's leader (Table 2): [Vx, Vy, X, Y]."""
C45 = 70.0 * math.sqrt(0.5)
"""70 m at 45 deg: 49.497 m behind and 49.497 m beside."""


def _deg(t: FormationTemplate, mission: int = 0) -> list[tuple[float, float]]:
    return [(s.rho_d, round(math.degrees(s.theta_d), 9)) for s in t.missions[mission].slots]


@pytest.mark.parametrize(("n", "shape", "want"), [
    (1, "v", [(70, -45)]),
    (1, "echelon-left", [(70, 45)]),
    (1, "line", [(70, -90)]),
    (2, "v", [(70, -45), (70, 45)]),  # paper.yaml mission I
    (2, "echelon", [(70, -45), (140, -45)]),
    (2, "line", [(70, -90), (70, 90)]),
    (3, "v", [(70, -45), (70, 45), (140, -45)]),
    (3, "echelon-left", [(70, 45), (140, 45), (210, 45)]),
    (8, "v", [(70, -45), (70, 45), (140, -45), (140, 45), (210, -45), (210, 45), (280, -45), (280, 45)]),
    (8, "echelon-right", [(70.0 * i, -45) for i in range(1, 9)]),
    (8, "line", [(70, -90), (70, 90), (140, -90), (140, 90), (210, -90), (210, 90), (280, -90), (280, 90)]),
])
def test_slots_are_the_hand_computed_ones(n: int, shape: str, want: list[tuple[float, float]]) -> None:
    assert _deg(make_template(n, shape, 70.0, LEADER)) == want


def test_v_of_eight_is_eight_followers_yaml_and_v_of_two_is_the_papers_mission_one() -> None:
    for n, path in ((8, SCENARIOS / "eight_followers.yaml"), (2, PAPER)):
        t = make_template(n, "v", 70.0, LEADER)
        assert {f: (s.rho_d, s.theta_d) for f, s in zip(t.names, t.missions[0].slots)} == \
            load_scenario(path).missions[0].slots


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, -150.0])
def test_start_is_the_slot_moved_back_along_the_heading_in_the_simulators_convention(heading_deg: float) -> None:
    g = math.radians(heading_deg)
    lead = [30.0 * math.cos(g), 30.0 * math.sin(g), 120.0, -40.0]
    t = make_template(3, "v", 70.0, lead, start_behind=50.0)
    state = state_from_velocity(*lead)
    for row, s in zip(t.initial, t.missions[0].slots):
        slot = slot_position(state, s.rho_d, s.theta_d)  # what metrics and the controller call the slot
        np.testing.assert_allclose(row[2:], slot - 50.0 * np.array([math.cos(g), math.sin(g)]), atol=1e-9)
        np.testing.assert_allclose(row[:2], lead[:2])


def test_start_of_one_follower_by_hand() -> None:
    t = make_template(1, "v", 70.0, LEADER)  # start_behind defaults to the spacing
    np.testing.assert_allclose(t.initial, [[30.0, 0.0, 120.0 - C45 - 70.0, -C45]], atol=1e-12)
    assert t.min_start_separation == pytest.approx(math.hypot(C45 + 70.0, C45))


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("angle", [30.0, 45.0, 90.0])
def test_no_two_starts_or_slots_closer_than_r_c_plus_margin_for_1_to_64_followers(shape: str, angle: float) -> None:
    rc, margin = 30.0, 10.0
    spacing = rc + margin  # the tightest spacing allowed
    for n in range(1, 65):
        t = make_template(n, shape, spacing, LEADER, collision_radius=rc, margin=margin, angle_deg=angle,
                          start_behind=25.0)
        starts = np.vstack([[LEADER[2], LEADER[3]], t.initial[:, 2:]])  # the leader too
        assert min_pair_distance(starts) >= rc + margin - 1e-9, (n, shape)
        assert t.min_start_separation == pytest.approx(min_pair_distance(starts))
        slots = np.vstack([[0.0, 0.0], slot_offsets(t.missions[0].slots)])
        assert min_pair_distance(slots) >= spacing - 1e-9, (n, shape)


def test_mission_change_is_a_permutation_of_the_new_shape_with_the_least_squared_moves() -> None:
    t = make_template(6, "v", 70.0, LEADER, changes=(("echelon", 60.0), ("line", 100.0)), duration=150.0)
    assert [(m.name, m.start, m.shape) for m in t.missions] == [
        ("M1 V", 0.0, "v"), ("M2 echelon right", 60.0, "echelon-right"), ("M3 line abreast", 100.0, "line")]
    for prev, m in itertools.pairwise(t.missions):
        assert sorted(_deg(t, t.missions.index(m))) == sorted((s.rho_d, round(math.degrees(s.theta_d), 9))
                                                              for s in shape_slots(6, m.shape, 70.0))
        a, b = slot_offsets(prev.slots), slot_offsets(m.slots)
        best = min(((a - b[list(p)]) ** 2).sum() for p in itertools.permutations(range(6)))
        assert ((a - b) ** 2).sum() == pytest.approx(best)
    # V to echelon right: the right arm moves back along its ray, the left arm crosses to ranks 1-3 in order
    assert _deg(t, 1) == [(280, -45), (70, -45), (350, -45), (140, -45), (420, -45), (210, -45)]


def test_assignment_equals_brute_force_on_random_points() -> None:
    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 7):
        a, b = rng.normal(size=(n, 2)) * 100, rng.normal(size=(n, 2)) * 100
        perm = assign_slots(a, b)
        assert sorted(perm.tolist()) == list(range(n))
        best = min(((a - b[list(p)]) ** 2).sum() for p in itertools.permutations(range(n)))
        assert ((a - b[perm]) ** 2).sum() == pytest.approx(best)


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"n": 0}, "followers 0: must be an integer in [1, 64]"),
    ({"n": 65}, "followers 65: must be an integer in [1, 64]"),
    ({"n": 2.0}, "followers 2.0: must be an integer"),
    ({"shape": "diamond"}, "shape 'diamond': must be one of v, echelon-right, echelon-left, line"),
    ({"spacing": 39.0}, "spacing 39.0: must be a number >= 40 (m): at least R_c + margin = 40 m"),
    ({"spacing": math.nan}, "spacing nan: must be a number >= 40"),
    ({"spacing": 50.0, "changes": (("echelon", 60.0),)}, "spacing 50.0: must be a number >= 56.5685"),
    ({"n": 64, "spacing": 400.0}, "spacing 400.0: must be at most 10000 m / 32 ranks = 312.5 m"),
    ({"angle_deg": 20.0}, "angle_deg 20.0: must be a number in [30, 90] (deg)"),
    ({"collision_radius": -1.0}, "collision_radius -1.0: must be a number in [0, 1000] (m)"),
    ({"start_behind": -5.0}, "start_behind -5.0: must be a number in [0, 10000] (m)"),
    ({"leader": [0.0, 0.0, 0.0, 0.0]}, "leader_initial [0.0, 0.0, 0.0, 0.0]: must be [Vx (m/s), Vy (m/s), X (m)"),
    ({"leader": [30.0, 0.0]}, "leader_initial [30.0, 0.0]: must be"),
    ({"changes": (("echelon", 150.0),)}, "changes[0] time 150.0: must be after the previous mission's start (0 s) "
                                         "and before the end (150 s)"),
    ({"changes": (("echelon", 80.0), ("v", 70.0))}, "changes[1] time 70.0: must be after the previous mission's"),
])
def test_bad_arguments_are_refused_with_one_sentence_naming_them(kwargs: dict[str, Any], words: str) -> None:
    args = {"n": 4, "shape": "v", "spacing": 70.0, "leader": LEADER, **kwargs}
    n, shape, spacing, leader = (args.pop(k) for k in ("n", "shape", "spacing", "leader"))
    with pytest.raises(ValueError) as exc:
        make_template(n, shape, spacing, leader, duration=150.0, **args)
    assert str(exc.value).startswith(words)
    assert "\n" not in str(exc.value)


def _document(n: int, **kw: Any) -> dict[str, Any]:
    base = read_yaml(PAPER)
    t = make_template(n, "v", 70.0, base["leader"]["initial"], **kw)
    return scenario_document(base, t, name=f"v{n}", description="test")


def test_document_loads_with_the_bases_leader_and_controller_and_the_templates_team() -> None:
    doc = _document(16, changes=(("echelon-left", 60.0),), duration=150.0)
    sc = parse_scenario(copy.deepcopy(doc))
    paper = load_scenario(PAPER)
    assert (sc.leader.name, sc.leader_profile, sc.controller, sc.sensors) == (
        paper.leader.name, paper.leader_profile, paper.controller, paper.sensors)
    assert [f.name for f in sc.followers] == [f"F{i}" for i in range(1, 17)]
    assert [(m.name, m.start, m.end) for m in sc.missions] == [("M1 V", 0.0, 60.0), ("M2 echelon left", 60.0, 150.0)]
    assert sc.reference == {}  # the paper's Table 4 is about its two followers
    assert sc.missions[0].slots["F15"] == pytest.approx((560.0, -math.pi / 4))


def test_thirty_two_and_sixty_four_followers_load() -> None:
    assert len(parse_scenario(_document(32)).followers) == 32
    assert len(load_scenario(SCENARIOS / "thirty_two_followers.yaml").followers) == 32
    doc = _document(64)
    assert len(parse_scenario(copy.deepcopy(doc)).followers) == 64
    doc["followers"]["F65"] = copy.deepcopy(doc["followers"]["F64"])  # one more than the loader takes
    with pytest.raises(ValueError, match="1 to 64 follower names"):
        parse_scenario(doc)


def test_cli_writes_a_file_that_loads_with_a_header_saying_how(tmp_path, capsys) -> None:
    out = tmp_path / "v16.yaml"
    argv = ["--followers", "16", "--shape", "v", "--spacing", "70", "--then", "echelon@60", "--base", str(PAPER),
            "--out", str(out)]
    assert cli.main(argv) == 0
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# Generated by formation-template")
    assert "formation-template --followers 16 --shape v --spacing 70 --then echelon@60" in text.splitlines()[1]
    sc = load_scenario(out)
    assert len(sc.followers) == 16 and [m.name for m in sc.missions] == ["M1 V", "M2 echelon right"]
    assert yaml.safe_load(text)["followers"]["F1"] == {"initial": [30.0, 0.0, 0.502525317, -49.497474683]}
    assert "wrote" in capsys.readouterr().out


def test_cli_writes_thirty_two_followers_that_load(tmp_path, capsys) -> None:
    out = tmp_path / "v32.yaml"
    assert cli.main(["--followers", "32", "--shape", "v", "--spacing", "60", "--out", str(out), "--base",
                     str(PAPER)]) == 0
    assert capsys.readouterr().err == ""
    assert len(load_scenario(out).followers) == 32


@pytest.mark.parametrize(("argv", "words"), [
    (["--followers", "0"], "formation-template: followers 0: must be an integer in [1, 64]"),
    (["--spacing", "20"], "formation-template: spacing 20.0: must be a number >= 40"),
    (["--shape", "x"], "formation-template: shape 'x': must be one of"),
    (["--then", "echelon"], "formation-template: --then 'echelon': must be SHAPE@T"),
    (["--then", "echelon@200"], "formation-template: changes[0] time 200.0: must be after"),
    (["--base", "/nonexistent.yaml"], "formation-template: scenario /nonexistent.yaml: cannot be read"),
    (["--followers", "many"], "formation-template: argument --followers: invalid int value: 'many'"),
    (["--out", "/proc/x/y.yaml"], "formation-template: --out /proc/x/y.yaml:"),
])
def test_cli_bad_arguments_one_line_exit_2(tmp_path, capsys, argv: list[str], words: str) -> None:
    args = {"--followers": "4", "--shape": "v", "--spacing": "70", "--base": str(PAPER),
            "--out": str(tmp_path / "x.yaml")}
    args.update(dict(zip(argv[::2], argv[1::2])))
    try:
        rc = cli.main([x for kv in args.items() for x in kv])
    except SystemExit as exc:  # argparse's own refusals
        rc = int(exc.code or 0)
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith(words), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x.yaml").exists()


def test_committed_files_are_what_the_cli_makes_of_their_header(tmp_path) -> None:
    for path in sorted(SCENARIOS.rglob("*.yaml")):
        lines = path.read_text(encoding="utf-8").splitlines()
        if not lines[0].startswith("# Generated by formation-template"):
            continue
        argv = shlex.split(lines[1].lstrip("# "))[1:]
        out = argv.index("--out") + 1
        argv[out] = str(tmp_path / path.name)
        argv[argv.index("--base") + 1] = str(SCENARIOS / argv[argv.index("--base") + 1].split("/")[-1])
        assert cli.main(argv) == 0
        made = (tmp_path / path.name).read_text(encoding="utf-8").splitlines()
        assert made[2:] == lines[2:], path.name


def test_sixteen_in_a_v_join_without_coming_near_r_c(margins) -> None:
    """25 s of 16 followers behind a leader flying straight: they close from 70 m behind their slots.

    Measured (nmpcf-m): closest pair 67.4 m, terminal slot error max 16.5 m, median 10.3 m."""
    base = read_yaml(PAPER)
    base["leader"]["acceleration"] = {"tangential": {"type": "constant", "value": 0.0},
                                      "normal": {"type": "constant", "value": 0.0}}
    t = make_template(16, "v", 70.0, base["leader"]["initial"])
    sc = parse_scenario(scenario_document(base, t, name="v16", description="test", duration=25.0))
    series = run_scenario(sc, "nmpcf-m")
    margins.above("closest pair", team_min_distance(series.states).min(), sc.controller.collision_radius + 20.0)
    err = slot_errors(sc, series.states)
    assert np.all(err[0] == pytest.approx(70.0))
    margins.below("worst terminal slot error", np.nanmax(err[-1]), 50.0)  # 3x the measured 16.5 m
    margins.below("median terminal slot error", np.nanmedian(err[-1]), 31.0)  # 3x 10.3 m


def test_sixteen_with_neighbour_limited_sensing_listen_to_few_and_keep_apart(margins) -> None:
    """The sixteen_followers scenario (follower_range_m 150): a follower sees, avoids and listens to the followers
    within 150 m only, so each takes 2-4 other followers' intents a step, not 15, and the V still keeps far from R_c.

    Measured (auto, 20 s): other followers' intents heard per step 1.55-3.98 a follower (mean 3.31), closest pair
    62.6 m, solve p50 0.31 ms; with follower_range_m .inf: 14.92 heard (none at step 0), closest pair 62.6 m, solve
    p50 1.14 ms."""
    sc = load_scenario(SCENARIOS / "sixteen_followers.yaml")
    assert sc.sensors.follower_range == 150.0
    sc = dataclasses.replace(sc, duration=20.0)
    series = run_scenario(sc, "auto")
    heard = np.array(series.meta["intents_heard_mean"])
    assert heard.max() <= 4.0 and heard.min() >= 0.9, heard
    margins.above("closest pair", team_min_distance(series.states).min(), sc.controller.collision_radius + 20.0)
    full = run_scenario(dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, follower_range=math.inf),
                                            duration=2.0), "auto")
    assert np.array(full.meta["intents_heard_mean"]) == pytest.approx(15.0 * 19 / 20, abs=0.01)  # none at step 0


@pytest.mark.parametrize("spell", ["same", "dotted", "hard_link"])
def test_cli_refuses_to_write_over_its_own_base_and_leaves_it_byte_for_byte(tmp_path, capsys, spell: str) -> None:
    """Issue 25: --base X --out X overwrote its input (a tracked scenario file); one line, exit 2."""
    base = tmp_path / "base.yaml"
    base.write_bytes(PAPER.read_bytes())
    before = base.read_bytes()
    out = {"same": base, "dotted": tmp_path / "sub" / ".." / "base.yaml", "hard_link": tmp_path / "link.yaml"}[spell]
    if spell == "dotted":
        (tmp_path / "sub").mkdir()
    if spell == "hard_link":
        out.hardlink_to(base)
    rc = cli.main(["--followers", "4", "--shape", "v", "--spacing", "70", "--base", str(base), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err == (f"formation-template: --out {out}: is the --base file {base}: not overwriting the "
                               "input (write the new scenario to another path)\n"), err
    assert base.read_bytes() == before


def test_cli_replaces_an_existing_other_file_as_documented(tmp_path, capsys) -> None:
    """Regenerating a committed file writes over it (its header's command, config/scenarios/README.md)."""
    out = tmp_path / "v4.yaml"
    out.write_text("old\n", encoding="utf-8")
    assert cli.main(["--followers", "4", "--shape", "v", "--spacing", "70", "--base", str(PAPER),
                     "--out", str(out)]) == 0
    assert len(load_scenario(out).followers) == 4
