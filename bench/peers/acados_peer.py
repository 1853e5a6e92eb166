"""acados (SQP or SQP-RTI, HPIPM) solving one NMPCF instance: the data of a ``Problem`` in, inputs out.

``AcadosPeer.solve`` takes what ``NmpcSolver.solve`` takes (a ``Problem``, the kernel parameter vector
of ``params_for``, the per-vehicle radii and the warm start u0) and returns the inputs and statistics.
The initial guess is u0 projected onto the box, with the states rolled out by our kernels from the
problem's initial state (a consistent shooting trajectory), so that acados and our solver start from the
same point. Only the ``solve()`` call is timed; setting the parameters is not (about 150 ctypes calls,
an artefact of the Python wrapper: C code would write them in place).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nmpc_formation.core import kernels as K
from nmpc_formation.core.solver import Problem

from .acados_model import N_GLOBAL, AcadosConfig, make_solver, n_params

STATUS = {0: "converged", 1: "nan", 2: "max_iterations", 3: "min_step", 4: "qp_failure", 5: "ready"}


@dataclass
class PeerResult:
    """One peer solve: inputs (N, 2), SQP iterations, acados status, wall and CPU time of the solve call."""

    inputs: NDArray[np.float64]
    iterations: int
    status: str
    wall_s: float
    cpu_s: float
    acados_time_s: float
    """acados' own ``time_tot`` of the call (CPU, inside the C solver)."""
    qp_iterations: int
    lin_s: float
    """acados' ``time_lin``: evaluating and linearising the model and cost (an RTI's preparation phase)."""
    qp_s: float
    """acados' ``time_qp``: condensing and the HPIPM solve (an RTI's feedback phase, about)."""


def stage_parameters(problem: Problem, params: NDArray[np.float64], rc: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N+1, n_params(M)) per-stage parameters: accelerations at the stage, radii, globals (penalty off at 0)."""
    acc = np.asarray(problem.accel, dtype=np.float64)
    n, m = acc.shape[0], acc.shape[1]
    out = np.zeros((n + 1, n_params(m)))
    out[:n, :2 * m] = acc.reshape(n, 2 * m)
    out[n, :2 * m] = acc[-1].ravel()  # unused at the terminal stage (no dynamics)
    out[:, 2 * m:3 * m] = rc
    g = np.array([params[K.P_DT], params[K.P_VMIN], params[K.P_RHOMIN], params[K.P_R1], params[K.P_R2],
                  params[K.P_MU], params[K.P_V_LO], params[K.P_V_HI], params[K.P_MU_V], params[K.P_RHO_D],
                  params[K.P_THETA_D], params[K.P_W_RHO], params[K.P_W_THETA], 1.0])
    assert g.shape == (N_GLOBAL,)
    out[:, 3 * m:] = g
    out[0, -1] = 0.0  # x(0) is fixed: the kernels penalise states 1..N only
    return out


def shooting_guess(problem: Problem, u: NDArray[np.float64], params: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N+1, 2 + 6M) states of our kernels' rollout of u from the problem's initial state."""
    n = u.shape[0]
    oth = np.ascontiguousarray(problem.others, dtype=np.float64)
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, oth.shape[0], 6))
    K.rollout(np.ascontiguousarray(problem.own, dtype=np.float64), oth,
              np.ascontiguousarray(problem.accel, dtype=np.float64), np.ascontiguousarray(u), params, own_tr, oth_tr)
    return np.concatenate([own_tr, oth_tr.reshape(n + 1, -1)], axis=1)


class AcadosPeer:
    """acados solvers of one kind ('SQP' or 'SQP_RTI'), one compiled solver per number of others M."""

    def __init__(self, base: AcadosConfig) -> None:
        self.base = base
        self._solvers: dict[int, Any] = {}

    def solver_for(self, m: int) -> Any:
        """The compiled solver for M others (generated and built on first use, then cached on disk)."""
        if m not in self._solvers:
            self._solvers[m] = make_solver(replace(self.base, m=m))
        return self._solvers[m]

    def solve(self, problem: Problem, params: NDArray[np.float64], rc: NDArray[np.float64],
              u0: NDArray[np.float64]) -> PeerResult:
        """Solve from u0 (projected onto |u| <= u_max); the instance data as stage parameters."""
        m = int(np.asarray(problem.others).shape[0])
        n = self.base.n
        solver = self.solver_for(m)
        umax = float(params[K.P_UMAX])
        u_init = np.clip(np.asarray(u0, dtype=np.float64), -umax, umax)
        x_init = shooting_guess(problem, u_init, params)
        pv = stage_parameters(problem, params, rc)
        for k in range(n + 1):
            solver.set(k, "p", pv[k])
            solver.set(k, "x", x_init[k])
            if k < n:
                solver.set(k, "u", u_init[k])
        solver.set(0, "lbx", x_init[0])
        solver.set(0, "ubx", x_init[0])
        c0 = time.process_time()
        t0 = time.perf_counter()
        status = solver.solve()
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
        u = np.array([solver.get(k, "u") for k in range(n)])
        iters = int(solver.get_stats("sqp_iter")[0])
        qp_it = solver.get_stats("qp_iter")
        return PeerResult(inputs=u, iterations=iters, status=STATUS.get(int(status), str(status)), wall_s=wall,
                          cpu_s=cpu, acados_time_s=float(solver.get_stats("time_tot")[0]),
                          qp_iterations=int(np.sum(qp_it)), lin_s=float(solver.get_stats("time_lin")[0]),
                          qp_s=float(solver.get_stats("time_qp")[0]))
