"""The prediction model and its adjoint gradient: Eq. 8 against Cartesian truth, Eq. 25-28 against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.dynamics import other_motion_from_polar, relative_polar, rk4_step
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings


def _problem(rng: np.random.Generator, n: int = 20, m: int = 3, close: bool = False) -> tuple[Problem, np.ndarray]:
    own = np.array([30.0 + rng.normal(), rng.normal(0, 0.5)])
    oth = np.empty((m, 6))
    oth[:, 0] = rng.uniform(32, 45, m) if close else rng.uniform(60, 250, m)
    oth[:, 1] = rng.uniform(-np.pi, np.pi, m)
    oth[:, 2] = rng.normal(0, 5, m)
    oth[:, 3] = rng.normal(0, 0.05, m)
    oth[:, 4] = rng.uniform(20, 40, m)
    oth[:, 5] = rng.uniform(-np.pi, np.pi, m)
    acc = rng.normal(0, 3, (n, m, 2))
    u = rng.normal(0, 4, (n, 2))
    return Problem(own, oth, acc, rho_d=70.0, theta_d=0.4), u


@pytest.mark.parametrize("close", [False, True], ids=["free", "collision-and-speed-penalties-active"])
def test_adjoint_gradient_matches_finite_differences(close: bool) -> None:
    rng = np.random.default_rng(3)
    for trial in range(5):
        prob, u = _problem(rng, close=close)
        envelope = {"speed_min": 29.5, "speed_max": 31.0} if close else {}
        solver = NmpcSolver(SolverSettings(horizon=u.shape[0], collision_radius=60.0 if close else 30.0, **envelope))
        p = solver.params_for(prob)
        g = np.empty_like(u)
        K.cost_and_gradient(prob.own, prob.others, prob.accel, u, p, g)
        fd = np.empty_like(u)
        h = 1e-5
        scratch = np.empty_like(u)
        for i in range(u.shape[0]):
            for c in range(2):
                up = u.copy(); up[i, c] += h
                um = u.copy(); um[i, c] -= h
                fd[i, c] = (K.cost_and_gradient(prob.own, prob.others, prob.accel, up, p, scratch)
                            - K.cost_and_gradient(prob.own, prob.others, prob.accel, um, p, scratch)) / (2 * h)
        scale = np.abs(fd).max()
        assert scale > 1.0  # the test is about a non-trivial gradient
        np.testing.assert_allclose(g, fd, atol=1e-5 * scale, err_msg=f"trial {trial}")
    if close:  # the penalty really was active in these instances
        own_tr = np.empty((u.shape[0] + 1, 2)); oth_tr = np.empty((u.shape[0] + 1, 3, 6))
        K.rollout(prob.own, prob.others, prob.accel, u, p, own_tr, oth_tr)
        assert (oth_tr[1:, :, 0] < 60.0).any()
        assert K.speed_cost(own_tr, p) > 0.0


def test_relative_model_matches_cartesian_truth() -> None:
    """Eq. 8's right-hand side equals the time derivative of the polar state of two point masses."""
    follower = np.array([0.0, 0.0, 28.0, 0.3])
    other = np.array([150.0, 60.0, 32.0, -0.4])
    u = np.array([2.0, -5.0])
    a = np.array([1.5, 4.0])
    dt = 1e-4
    p0 = relative_polar(follower, other[None])[0]
    f1 = rk4_step(follower, u, dt)
    o1 = rk4_step(other, a, dt)
    p1 = relative_polar(f1, o1[None])[0]
    numeric = (p1 - p0) / dt
    vm, gm = other_motion_from_polar(follower[2], follower[3], p0[None])[0]
    oth = np.array([[*p0, vm, gm]])
    params = NmpcSolver(SolverSettings(dt=dt, horizon=1)).params_for(
        Problem(follower[2:], oth, a.reshape(1, 1, 2), 70.0, 0.0))
    own_tr = np.empty((2, 2)); oth_tr = np.empty((2, 1, 6))
    K.rollout(follower[2:].copy(), oth, a.reshape(1, 1, 2), u.reshape(1, 2), params, own_tr, oth_tr)
    model = (oth_tr[1, 0, :4] - oth_tr[0, 0, :4]) / dt
    np.testing.assert_allclose(model, numeric, rtol=2e-3, atol=1e-6)
    # the extra states: other's speed/heading and own speed/heading
    np.testing.assert_allclose(oth_tr[1, 0, 4:], [vm + dt * a[0], gm + dt * a[1] / vm])
    np.testing.assert_allclose(own_tr[1], [follower[2] + dt * u[0], follower[3] + dt * u[1] / follower[2]])


def test_eq7_recovers_the_other_vehicles_speed_and_heading() -> None:
    follower = np.array([10.0, -40.0, 27.0, 0.2])
    others = np.array([[120.0, 0.0, 30.0, 2.5], [-80.0, 90.0, 35.0, -1.0]])
    polar = relative_polar(follower, others)
    motion = other_motion_from_polar(follower[2], follower[3], polar)
    np.testing.assert_allclose(motion[:, 0], others[:, 2], rtol=1e-12)
    np.testing.assert_allclose(np.angle(np.exp(1j * (motion[:, 1] - others[:, 3]))), 0.0, atol=1e-12)


def _head_on() -> tuple[Problem, SolverSettings]:
    """A vehicle 100 m ahead, head-on at 30 m/s each, 0.02 rad off the line of sight: with u = 0 it is
    predicted to pass (nearly) through us 1.7 s ahead; the leader 70 m away, behind on the left."""
    own = np.array([30.0, 0.0])
    oth = np.array([[70.0, 0.75 * np.pi, 0.0, 0.0, 30.0, 0.0],
                    [100.0, 0.02, -60.0, 0.004, 30.0, np.pi]])
    return Problem(own, oth, np.zeros((50, 2, 2)), rho_d=70.0, theta_d=0.0), SolverSettings()


def test_a_vehicle_predicted_through_us_keeps_the_prediction_finite_and_physical() -> None:
    """Eq. 8's Euler step blew up to inf when rho went through 0: J = inf, the solve stopped after one
    iteration and the follower flew its stale plan (four_followers.yaml, NMPCF-M, R_c = 34 m: a 0.7 m pass)."""
    prob, settings = _head_on()
    solver = NmpcSolver(settings)
    p = solver.params_for(prob)
    n = settings.horizon
    own_tr, oth_tr = np.empty((n + 1, 2)), np.empty((n + 1, 2, 6))
    K.rollout(prob.own, prob.others, prob.accel, np.zeros((n, 2)), p, own_tr, oth_tr)
    assert np.isfinite(oth_tr).all()
    assert oth_tr[:, 1, 0].min() == pytest.approx(settings.rho_min)  # predicted through us: held at rho_min
    vb = np.abs(own_tr[:-1, 0, None]) + np.abs(oth_tr[:-1, :, 4])
    assert (np.abs(oth_tr[1:, :, 2]) <= vb + 1e-9).all()
    assert (np.abs(oth_tr[1:, :, 0] * oth_tr[1:, :, 3]) <= vb + 1e-9).all()
    res = solver.solve(prob, np.zeros((n, 2)))
    assert np.isfinite(res.cost) and res.iterations > 1
    assert res.other_states[:, 1, 0].min() > 0.8 * settings.collision_radius  # the solution steers clear


def test_adjoint_gradient_with_a_bounded_prediction_is_a_descent_direction() -> None:
    """Where the rollout holds a state at its bound the adjoint takes its derivative as 0: the gradient
    is then no longer exact, but a small step against it must still lower J."""
    prob, settings = _head_on()
    p = NmpcSolver(settings).params_for(prob)
    u = np.zeros((settings.horizon, 2))
    g = np.empty_like(u)
    j0 = K.cost_and_gradient(prob.own, prob.others, prob.accel, u, p, g)
    scratch = np.empty_like(u)
    step = 1e-3 / np.abs(g).max()
    assert K.cost_and_gradient(prob.own, prob.others, prob.accel, u - step * g, p, scratch) < j0


_CUB = {"a_t_min": -0.5, "a_t_max": 0.7, "a_n_max": 9.81}
"""An asymmetric envelope (the J3Cub's, config/scenarios/paper_jsbsim.yaml) [m/s^2]."""


def test_adjoint_gradient_matches_finite_differences_on_an_asymmetric_envelope() -> None:
    """The box of Eq. 21-22 per axis (issue 26) is in the parameter vector now: at inputs projected onto it, some
    components on each of its faces, the adjoint gradient of J is still exact (the box bounds u, not J)."""
    rng = np.random.default_rng(11)
    settings = SolverSettings(horizon=20, **_CUB)
    for trial in range(3):
        prob, u = _problem(rng)
        u *= 3.0  # about a third of a_N and most of a_T beyond the box
        p = NmpcSolver(settings).params_for(prob)
        K._project(u, p)
        assert (u[:, 0] == 0.7).any() and (u[:, 0] == -0.5).any() and (np.abs(u[:, 1]) == 9.81).any()
        g = np.empty_like(u)
        K.cost_and_gradient(prob.own, prob.others, prob.accel, u, p, g)
        fd = np.empty_like(u)
        h = 1e-5
        scratch = np.empty_like(u)
        for i in range(u.shape[0]):
            for c in range(2):
                up = u.copy(); up[i, c] += h
                um = u.copy(); um[i, c] -= h
                fd[i, c] = (K.cost_and_gradient(prob.own, prob.others, prob.accel, up, p, scratch)
                            - K.cost_and_gradient(prob.own, prob.others, prob.accel, um, p, scratch)) / (2 * h)
        np.testing.assert_allclose(g, fd, atol=1e-5 * np.abs(fd).max(), err_msg=f"trial {trial}")


@pytest.mark.parametrize("method", ["gradient", "bb", "lbfgs"])
def test_every_method_stops_at_the_minimum_over_the_asymmetric_box(method: str) -> None:
    """The solution is a minimum over the box, per axis: inside it, within the box, and where a component sits on a
    face the gradient pushes it out through that face (upper face: dJ/du <= 0; lower: >= 0); a component inside
    has a gradient small against the ones held at the faces."""
    rng = np.random.default_rng(5)
    settings = SolverSettings(horizon=20, method=method, max_iter=1000, tol=1e-12, **_CUB)
    prob, _ = _problem(rng)
    prob = Problem(prob.own, prob.others, prob.accel, rho_d=70.0, theta_d=0.4)
    prob.others[0, 0] = 160.0  # the leader 90 m further than its slot: a_T wants far more than +0.7
    res = NmpcSolver(settings).solve(prob, np.zeros((20, 2)))
    u = res.inputs
    assert (u[:, 0] >= -0.5).all() and (u[:, 0] <= 0.7).all() and (np.abs(u[:, 1]) <= 9.81).all()
    assert u[0, 0] == 0.7  # asked beyond a_t_max, it comes out at a_t_max
    g = np.empty_like(u)
    K.cost_and_gradient(prob.own, prob.others, prob.accel, u, res.params, g)
    lo = np.array([-0.5, -9.81]); hi = np.array([0.7, 9.81])
    at_hi, at_lo = u >= hi, u <= lo
    assert at_hi.any()
    assert (g[at_hi] <= 0.0).all() and (g[at_lo] >= 0.0).all()
    free = ~(at_hi | at_lo)
    held = np.abs(g[at_hi | at_lo]).max()
    assert np.abs(g[free]).max() < 0.05 * held, (np.abs(g[free]).max(), held)


def test_the_default_box_is_u_max_on_each_axis() -> None:
    """Without the envelope keys the box is +-u_max on both axes: the paper's Eq. 21-22, the same floats."""
    prob, _ = _problem(np.random.default_rng(0))
    p = NmpcSolver(SolverSettings(u_max=15.0)).params_for(prob)
    assert [p[K.P_UT_LO], p[K.P_UT_HI], p[K.P_UN_LO], p[K.P_UN_HI]] == [-15.0, 15.0, -15.0, 15.0]
    u = np.array([[20.0, -20.0], [-16.0, 16.0], [3.0, -4.0]])
    K._project(u, p)
    assert u.tolist() == [[15.0, -15.0], [-15.0, 15.0], [3.0, -4.0]]
    q = NmpcSolver(SolverSettings(**_CUB)).params_for(prob)
    v = np.array([[20.0, -20.0], [-16.0, 16.0], [0.3, -4.0]])
    K._project(v, q)
    assert v.tolist() == [[0.7, -9.81], [-0.5, 9.81], [0.3, -4.0]]
