"""NMPCF solver behaviour: saturation (Eq. 21-22), penalty (Eq. 18-20), iteration rules, warm start."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings


def _far_problem(n: int = 30) -> Problem:
    """Leader 150 m ahead, heading 57 deg off: the unconstrained optimum asks for |u| ~ 4.3 m/s^2."""
    oth = np.array([[150.0, 0.0, 0.0, 0.0, 30.0, 1.0]])
    return Problem(np.array([30.0, 0.0]), oth, np.zeros((n, 1, 2)), rho_d=70.0, theta_d=np.pi / 2)


def _slow_problem(n: int = 30) -> Problem:
    """Close to the slot range but far off in bearing: the plain gradient needs tens of iterations."""
    oth = np.array([[80.0, 0.0, 0.0, 0.0, 30.0, 1.5]])
    return Problem(np.array([30.0, 0.0]), oth, np.zeros((n, 1, 2)), rho_d=70.0, theta_d=np.pi / 2)


def test_inputs_are_saturated_at_u_max_and_never_beyond() -> None:
    free = NmpcSolver(SolverSettings(horizon=30, max_iter=500)).solve(_far_problem())
    assert np.abs(free.inputs).max() > 4.0
    s = SolverSettings(horizon=30, u_max=1.0, max_iter=500)
    res = NmpcSolver(s).solve(_far_problem())
    assert np.abs(res.inputs).max() <= 1.0
    assert np.isclose(np.abs(res.inputs).max(), 1.0)  # the bound is active, not merely respected
    assert res.cost > free.cost
    # an out-of-bounds warm start is projected first (Eq. 21)
    res2 = NmpcSolver(s).solve(_far_problem(), u0=np.full((30, 2), 50.0))
    assert np.abs(res2.inputs).max() <= 1.0


def test_collision_penalty_is_mu_times_violation_squared_only_inside_rc() -> None:
    n = 4
    s = SolverSettings(horizon=n, collision_radius=30.0, mu=7.0)
    prob = Problem(np.array([30.0, 0.0]), np.zeros((2, 6)), np.zeros((n, 2, 2)), rho_d=70.0, theta_d=0.0)
    p = NmpcSolver(s).params_for(Problem(prob.own, np.array([[70.0, 0, 0, 0, 30, 0]] * 2), prob.accel, 70.0, 0.0))
    u = np.zeros((n, 2))
    tr = np.zeros((n + 1, 2, 6))
    tr[:, 0, 0] = 70.0  # leader on the slot: terminal cost 0
    tr[:, 1, 0] = [25.0, 40.0, 29.0, 30.0, 10.0]  # other follower: inside at i=2 (1 m) and i=4 (20 m)
    rc = np.full(2, 30.0)
    assert K.cost_of(u, tr, p, rc) == pytest.approx(7.0 * (1.0 ** 2 + 20.0 ** 2))  # i=0 excluded, 30.0 is not inside
    tr[:, 1, 0] = 31.0
    assert K.cost_of(u, tr, p, rc) == 0.0
    rc[1] = 33.0  # a track's own margin widens its radius only
    assert K.cost_of(u, tr, p, rc) == pytest.approx(7.0 * 4 * 2.0 ** 2)  # states 1..4


def test_the_radius_grows_with_closing_speed_only() -> None:
    """R_c + buffer + closing_margin * max(0, -rho_dot) + the track's margin, per vehicle."""
    s = SolverSettings(collision_radius=30.0, collision_buffer=5.0, closing_margin=0.3)
    oth = np.array([[100.0, 0.0, -20.0, 0.0, 30.0, 0.0],   # closing at 20 m/s: +6 m
                    [100.0, 1.0, 15.0, 0.0, 30.0, 0.0],    # opening: nothing
                    [100.0, 2.0, 0.0, 0.1, 30.0, 0.0]])    # crossing at constant range: nothing
    prob = Problem(np.array([30.0, 0.0]), oth, np.zeros((50, 3, 2)), rho_d=70.0, theta_d=0.0)
    np.testing.assert_allclose(prob.radii(s), [41.0, 35.0, 35.0])
    prob.margin = np.array([1.0, 2.0, 0.0])
    np.testing.assert_allclose(prob.radii(s), [42.0, 37.0, 35.0])
    np.testing.assert_allclose(prob.radii(SolverSettings(closing_margin=0.0)), [36.0, 37.0, 35.0])
    with pytest.raises(ValueError, match="closing_margin"):
        SolverSettings(closing_margin=-1.0)


def test_collision_penalty_keeps_prediction_outside_rc() -> None:
    """Another vehicle heading straight at the follower: with the penalty the plan keeps away."""
    n = 50
    oth = np.array([[70.0, 0.3, 0.0, 0.0, 30.0, 0.3],       # leader on slot, same velocity
                    [120.0, 0.0, -60.0, 0.0, 30.0, np.pi]])  # head-on at 60 m/s closing speed
    prob = Problem(np.array([30.0, 0.3]), oth, np.zeros((n, 2, 2)), rho_d=70.0, theta_d=0.0)
    free = NmpcSolver(SolverSettings(mu=0.0, max_iter=500)).solve(prob)
    safe = NmpcSolver(SolverSettings(mu=1e4, max_iter=500)).solve(prob)
    assert free.other_states[:, 1, 0].min() < 30.0
    assert safe.other_states[:, 1, 0].min() > free.other_states[:, 1, 0].min() + 10.0


@pytest.mark.parametrize("method", ["gradient", "bb", "lbfgs"])
def test_each_accepted_iteration_lowers_the_cost(method: str) -> None:
    prob = _slow_problem()
    costs = []
    for it in range(1, 8):
        res = NmpcSolver(SolverSettings(horizon=30, method=method, max_iter=it, tol=1e-15)).solve(prob)
        costs.append(res.cost)
    assert all(b < a for a, b in zip(costs, costs[1:]))


def test_both_methods_reach_the_same_optimum() -> None:
    prob = _slow_problem()
    bb = NmpcSolver(SolverSettings(horizon=30, method="bb", max_iter=2000, tol=1e-12)).solve(prob)
    gr = NmpcSolver(SolverSettings(horizon=30, method="gradient", max_iter=20000, tol=1e-12)).solve(prob)
    assert bb.cost == pytest.approx(gr.cost, rel=1e-4)
    assert bb.iterations < gr.iterations


def test_lbfgs_reaches_the_same_optimum_in_fewer_iterations() -> None:
    prob = _slow_problem()
    bb = NmpcSolver(SolverSettings(horizon=30, method="bb", max_iter=2000, tol=1e-12)).solve(prob)
    lb = NmpcSolver(SolverSettings(horizon=30, method="lbfgs", max_iter=2000, tol=1e-12)).solve(prob)
    assert lb.cost == pytest.approx(bb.cost, rel=1e-6)
    assert lb.iterations < bb.iterations
    assert lb.status == "converged"


def _capped_swap() -> tuple[Problem, np.ndarray]:
    """A solve recorded in the four-follower swap on 2x-noisy sensors (four_followers, auto@20, seed 32, code
    2ad874f), with the warm start of that step: four other vehicles, the slot 140 m behind the leader, the
    follower braking onto the speed envelope's lower end (a penalty term of the collision terms' form)."""
    d = np.load(Path(__file__).parent / "data" / "capped_swap_problem.npz")
    return Problem(d["own"], d["others"], d["accel"], rho_d=float(d["rho_d"]), theta_d=float(d["theta_d"]),
                   margin=d["margin"]), d["warm"]


def test_lbfgs_solves_the_collision_problem_that_caps_bb() -> None:
    """The ill-conditioned case L-BFGS was chosen for (stiff penalty terms active): 'bb' stops at its
    200-iteration cap 77 % above the minimum (and needs 645 iterations to get within 0.1 %); L-BFGS
    converges in about 50."""
    prob, warm = _capped_swap()
    bb = NmpcSolver(SolverSettings(method="bb")).solve(prob, u0=warm)
    bb_long = NmpcSolver(SolverSettings(method="bb", max_iter=5000)).solve(prob, u0=warm)
    lb = NmpcSolver(SolverSettings(method="lbfgs")).solve(prob, u0=warm)
    assert bb.status == "max_iterations"
    assert lb.status == "converged" and lb.iterations < 100
    assert lb.cost < 0.7 * bb.cost
    assert lb.cost <= bb_long.cost * (1 + 1e-3)
    assert np.abs(lb.inputs).max() <= SolverSettings().u_max
    assert lb.own_states[1:, 0].min() < SolverSettings().speed_min  # the envelope penalty is active


def test_warm_start_is_the_shifted_previous_solution() -> None:
    solver = NmpcSolver(SolverSettings(horizon=30))
    res = solver.solve(_far_problem())
    w = solver.warm_start()
    np.testing.assert_array_equal(w[:-1], res.inputs[1:])
    np.testing.assert_array_equal(w[-1], res.inputs[-1])
    solver.reset()
    assert not solver.warm_start().any()


def test_bad_shapes_and_settings_are_refused_with_a_sentence() -> None:
    with pytest.raises(ValueError, match="horizon"):
        SolverSettings(horizon=0)
    with pytest.raises(ValueError, match="method"):
        SolverSettings(method="newton")  # type: ignore[arg-type]
    prob = _far_problem(n=10)
    with pytest.raises(ValueError, match="accel shape"):
        NmpcSolver(SolverSettings(horizon=30)).solve(prob)
