"""The airframe's envelope in the controller (issue 26, item 3): controller.a_t_min_mps2, a_t_max_mps2,
a_n_max_mps2. The keys and their one-line errors, the simulator's command check, the loader's check of the leader's
profile, and the paper's missions flown by J3Cubs with the Cub's envelope (bounds wide against the spread the four
CPU paths of scripts/test_cpu_paths.sh gave: docs/jsbsim.md, "The envelope in the controller")."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.cli import sim
from nmpc_formation.core.command_check import CommandInbox, beyond_envelope, beyond_u_max
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.follower import FollowerConfig, FollowerController
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import SolverSettings
from support.paths import PAPER

CUBS = PAPER.parent / "paper_jsbsim.yaml"
U_MAX = 2.0 * 9.81
BOX = (-0.5, 0.7, -9.81, 9.81)


def _doc(**controller: Any) -> dict[str, Any]:
    d = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    d["controller"].update(controller)
    return d


def _refused(doc: dict[str, Any]) -> str:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    return msg


# --- the keys -------------------------------------------------------------------------------------------------


def test_absent_keys_are_u_max_on_each_axis_and_the_keys_fill_the_settings() -> None:
    paper = parse_scenario(_doc(), "x.yaml").controller
    assert (paper.a_t_min, paper.a_t_max, paper.a_n_max) == (None, None, None)
    assert paper.envelope == (-U_MAX, U_MAX, -U_MAX, U_MAX)
    nulls = parse_scenario(_doc(a_t_min_mps2=None, a_t_max_mps2=None, a_n_max_mps2=None), "x.yaml").controller
    assert nulls == paper
    cub = parse_scenario(_doc(a_t_min_mps2=-3.5, a_t_max_mps2=3.5, a_n_max_mps2=9.81), "x.yaml").controller
    assert cub.envelope == (-3.5, 3.5, -9.81, 9.81)
    one = parse_scenario(_doc(a_t_max_mps2=5.0), "x.yaml").controller  # one axis narrowed, the others u_max
    assert one.envelope == (-U_MAX, 5.0, -U_MAX, U_MAX)


@pytest.mark.parametrize(("key", "value", "expected"), [
    ("a_t_min_mps2", 0.5, "key 'controller.a_t_min_mps2' = 0.5: must be a number in [-u_max, 0) (m/s^2) or null"),
    ("a_t_min_mps2", 0.0, "key 'controller.a_t_min_mps2' = 0.0: must be a number in [-u_max, 0)"),
    ("a_t_min_mps2", -20.0, "key 'controller.a_t_min_mps2' = -20.0: must be within u_max (controller.u_max_g = 2): "
                            "a number in [-19.62, 0) (m/s^2)"),
    ("a_t_max_mps2", -0.7, "key 'controller.a_t_max_mps2' = -0.7: must be a number in (0, u_max] (m/s^2) or null"),
    ("a_t_max_mps2", 19.7, "key 'controller.a_t_max_mps2' = 19.7: must be within u_max (controller.u_max_g = 2): "
                           "a number in (0, 19.62] (m/s^2)"),
    ("a_n_max_mps2", 0.0, "key 'controller.a_n_max_mps2' = 0.0: must be a number in (0, u_max] (m/s^2) or null"),
    ("a_n_max_mps2", "tan", "key 'controller.a_n_max_mps2' = 'tan': must be a number in (0, u_max]"),
    ("a_n_max_mps2", float("nan"), "key 'controller.a_n_max_mps2' = nan: must be a number in (0, u_max]"),
    ("a_n_max_mps2", 1e300, "key 'controller.a_n_max_mps2' = 1e+300: must be a number in (0, u_max]"),
])
def test_bad_envelope_keys_are_refused_in_one_line_naming_the_key(key: str, value: Any, expected: str) -> None:
    assert expected in _refused(_doc(**{key: value}))


def test_the_envelope_is_checked_against_this_scenarios_u_max() -> None:
    msg = _refused(_doc(u_max_g=1.0, a_n_max_mps2=10.0))
    assert "key 'controller.a_n_max_mps2' = 10.0: must be within u_max (controller.u_max_g = 1): a number in " \
           "(0, 9.81] (m/s^2)" in msg


def test_the_safety_filter_takes_the_envelope_and_the_lag_of_the_controller() -> None:
    """Refused at load before the filter honoured the envelope (issue 27); now its box is the envelope's and its
    backups fly the airframe's lag (docs/safety_filter.md)."""
    doc = yaml.safe_load(CUBS.read_text(encoding="utf-8"))
    doc["controller"]["safety_filter"] = True
    sc = parse_scenario(doc, "x.yaml")
    fc = FollowerController(FollowerConfig(name="F1", others=("leader",), solver=sc.controller))
    assert fc.safety is not None
    assert fc.safety.settings.box == (-0.5, 0.7, 9.81)
    assert (fc.safety.settings.lag_t, fc.safety.settings.lag_n) == (0.6, 0.7)
    parse_scenario(_doc(safety_filter=True), "x.yaml")  # without the envelope: as before


def test_solver_settings_refuse_an_envelope_outside_u_max() -> None:
    for kw in ({"a_t_min": 0.1}, {"a_t_min": -20.0}, {"a_t_max": 0.0}, {"a_t_max": 20.0}, {"a_n_max": -1.0}):
        with pytest.raises(ValueError, match="solver setting 'a_"):
            SolverSettings(**kw)


def test_formation_sim_exits_2_on_a_bad_envelope_key_in_one_line(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(_doc(a_t_max_mps2=-1.0)), encoding="utf-8")
    rc = sim.main(["--scenario", str(f), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "key 'controller.a_t_max_mps2' = -1.0" in err
    assert "Traceback" not in err


# --- the simulator's command check ----------------------------------------------------------------------------


def test_beyond_envelope_is_beyond_u_max_with_the_u_max_box() -> None:
    rng = np.random.default_rng(1)
    cmd = rng.normal(0.0, 15.0, (1000, 2))
    cmd[:10] = [[U_MAX, -U_MAX]] * 10  # on the bound: flyable
    assert np.array_equal(beyond_envelope(cmd, (-U_MAX, U_MAX, -U_MAX, U_MAX)), beyond_u_max(cmd, U_MAX))


@pytest.mark.parametrize(("cmd", "reason"), [
    ([0.7, 9.81], ""),            # on the faces: flyable
    ([-0.5, -9.81], ""),
    ([0.0, 0.0], ""),
    ([0.71, 0.0], "beyond_u_max"),   # beyond a_t_max
    ([-0.51, 0.0], "beyond_u_max"),  # below a_t_min
    ([0.0, 9.82], "beyond_u_max"),   # beyond a_n_max, either turn
    ([0.0, -9.82], "beyond_u_max"),
    ([0.0, 25.0], "beyond_u_max"),   # beyond u_max itself
])
def test_a_command_outside_the_envelope_is_refused_like_one_beyond_u_max(cmd: list[float], reason: str) -> None:
    box = CommandInbox(["leader", "F1"], U_MAX, 0.1, 0.5, lockstep=True, envelope=BOX)
    assert box.offer("F1", 3, np.array(cmd), 3) == reason
    assert box.has("F1", 3) == (not reason)
    if reason:
        assert box.refused["F1"] == {"beyond_u_max": 1}
        line = box.describe("F1", 3, np.array(cmd), 3, reason)
        assert "beyond the envelope a_T in [-0.5, 0.7], abs(a_N) <= 9.81 m/s^2 (u_max = 19.62)" in line


def test_without_an_envelope_the_inbox_is_what_it_was() -> None:
    box = CommandInbox(["F1"], U_MAX, 0.1, 0.5, lockstep=True)
    assert box.envelope == (-U_MAX, U_MAX, -U_MAX, U_MAX)
    assert box.offer("F1", 0, np.array([5.0, -19.0]), 0) == ""
    assert box.describe("F1", 1, np.array([20.0, 0.0]), 1, "beyond_u_max").endswith(
        "beyond u_max = 19.62 m/s^2 per axis")


@pytest.mark.parametrize("envelope", [(0.1, 0.7, -9.81, 9.81), (-0.5, -0.1, -9.81, 9.81), (-0.5, 0.7, -9.81, 25.0),
                                      (-0.5, 0.7)])
def test_the_inbox_refuses_an_envelope_that_is_not_a_box_inside_u_max(envelope: tuple[float, ...]) -> None:
    with pytest.raises(ValueError, match="envelope"):
        CommandInbox(["F1"], U_MAX, 0.1, 0.5, lockstep=True, envelope=envelope)  # type: ignore[arg-type]


# --- the loader's check of the leader's profile ---------------------------------------------------------------


def test_a_leader_profile_outside_the_envelope_is_refused_naming_the_axis_the_value_and_the_keys() -> None:
    msg = _refused(_doc(a_t_min_mps2=-0.5, a_t_max_mps2=0.7))  # paper.yaml: a_LT = 3 e^(-t/10) sin t
    assert ("leader leader: profile 'leader.acceleration.tangential' is 0.8604 m/s^2 at t = 0.3 s, outside the "
            "envelope a_T in [-0.5, 0.7] m/s^2 (controller.a_t_min_mps2, a_t_max_mps2)") in msg
    msg = _refused(_doc(a_n_max_mps2=5.0))  # a_LN = 1 + 10 e^(-t/10) sin t
    assert "profile 'leader.acceleration.normal' is 5.56 m/s^2 at t = 0.5 s, outside the envelope abs(a_N) <= 5 " \
           "m/s^2 (controller.a_n_max_mps2)" in msg


def test_a_profile_on_the_faces_of_the_envelope_is_flown() -> None:
    d = _doc(a_t_min_mps2=-0.5, a_t_max_mps2=0.7, a_n_max_mps2=9.81)
    d["leader"]["acceleration"] = {"tangential": {"type": "piecewise_constant", "times_s": [0.0, 10.0],
                                                  "values": [0.7, -0.5]},
                                   "normal": {"type": "constant", "value": -9.81}}
    parse_scenario(d, "x.yaml")
    bad = copy.deepcopy(d)
    bad["leader"]["acceleration"]["tangential"]["values"] = [0.7, -0.52]
    assert "'leader.acceleration.tangential' is -0.52 m/s^2 at t = 10 s" in _refused(bad)


def test_beyond_u_max_keeps_its_message_where_the_envelope_leaves_that_axis_at_u_max() -> None:
    d = _doc(a_t_min_mps2=-3.5, a_t_max_mps2=3.5)
    d["leader"]["acceleration"]["normal"]["amplitude"] = 100.0
    assert "peaks at 86.86 m/s^2 (t = 1.5 s), beyond u_max = 19.62 m/s^2" in _refused(d)


# --- the paper's missions on J3Cubs with the Cub's envelope ---------------------------------------------------


def _both_modes(path: Path) -> dict[str, Any]:
    """The scenario at ``path`` and its flights in nmpcf and nmpcf-m."""
    sc = load_scenario(path)
    return {"scenario": sc, **{mode: run_scenario(sc, mode) for mode in ("nmpcf", "nmpcf-m")}}


@pytest.fixture(scope="module")
def cub_flights() -> dict[str, Any]:
    return _both_modes(CUBS)


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_cubs_with_the_envelope_command_within_it_stay_clear_of_r_c_and_end_near_their_slots(
        cub_flights: dict[str, Any], mode: str, margins) -> None:  # type: ignore[no-untyped-def]
    """paper_jsbsim.yaml (150 s, every mission) with a_T in [-0.5, 0.7] and abs(a_N) <= 9.81 m/s^2. Measured on the
    four CPU paths (docs/jsbsim.md): terminal abs(rho - rho_d) F1 / F2, nmpcf 17.80 / 1.38 (I), 0.23 / 0.04 (II),
    1.55 / 2.05 (III) on all four; nmpcf-m 6.61 / 0.08, 0.05-0.10 / 0.28-0.31, 0.06-0.08 / 0.08; smallest
    separation 39.2 m (nmpcf) and 35.1-35.7 m (nmpcf-m); RMS a_T 0.4-0.5 m/s^2; throttle at a limit 9-14 % of the
    FDM steps. Without the envelope the same flights spread by up to 15 m over the paths. Mission I's F1 ends far
    off because its join needs a braking the 5 s horizon does not see (docs/jsbsim.md): its bound is 25 m, the
    others' 5 m, about 2.5 times the largest value."""
    sc = cub_flights["scenario"]
    s = cub_flights[mode]
    lo_t, hi_t, lo_n, hi_n = sc.controller.envelope
    assert (lo_t, hi_t, lo_n, hi_n) == BOX
    a = s.commands[:, 1:, :]  # the followers' commands, every step
    assert (a[..., 0] >= lo_t).all() and (a[..., 0] <= hi_t).all()
    assert (a[..., 1] >= lo_n).all() and (a[..., 1] <= hi_n).all()
    assert (a[..., 0] == hi_t).any() and (a[..., 0] == lo_t).any()  # the envelope is what holds them
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), sc.controller.collision_radius)
    for m in ms:
        for f, e in m["followers"].items():
            bound = 25.0 if (m["name"], f) == ("I", "F1") else 5.0
            margins.below(f"{f} terminal range error {m['name']}", e["terminal_range_error_m"], bound, e)
    for i, f in enumerate(("F1", "F2")):
        margins.below(f"{f} RMS a_T commanded", float(np.sqrt(np.mean(a[:, i, 0] ** 2))), 2.0)
        sat = s.meta["truth"]["vehicles"][f]["saturated_share"]["throttle"]
        margins.below(f"{f} share of FDM steps at a throttle limit", sat, 0.4)


# --- the J3Cubs trading height for speed (docs/jsbsim.md, "Trading height for speed") ------------------------------


@pytest.fixture(scope="module")
def energy_flights() -> dict[str, Any]:
    return _both_modes(CUBS.parent / "paper_jsbsim_energy.yaml")


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_cubs_trading_height_for_speed_end_every_mission_within_3_m(
        energy_flights: dict[str, Any], mode: str, margins) -> None:  # type: ignore[no-untyped-def]
    """paper_jsbsim_energy.yaml, ideal sensors: issue 26's floor (abs(rho - rho_d) <= 3 m at every mission's end, never
    below R_c), which mission I's join missed on the throttle alone (5.5 m NMPCF-M, 18.2 m NMPCF, the test above).
    Measured on the four CPU paths: worst 2.23-2.24 m (nmpcf, I, F2) and 1.11 m (nmpcf-m, III, F2); smallest separation
    53.4-53.5 / 51.6 m; F1 dives 10.9 m (nmpcf) to join, the band (40 m) never reached."""
    sc = energy_flights["scenario"]
    s = energy_flights[mode]
    a = s.commands[:, 1:, :]
    assert sc.controller.envelope[:2] == (-1.0, 1.0) and sc.truth.energy_band == 40.0
    assert (a[..., 0] >= -1.0).all() and (a[..., 0] <= 1.0).all()
    assert (a[..., 0] > 0.7).any() and (a[..., 0] < -0.5).any()  # beyond the throttle's own range, both ways
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), sc.controller.collision_radius)
    for m in ms:
        for f, e in m["followers"].items():
            margins.below(f"{f} terminal range error {m['name']}", e["terminal_range_error_m"], 3.0, e)
    h = s.meta["truth"]["vehicles"]["F1"]
    margins.above("F1 height traded (m)", sc.truth.altitude - h["altitude_min_m"], 3.0)
    margins.below("F1 lowest altitude below the band (m)", sc.truth.altitude - h["altitude_min_m"], 40.0 + 3.0)
