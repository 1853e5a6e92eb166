"""Offset-free slot tracking (issue 26 item 4; core/offset_free.py, docs/offset_free.md): controller.offset_free and
controller.terminal_braking_weight. The slot's input against known answers, the kernels' gradient with the new
terms against finite differences, the keys, the paper's formulation untouched without them, and the paper's
missions flown with them (bounds wide against the spread of the four CPU paths of scripts/test_cpu_paths.sh:
docs/offset_free.md)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.core import kernels as K
from nmpc_formation.core.dynamics import slot_position
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.offset_free import achieved_accel, slot_reference
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings
from support.paths import PAPER

CUBS_OF = PAPER.parent / "paper_jsbsim_offset_free.yaml"


# --- the slot's input -------------------------------------------------------------------------------------------


def test_a_straight_leader_s_slot_needs_no_input_and_flies_at_its_speed() -> None:
    u, v_s, psi, g_l = slot_reference(30.0, 0.4, np.zeros((20, 2)), 70.0, math.radians(45.0), 0.1)
    np.testing.assert_allclose(u, 0.0, atol=1e-12)
    assert v_s == pytest.approx(30.0) and psi == pytest.approx(0.4) and g_l == pytest.approx(0.4)


@pytest.mark.parametrize("theta_d_deg", [0.0, 45.0, -45.0, 120.0])
def test_in_a_steady_turn_the_slot_flies_a_circle_about_the_same_centre(theta_d_deg: float) -> None:
    """Leader at V on a circle of radius R = V^2 / a_N: the slot is a point fixed in the leader's frame, so it flies
    the circle through it about the same centre at the same rate omega: V_s = omega R_s, a_N = omega V_s, a_T = 0."""
    v, a_n, rho_d, th = 30.0, 2.0, 70.0, math.radians(theta_d_deg)
    u, v_s, _, _ = slot_reference(v, 0.0, np.tile([0.0, a_n], (10, 1)), rho_d, th, 0.1)
    omega, radius = a_n / v, v * v / a_n
    centre = np.array([0.0, radius])  # leader at the origin heading +x, turning left
    r_s = float(np.hypot(*(slot_position(np.array([0.0, 0.0, v, 0.0]), rho_d, th) - centre)))
    assert v_s == pytest.approx(omega * r_s, rel=1e-9)
    np.testing.assert_allclose(u[0], [0.0, omega * omega * r_s], rtol=1e-9, atol=1e-12)


def test_the_slot_s_input_is_the_second_derivative_of_its_path() -> None:
    """A manoeuvring leader (a_T = 0.5, a_N = 1 + 0.3 t m/s^2), flown in fine steps: the slot's acceleration by
    central differences of its positions, in the slot's own tangential/normal axes, equals u_ref at t = 1 s."""
    rho_d, th, h = 70.0, math.radians(-45.0), 1e-3
    n = 1100
    acc = np.stack([np.full(n, 0.5), 1.0 + 0.3 * np.arange(n) * h], axis=1)
    u, _, _, _ = slot_reference(30.0, 0.2, acc, rho_d, th, h)
    lead = np.array([0.0, 0.0, 30.0, 0.2])
    pts = []
    for i in range(1002):  # the leader stepped as the prediction steps it (Euler), the slot's position each step
        pts.append(slot_position(lead, rho_d, th))
        lead = lead + h * np.array([lead[2] * math.cos(lead[3]), lead[2] * math.sin(lead[3]), acc[i, 0],
                                    acc[i, 1] / lead[2]])
    k = 1000
    vel = (pts[k + 1] - pts[k - 1]) / (2 * h)
    accel = (pts[k + 1] - 2 * pts[k] + pts[k - 1]) / (h * h)
    tang = vel / np.linalg.norm(vel)
    normal = np.array([-tang[1], tang[0]])
    np.testing.assert_allclose(u[k], [accel @ tang, accel @ normal], atol=2e-3)
    assert abs(u[k, 0]) > 0.5 and abs(u[k, 1]) > 0.5  # both axes carry something


def test_achieved_acceleration_is_what_the_speed_and_track_did() -> None:
    np.testing.assert_allclose(achieved_accel(30.0, 0.1, 30.2, 0.11, 0.1, np.array([5.0, 5.0])),
                               [2.0, 30.1 * 0.01 / 0.1])
    across = achieved_accel(30.0, math.pi - 0.005, 30.0, -math.pi + 0.005, 0.1, np.zeros(2))
    assert across[1] == pytest.approx(30.0 * 0.01 / 0.1)  # across +-pi, wrapped
    np.testing.assert_array_equal(achieved_accel(30.0, 0.0, math.nan, 0.0, 0.1, np.array([1.0, 2.0])), [1.0, 2.0])
    np.testing.assert_array_equal(achieved_accel(30.0, 0.0, 31.0, 0.0, 0.0, np.array([1.0, 2.0])), [1.0, 2.0])


# --- the kernels with the new terms -----------------------------------------------------------------------------


def _fd_check(prob: Problem, u: np.ndarray, p: np.ndarray) -> None:
    g = np.empty_like(u)
    K.cost_and_gradient(prob.own, prob.others, prob.accel, u, p, g)
    fd = np.empty_like(u)
    scratch = np.empty_like(u)
    h = 1e-5
    for i in range(u.shape[0]):
        for c in range(2):
            up = u.copy()
            up[i, c] += h
            um = u.copy()
            um[i, c] -= h
            fd[i, c] = (K.cost_and_gradient(prob.own, prob.others, prob.accel, up, p, scratch)
                        - K.cost_and_gradient(prob.own, prob.others, prob.accel, um, p, scratch)) / (2 * h)
    scale = np.abs(fd).max()
    assert scale > 1.0
    np.testing.assert_allclose(g, fd, atol=1e-5 * scale)


@pytest.mark.parametrize("case", ["slot-ahead-too-fast", "slot-behind-too-slow", "speed-matched"])
def test_adjoint_gradient_with_the_offset_free_terms_matches_finite_differences(case: str) -> None:
    """The deviation from u_ref and the braking term (each face of it active) against central differences."""
    rng = np.random.default_rng(7)
    n = 20
    v_f = {"slot-ahead-too-fast": 36.0, "slot-behind-too-slow": 20.0, "speed-matched": 30.5}[case]
    rho = {"slot-ahead-too-fast": 110.0, "slot-behind-too-slow": 40.0, "speed-matched": 100.0}[case]
    own = np.array([v_f, 0.05])
    # the leader ahead (lambda ~ its heading): rho > rho_d puts the slot ahead of the follower, rho < rho_d behind
    oth = np.array([[rho, 0.02, -2.0, 0.01, 30.0, 0.0], [150.0, 1.5, 1.0, -0.02, 28.0, 0.3]])
    acc = rng.normal(0, 1, (n, 2, 2))
    acc[:, 0, 0] = 0.0  # the leader holds its speed: V_s stays near 30 m/s
    u = rng.normal(0, 0.3, (n, 2))
    prob = Problem(own, oth, acc, rho_d=70.0, theta_d=0.0)
    s = SolverSettings(horizon=n, a_t_min=-0.5, a_t_max=0.7, a_n_max=9.81, offset_free=True,
                       terminal_braking_weight=10.0)
    p = NmpcSolver(s).params_for(prob)
    assert p.shape == (K.P_OF_UREF + 2 * n,) and p[K.P_OF_ON_UREF] == 1.0
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, 2, 6))
    K.rollout(own, oth, acc, u, p, own_tr, oth_tr)
    brake = K._braking(own_tr, oth_tr, p)
    if case == "speed-matched":
        assert brake[0] == 0.0
    else:
        assert brake[0] > 0.0 and (brake[1] > 0.0) == (case == "slot-ahead-too-fast")
    _fd_check(prob, u, p)


def test_with_a_command_delay_the_airframe_flies_the_commands_already_sent_first() -> None:
    """command_delay 0.3 s = 3 steps: the own speed follows the three past a_T, then u(0), u(1), ...; the inputs of the
    last three steps fly beyond the horizon (only their effort counts)."""
    n = 10
    past = np.array([[0.5, 0.0], [-0.5, 1.0], [0.2, 0.0]])
    u = np.column_stack([np.arange(1.0, n + 1.0), np.zeros(n)])
    prob = Problem(np.array([30.0, 0.0]), np.array([[80.0, 0.1, 0.0, 0.0, 30.0, 0.0]]), np.zeros((n, 1, 2)), 70.0,
                   0.2, past_inputs=past)
    solver = NmpcSolver(SolverSettings(horizon=n, command_delay=0.3))
    assert solver.delay_steps == 3
    p = solver.params_for(prob)
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, 1, 6))
    K.rollout(prob.own, prob.others, prob.accel, u, p, own_tr, oth_tr)
    flown = np.concatenate([past[:, 0], u[:n - 3, 0]])
    np.testing.assert_allclose(np.diff(own_tr[:, 0]) / 0.1, flown, rtol=1e-12)
    with pytest.raises(ValueError, match="past_inputs"):
        solver.params_for(dataclasses.replace(prob, past_inputs=past[:2]))
    for bad in (-0.1, 5.0, 6.0):  # 5 s is the whole 50-step horizon
        with pytest.raises(ValueError, match="command_delay"):
            SolverSettings(command_delay=bad)


@pytest.mark.parametrize("delay", [0.1, 0.3])
def test_adjoint_gradient_with_a_command_delay_matches_finite_differences(delay: float) -> None:
    """Every offset-free term and the delay together (the braking term active), against central differences."""
    rng = np.random.default_rng(11)
    n = 20
    oth = np.array([[110.0, 0.02, -2.0, 0.01, 30.0, 0.0], [60.0, 1.5, 1.0, -0.02, 28.0, 0.3]])
    acc = rng.normal(0, 1, (n, 2, 2))
    acc[:, 0, 0] = 0.0
    past = rng.normal(0, 1, (int(round(delay / 0.1)), 2))
    prob = Problem(np.array([36.0, 0.05]), oth, acc, rho_d=70.0, theta_d=0.0, past_inputs=past)
    s = SolverSettings(horizon=n, a_t_min=-0.5, a_t_max=0.7, a_n_max=9.81, offset_free=True,
                       terminal_braking_weight=10.0, command_delay=delay, collision_radius=60.0)
    _fd_check(prob, rng.normal(0, 0.3, (n, 2)), NmpcSolver(s).params_for(prob))


def test_without_the_keys_the_kernels_get_the_paper_s_parameter_vector() -> None:
    """Absent keys: the vector of 19 entries and the same cost to the bit; the terms off when the leader is lost."""
    rng = np.random.default_rng(1)
    n = 10
    prob = Problem(np.array([30.0, 0.0]), np.array([[80.0, 0.1, 0.0, 0.0, 30.0, 0.0]]), rng.normal(0, 1, (n, 1, 2)),
                   70.0, 0.2)
    u = rng.normal(0, 2, (n, 2))
    p = NmpcSolver(SolverSettings(horizon=n)).params_for(prob)
    assert p.shape == (K.N_PARAMS,)
    lost = dataclasses.replace(prob, track=False)
    assert NmpcSolver(SolverSettings(horizon=n, offset_free=True)).params_for(lost).shape == (K.N_PARAMS,)
    q = NmpcSolver(SolverSettings(horizon=n, offset_free=True, terminal_braking_weight=1.0,
                                  command_delay=0.2)).params_for(lost)  # the delay stays, the slot's terms go
    assert q[K.P_OF_DELAY] == 2.0 and q[K.P_OF_ON_UREF] == 0.0 and q[K.P_OF_W_BRAKE] == 0.0
    zero = NmpcSolver(SolverSettings(horizon=n, offset_free=True)).params_for(prob)
    zero[K.P_OF_ON_UREF] = 0.0  # the extended vector with both terms off costs what the paper's does, bit for bit
    g0, g1 = np.empty_like(u), np.empty_like(u)
    assert K.cost_and_gradient(prob.own, prob.others, prob.accel, u, p, g0) == \
        K.cost_and_gradient(prob.own, prob.others, prob.accel, u, zero, g1)
    np.testing.assert_array_equal(g0, g1)


# --- the keys ---------------------------------------------------------------------------------------------------


def _doc(**controller: Any) -> dict[str, Any]:
    d = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    d["controller"].update(controller)
    return d


def test_the_keys_fill_the_settings_and_are_off_in_the_paper_scenario() -> None:
    assert not load_scenario(PAPER).controller.offset_free
    assert load_scenario(PAPER).controller.terminal_braking_weight == 0.0
    sc = parse_scenario(_doc(offset_free=True, terminal_braking_weight=1000.0), "x.yaml")
    assert sc.controller.offset_free and sc.controller.terminal_braking_weight == 1000.0
    cubs = load_scenario(CUBS_OF).controller
    assert cubs.offset_free and cubs.terminal_braking_weight == 3000.0 and cubs.a_t_min == -0.5
    assert cubs.command_delay == 0.3 and load_scenario(PAPER).controller.command_delay == 0.0


@pytest.mark.parametrize(("key", "value", "expected"), [
    ("offset_free", "yes", "key 'controller.offset_free' = 'yes': must be"),
    ("offset_free", 1, "key 'controller.offset_free' = 1: must be"),
    ("terminal_braking_weight", -1.0, "key 'controller.terminal_braking_weight' = -1.0: must be"),
    ("terminal_braking_weight", float("nan"), "key 'controller.terminal_braking_weight' = nan: must be"),
    ("terminal_braking_weight", "x", "key 'controller.terminal_braking_weight' = 'x': must be"),
    ("command_delay_s", -0.1, "key 'controller.command_delay_s' = -0.1: must be"),
    ("command_delay_s", 6.0, "key 'controller.command_delay_s' = 6.0: must be"),
    ("command_delay_s", 5.0, "key 'controller.command_delay_s' = 5.0: must be shorter than the horizon "
                             "(controller.horizon_steps x dt_s = 5 s)"),
])
def test_bad_keys_are_refused_in_one_line_naming_the_key(key: str, value: Any, expected: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_doc(**{key: value}), "x.yaml")
    msg = str(err.value)
    assert "\n" not in msg and expected in msg, msg


def test_solver_settings_refuse_a_bad_braking_weight() -> None:
    with pytest.raises(ValueError, match="terminal_braking_weight"):
        SolverSettings(terminal_braking_weight=math.inf)


# --- closed loop: the paper's missions ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_offset_free() -> dict[str, Any]:
    sc = load_scenario(PAPER)
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, offset_free=True))
    return {"scenario": sc, **{mode: run_scenario(sc, mode) for mode in ("nmpcf", "nmpcf-m", "auto")}}


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m", "auto"])
def test_point_mass_with_offset_free_ends_every_mission_in_its_slot(paper_offset_free: dict[str, Any], mode: str,
                                                                   margins) -> None:  # type: ignore[no-untyped-def]
    """paper.yaml with controller.offset_free, ideal sensors: issue 26's targets, terminal abs(rho - rho_d) <= 0.3 m
    and slot error <= 0.5 m in every mission (the paper's formulation: 0.00-1.57 m and 1.06-3.69 m). Measured
    (docs/offset_free.md): nmpcf and auto 0.00-0.02 m / 0.00-0.02 m; nmpcf-m 0.00-0.02 m / 0.00-0.39 m (mission I,
    which ends while the leader still manoeuvres); separation above 56 m."""
    sc = paper_offset_free["scenario"]
    s = paper_offset_free[mode]
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), 50.0)
    for m in ms:
        for f, e in m["followers"].items():
            margins.below(f"{f} terminal range error {m['name']}", e["terminal_range_error_m"], 0.3, e)
            margins.below(f"{f} terminal slot error {m['name']}", e["terminal_slot_error_m"], 0.5, e)


@pytest.fixture(scope="module")
def cub_flights() -> dict[str, Any]:
    sc = load_scenario(CUBS_OF)
    return {"scenario": sc, **{mode: run_scenario(sc, mode) for mode in ("nmpcf", "nmpcf-m")}}


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_cubs_with_offset_free_end_missions_ii_and_iii_in_their_slots(cub_flights: dict[str, Any], mode: str,
                                                                      margins) -> None:  # type: ignore[no-untyped-def]
    """paper_jsbsim_offset_free.yaml (J3Cubs, the Cub's envelope, the three keys): issue 26's Cub targets, 1 m of
    range and 1.5 m of slot, in missions II and III (paper_jsbsim without the keys: up to 2.05 m and 3.49 m; with
    them 0.00-0.25 m on the four CPU paths). Mission I, the join at the envelope, is held to 3 m and 6 m (about twice
    the largest value): its 45 deg slots need an a_T beyond the Cub's [-0.5, 0.7] m/s^2 half of the time until
    t = 35 s (docs/offset_free.md); measured on the four paths, nmpcf 0.53-0.76 m of range and 0.54-1.48 m of slot,
    nmpcf-m 0.15-1.38 m and 0.63-2.36 m (spread <= 0.13 m), against paper_jsbsim's 75 m (nmpcf) and 52 m (nmpcf-m)
    of F1's slot error."""
    sc = cub_flights["scenario"]
    s = cub_flights[mode]
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), sc.controller.collision_radius)
    for m in ms:
        for f, e in m["followers"].items():
            if m["name"] == "I":
                margins.below(f"{f} terminal range error I", e["terminal_range_error_m"], 3.0, e)
                margins.below(f"{f} terminal slot error I", e["terminal_slot_error_m"], 6.0, e)
                continue
            margins.below(f"{f} terminal range error {m['name']}", e["terminal_range_error_m"], 1.0, e)
            margins.below(f"{f} terminal slot error {m['name']}", e["terminal_slot_error_m"], 1.5, e)
