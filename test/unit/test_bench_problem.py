"""The benchmark's CasADi formulation (bench/solver_bench.py) is the kernels' problem: same J, same gradient."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest

from support.paths import ROOT

ca = pytest.importorskip("casadi", reason="casadi is a benchmark extra: scripts/setup_env.sh --bench")

from nmpc_formation.core import kernels as K  # noqa: E402
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings  # noqa: E402

_BENCH = ROOT / "bench" / "solver_bench.py"


def _bench_module():
    spec = importlib.util.spec_from_file_location("solver_bench", _BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("solver_bench", mod)  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(mod)
    return mod


def _instances(n: int) -> list[tuple[Problem, np.ndarray]]:
    """Formation keeping (M = 2); inside R_c of a follower (M = 3, as with robust intents); V_F below v_min."""
    rng = np.random.default_rng(7)
    keep = Problem(own=np.array([31.0, 0.2]),
                   others=np.array([[72.0, 0.9, -0.4, 0.01, 30.5, 0.1], [99.0, 1.6, 0.3, -0.02, 29.0, 0.3]]),
                   accel=rng.normal(0.0, 2.0, (n, 2, 2)), rho_d=70.0, theta_d=np.radians(-45.0))
    close = Problem(own=np.array([30.0, 0.0]),
                    others=np.array([[140.0, 0.1, 1.0, 0.0, 30.0, 0.0], [24.0, -2.0, -3.0, 0.05, 32.0, 0.4],
                                     [24.0, -2.0, -3.0, 0.05, 32.0, 0.4]]),
                    accel=rng.normal(0.0, 2.0, (n, 3, 2)), rho_d=140.0, theta_d=0.0)
    slow = Problem(own=np.array([6.0, -0.3]),
                   others=np.array([[80.0, 2.5, 2.0, 0.03, 30.0, 3.0], [60.0, -1.0, 0.0, 0.0, 28.0, -0.5]]),
                   accel=np.zeros((n, 2, 2)), rho_d=70.0, theta_d=np.radians(45.0))
    u_keep = rng.uniform(-5.0, 5.0, (n, 2))
    u_close = rng.uniform(-19.0, 19.0, (n, 2))
    u_slow = np.column_stack([np.full(n, -8.0), rng.uniform(-10.0, 10.0, n)])
    return [(keep, u_keep), (close, u_close), (slow, u_slow)]


def test_casadi_cost_and_gradient_equal_the_kernels() -> None:
    sb = _bench_module()
    settings = SolverSettings()
    n = settings.horizon
    solver = NmpcSolver(settings)
    seen = {"collision": False, "v_min guard": False, "speed envelope": False}
    for problem, u in _instances(n):
        m = problem.others.shape[0]
        u_sym = ca.SX.sym("u", 2 * n)
        p_sym = ca.SX.sym("p", 2 + 6 * m + 2 * n * m + K.N_PARAMS)
        j_sym = sb.casadi_cost(ca, u_sym, p_sym, n, m)
        fun = ca.Function("J", [u_sym, p_sym], [j_sym, ca.gradient(j_sym, u_sym)])
        params = solver.params_for(problem)
        others = np.ascontiguousarray(problem.others)
        accel = np.ascontiguousarray(problem.accel)
        grad = np.empty((n, 2))
        j_kernel = K.cost_and_gradient(problem.own, others, accel, u, params, grad)  # what solve_kernel minimises
        j_ca, g_ca = fun(u.ravel(), sb.pack_parameters(problem, params))
        assert float(j_ca) == pytest.approx(j_kernel, rel=1e-9)
        np.testing.assert_allclose(np.array(g_ca).reshape(n, 2), grad, rtol=1e-6, atol=1e-9 * np.abs(grad).max())
        own_tr = np.empty((n + 1, 2))
        oth_tr = np.empty((n + 1, m, 6))
        K.rollout(problem.own, others, accel, u, params, own_tr, oth_tr)
        seen["collision"] |= bool(oth_tr[1:, :, 0].min() < settings.collision_radius)
        seen["v_min guard"] |= bool(own_tr[:, 0].min() < settings.v_min)
        seen["speed envelope"] |= bool(own_tr[1:, 0].min() < settings.speed_min)
    assert all(seen.values()), f"the instances must exercise every cost branch: {seen}"
