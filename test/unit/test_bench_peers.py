"""acados SQP (bench/peers) solves the kernels' problem: IPOPT's cost within 1e-6, inside |u| <= u_max.

The acados test is skipped, with its reason, unless the bench extra is installed (``scripts/setup_env.sh
--bench``: casadi and the acados wheel); its first run generates and compiles the acados solver under
``.cache/peers/acados`` (about 10 s). That no module of ``src/`` imports a peer is checked always.
"""

from __future__ import annotations

import importlib.util
import re
import sys

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings
from support.paths import ROOT


def _missing(name: str) -> bool:
    """True if ``name`` cannot be imported here."""
    try:
        return importlib.util.find_spec(name) is None
    except (ImportError, ValueError):  # a module set to None in sys.modules: blocked
        return True


MISSING = _missing("casadi") or _missing("acados")
REASON = "acados and casadi are the bench extra: scripts/setup_env.sh --bench"

N = 20
GAP_TOL = 1e-6
"""Relative cost gap to IPOPT allowed: both converge to the same local minimum."""


def _instances() -> list[Problem]:
    """Formation keeping, and one with another vehicle inside R_c (collision penalty active) and the slot
    far off, so that the bound |u| <= u_max is reached."""
    rng = np.random.default_rng(3)
    keep = Problem(own=np.array([31.0, 0.2]),
                   others=np.array([[72.0, 0.9, -0.4, 0.01, 30.5, 0.1], [99.0, 1.6, 0.3, -0.02, 29.0, 0.3]]),
                   accel=rng.normal(0.0, 2.0, (N, 2, 2)), rho_d=70.0, theta_d=np.radians(-45.0))
    close = Problem(own=np.array([30.0, 0.0]),
                    others=np.array([[300.0, 0.1, 1.0, 0.0, 30.0, 0.0], [24.0, -2.0, -3.0, 0.05, 32.0, 0.4]]),
                    accel=rng.normal(0.0, 2.0, (N, 2, 2)), rho_d=70.0, theta_d=0.0)
    return [keep, close]


def test_no_runtime_module_imports_a_peer() -> None:
    pattern = re.compile(r"^\s*(import|from)\s+(acados|acados_template|opengen|casadi)\b", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "src").rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


@pytest.mark.skipif(MISSING, reason=REASON)
def test_acados_sqp_reaches_ipopt_cost_within_the_box() -> None:
    sys.path.insert(0, str(ROOT))  # bench/ is a top-level package of the checkout, not installed
    from bench.peers.acados_model import AcadosConfig
    from bench.peers.acados_peer import AcadosPeer
    from bench.solver_bench import Instance, IpoptReference, kernel_cost

    settings = SolverSettings(horizon=N)
    peer = AcadosPeer(AcadosConfig(m=2, n=N, dt=settings.dt, u_max=settings.u_max, nlp="SQP"))
    ipopt = IpoptReference(N, 2)
    saturated = 0
    for problem in _instances():
        params = NmpcSolver(settings).params_for(problem)
        inst = Instance("test", "F1", 0, 0.0, "I", problem, np.zeros((N, 2)), params, 0.0, 0.0)
        rc = np.full(2, params[K.P_RC])
        result = peer.solve(problem, params, rc, inst.u0)
        assert result.status == "converged"
        assert np.abs(result.inputs).max() <= settings.u_max * (1 + 1e-9)
        saturated += int(np.abs(result.inputs).max() >= settings.u_max * (1 - 1e-6))
        j_acados = kernel_cost(inst, np.clip(result.inputs, -settings.u_max, settings.u_max))
        j_own = float(peer.solver_for(2).get_cost())  # acados' model and cost are the kernels'
        assert abs(j_own - j_acados) <= 1e-8 * abs(j_acados), (j_own, j_acados)
        j_ipopt = kernel_cost(inst, ipopt.solve(inst)[4])
        assert (j_acados - j_ipopt) / abs(j_ipopt) <= GAP_TOL, (j_acados, j_ipopt)
    assert saturated >= 1  # the bound was active somewhere: the box constraint was exercised
