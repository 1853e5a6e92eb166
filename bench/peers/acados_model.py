"""The NMPCF problem as an acados OCP: our kernels' Euler model and cost, stage-wise, for M other vehicles.

The same problem as ``kernels.rollout`` + ``kernels.total_cost`` (and as the IPOPT reference of
``solver_bench.casadi_cost``), written in acados' multiple-shooting form:

* state x = [V_F, gamma_F, (rho, lambda, rho_dot, lambda_dot, V_m, gamma_m) for each of M others] (2 + 6M),
  input u = [a_FT, a_FN];
* dynamics: ``disc_dyn_expr``, one explicit Euler step of Eq. 8 exactly as ``kernels.rollout`` takes it
  (the v_min / rho_min guards of the denominators and the physical bounds of ``kernels._bounded`` as
  ``fmax`` / ``fmin``);
* cost: ``NONLINEAR_LS`` with W = I, so 0.5 |y|^2 per stage: control cost 0.5 r (u1^2 + u2^2); the
  collision penalty of Eq. 18-20, mu * max(0, R_c,m - rho_m)^2, and the speed envelope mu_v (max(0, V_lo -
  V_F)^2 + max(0, V_F - V_hi)^2) as residuals sqrt(2 mu) max(0, .) at states 1..N (a flag parameter turns
  them off at stage 0, whose state is fixed); terminal cost 0.5 (w_rho e_rho^2 + w_theta e_theta^2) with the
  angle wrapped by ``floor`` as ``kernels.wrap_angle``. Gauss-Newton on these residuals is what an
  embedded NMPC would run; max(0, .) is C1 in the cost, as in the kernels;
* input saturation |u_i| <= u_max (our solver projects onto that box) as box constraints ``lbu``/``ubu``;
* per-stage parameters p: the others' accelerations at that stage (the leader's intent / estimates), the
  per-vehicle collision radius and the weights of ``NmpcSolver.params_for``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .acados_env import CACHE, setup_acados

# stage-parameter layout after the 2M accelerations and the M radii
G_DT, G_VMIN, G_RHOMIN, G_R1, G_R2, G_MU, G_VLO, G_VHI, G_MUV, G_RHOD, G_THD, G_WRHO, G_WTH, G_PEN = range(14)
N_GLOBAL = 14


def n_params(m: int) -> int:
    """Length of the stage parameter vector for M others: accelerations (2M), radii (M), globals."""
    return 3 * m + N_GLOBAL


@dataclass(frozen=True)
class AcadosConfig:
    """What is compiled into one acados solver."""

    m: int
    """Number of other vehicles predicted."""
    n: int = 50
    """Horizon N (``ocp.dims.N`` with this wheel)."""
    dt: float = 0.1
    u_max: float = 2.0 * 9.81
    nlp: str = "SQP"
    """'SQP' (to convergence, merit backtracking) or 'SQP_RTI' (one QP per call)."""
    max_iter: int = 200
    tol: float = 1.0e-3
    """SQP stationarity / equality / inequality / complementarity tolerance (absolute; J is 1e3-1e7 here, and
    1e-3 already ends within 3e-12 of IPOPT's cost on the sweep's 48 instances: ``acados_sweep``)."""
    qp_solver: str = "PARTIAL_CONDENSING_HPIPM"
    cond_n: int = 5
    """Horizon after partial condensing."""
    hessian: str = "GAUSS_NEWTON"
    globalization: str = "MERIT_BACKTRACKING"
    """SQP only: 'MERIT_BACKTRACKING' (a line search on a merit function) or 'FIXED_STEP' (full steps)."""
    hpipm_mode: str = "BALANCE"
    """HPIPM's preset: 'BALANCE', 'SPEED', 'SPEED_ABS' or 'ROBUST'."""

    def key(self) -> str:
        """A short name that changes with anything compiled in (the build cache key)."""
        h = hashlib.sha1(repr(self).encode() + _MODEL_VERSION.encode()).hexdigest()[:8]
        return f"nmpcf_m{self.m}_{self.nlp.lower()}_{h}"


_MODEL_VERSION = "2"
"""Bump when the model below changes, so that cached builds are redone."""


def _dynamics(ca: Any, x: Any, u: Any, p: Any, m: int) -> Any:
    """x(k+1): one Euler step of Eq. 8 as ``kernels.rollout`` (guards and ``_bounded``)."""
    g = 3 * m
    dt, vmin, rhomin = p[g + G_DT], p[g + G_VMIN], p[g + G_RHOMIN]
    vf, gf, u1, u2 = x[0], x[1], u[0], u[1]
    out = [vf + dt * u1, gf + dt * u2 / ca.fmax(vf, vmin)]
    for j in range(m):
        rho, lam, rd, ld, vm, gm = (x[2 + 6 * j + s] for s in range(6))
        at, an = p[2 * j], p[2 * j + 1]
        cga, sga = ca.cos(gm - lam), ca.sin(gm - lam)
        cgb, sgb = ca.cos(gf - lam), ca.sin(gf - lam)
        rr = ca.fmax(rho, rhomin)
        f3 = rho * ld * ld + at * cga - an * sga - u1 * cgb + u2 * sgb
        f4 = (-2.0 * rd * ld + at * sga + an * cga - u1 * sgb - u2 * cgb) / rr
        vb = ca.fabs(vf) + ca.fabs(vm)
        rho_n = ca.fmax(rho + dt * rd, rhomin)
        rd_n = ca.fmin(ca.fmax(rd + dt * f3, -vb), vb)
        lb = vb / rho_n
        ld_n = ca.fmin(ca.fmax(ld + dt * f4, -lb), lb)
        out += [rho_n, lam + dt * ld, rd_n, ld_n, vm + dt * at, gm + dt * an / ca.fmax(vm, vmin)]
    return ca.vertcat(*out)


def _penalties(ca: Any, x: Any, p: Any, m: int) -> list[Any]:
    """Residuals whose 0.5 * square is the collision penalty of each other and the speed envelope at x."""
    g = 3 * m
    s_mu = ca.sqrt(2.0 * p[g + G_MU])
    s_v = ca.sqrt(2.0 * p[g + G_MUV])
    res = [s_mu * ca.fmax(0.0, p[2 * m + j] - x[2 + 6 * j]) for j in range(m)]
    res += [s_v * ca.fmax(0.0, p[g + G_VLO] - x[0]), s_v * ca.fmax(0.0, x[0] - p[g + G_VHI])]
    return res


def build_ocp(cfg: AcadosConfig) -> Any:
    """The ``AcadosOcp`` of the NMPCF problem (not yet generated or compiled)."""
    setup_acados()
    import casadi as ca
    import numpy as np
    from acados.acados_template import AcadosModel, AcadosOcp

    m = cfg.m
    nx = 2 + 6 * m
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", n_params(m))
    g = 3 * m
    model = AcadosModel()
    model.name = f"nmpcf_m{m}_{cfg.nlp.lower()}"
    model.x, model.u, model.p = x, u, p
    model.disc_dyn_expr = _dynamics(ca, x, u, p, m)
    pen = p[g + G_PEN]
    stage = [ca.sqrt(p[g + G_R1]) * u[0], ca.sqrt(p[g + G_R2]) * u[1]] + [pen * r for r in _penalties(ca, x, p, m)]
    model.cost_y_expr = ca.vertcat(*stage)
    e_rho = p[g + G_RHOD] - x[2]
    a = p[g + G_THD] - (x[2 + 5] - x[2 + 1])
    e_th = a - 2.0 * math.pi * ca.floor((a + math.pi) / (2.0 * math.pi))
    terminal = _penalties(ca, x, p, m) + [ca.sqrt(p[g + G_WRHO]) * e_rho, ca.sqrt(p[g + G_WTH]) * e_th]
    model.cost_y_expr_e = ca.vertcat(*terminal)

    ocp = AcadosOcp()
    ocp.model = model
    ocp.dims.N = cfg.n
    ny, ny_e = len(stage), len(terminal)
    ocp.cost.cost_type = "NONLINEAR_LS"
    ocp.cost.cost_type_e = "NONLINEAR_LS"
    ocp.cost.W = np.eye(ny)
    ocp.cost.W_e = np.eye(ny_e)
    ocp.cost.yref = np.zeros(ny)
    ocp.cost.yref_e = np.zeros(ny_e)
    ocp.constraints.x0 = np.zeros(nx)
    ocp.constraints.idxbu = np.array([0, 1])
    ocp.constraints.lbu = np.full(2, -cfg.u_max)
    ocp.constraints.ubu = np.full(2, cfg.u_max)
    ocp.parameter_values = np.zeros(n_params(m))
    so = ocp.solver_options
    # acados scales each stage's cost by its time step; ours is a plain sum, and the Euler step dt is a
    # parameter of the discrete dynamics: time steps of 1 keep the costs equal
    so.tf = float(cfg.n)
    so.integrator_type = "DISCRETE"
    so.nlp_solver_type = cfg.nlp
    so.hessian_approx = cfg.hessian
    so.qp_solver = cfg.qp_solver
    so.qp_solver_cond_N = cfg.cond_n
    so.qp_solver_iter_max = 100
    so.nlp_solver_max_iter = cfg.max_iter if cfg.nlp == "SQP" else 1
    so.tol = cfg.tol
    so.print_level = 0
    so.hpipm_mode = cfg.hpipm_mode
    if cfg.nlp == "SQP":
        so.globalization = cfg.globalization
    build = CACHE / "acados" / cfg.key()
    ocp.code_export_directory = str(build / "c_generated_code")
    return ocp


def make_solver(cfg: AcadosConfig, verbose: bool = False) -> Any:
    """An ``AcadosOcpSolver`` for cfg, generated and compiled once under ``.cache/peers/acados/<key>``."""
    import os

    ocp = build_ocp(cfg)
    from acados.acados_template import AcadosOcpSolver

    build = Path(ocp.code_export_directory).parent
    build.mkdir(parents=True, exist_ok=True)
    json_file = str(build / "ocp.json")
    lib = Path(ocp.code_export_directory) / f"libacados_ocp_solver_{ocp.model.name}.so"
    fresh = not lib.exists()
    cwd = os.getcwd()
    os.chdir(build)  # acados_template writes a few files relative to the working directory
    try:
        return AcadosOcpSolver(ocp, json_file=json_file, build=fresh, generate=fresh, verbose=verbose)
    finally:
        os.chdir(cwd)
