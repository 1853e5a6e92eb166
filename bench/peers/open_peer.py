"""OpEn (opengen + Rust, PANOC) on one NMPCF instance: single shooting, like ours, over the input box.

The cost is the IPOPT reference's CasADi expression (``solver_bench.casadi_cost``: our kernels' rollout and
cost, the collision penalty of Eq. 18-20 and the speed envelope in it; one collision radius for all
vehicles), the constraint |u_i| <= u_max a ``Rectangle``: PANOC projects onto it, as our solver does.
opengen generates a Rust crate, cargo builds it (release) under ``.cache/peers/open/``; the solver runs
as opengen's TCP server on 127.0.0.1 and reports its own solve time, which is the time used (the
round trip through the socket and JSON is not counted, as an embedded build would link the crate).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nmpc_formation.core import kernels as K
from nmpc_formation.core.solver import Problem

from .acados_env import CACHE

OPEN_TOL = 1.0e-6
"""PANOC's tolerance on the fixed-point residual (infinity norm)."""
OPEN_MAX_ITER = 500


def open_available() -> str | None:
    """None if opengen and cargo are there, else why not."""
    import importlib.util

    if importlib.util.find_spec("opengen") is None:
        return "opengen (the bench extra) is not installed"
    if shutil.which("cargo") is None:
        return "cargo (the Rust toolchain opengen builds with) is not on PATH"
    return None


@dataclass
class OpenResult:
    """One OpEn solve: inputs (N, 2), PANOC iterations, exit status, solve time reported by the solver."""

    inputs: NDArray[np.float64]
    iterations: int
    status: str
    solve_s: float


def _name(n: int, m: int) -> str:
    return f"nmpcf_open_n{n}_m{m}"


def build(n: int, m: int, port: int) -> Path:
    """Generate and cargo-build the OpEn solver for horizon n and m others (skipped when already built)."""
    import casadi as ca
    import opengen as og

    from bench.solver_bench import casadi_cost

    name = _name(n, m)
    out = CACHE / "open"
    if (out / name / f"tcp_iface_{name}" / "target" / "release" / f"tcp_iface_{name}").exists():
        return out / name
    u = ca.SX.sym("u", 2 * n)
    p = ca.SX.sym("p", 2 + 6 * m + 2 * n * m + K.N_PARAMS)
    cost = casadi_cost(ca, u, p, n, m)
    umax = 2.0 * 9.81
    problem = og.builder.Problem(u, p, cost).with_constraints(og.constraints.Rectangle([-umax] * (2 * n),
                                                                                       [umax] * (2 * n)))
    meta = og.config.OptimizerMeta().with_optimizer_name(name)
    bconf = (og.config.BuildConfiguration().with_build_directory(str(out)).with_build_mode("release")
             .with_tcp_interface_config(og.config.TcpServerConfiguration(bind_port=port)))
    sconf = (og.config.SolverConfiguration().with_tolerance(OPEN_TOL).with_max_inner_iterations(OPEN_MAX_ITER)
             .with_lbfgs_memory(10))
    og.builder.OpEnOptimizerBuilder(problem, meta, bconf, sconf).build()
    return out / name


class OpenPeer:
    """OpEn TCP servers, one per number of others M, started on first use; ``close`` stops them."""

    def __init__(self, n: int, base_port: int = 8431) -> None:
        self.n = n
        self.base_port = base_port
        self._managers: dict[int, Any] = {}

    def manager(self, m: int) -> Any:
        """The running TCP manager for M others."""
        if m not in self._managers:
            import opengen as og

            path = build(self.n, m, self.base_port + m)
            mng = og.tcp.OptimizerTcpManager(str(path))
            mng.start()
            self._managers[m] = mng
        return self._managers[m]

    def solve(self, problem: Problem, params: NDArray[np.float64], u0: NDArray[np.float64]) -> OpenResult:
        """PANOC from u0 (projected onto the box) on the instance data."""
        from bench.solver_bench import pack_parameters

        m = int(np.asarray(problem.others).shape[0])
        umax = float(params[K.P_UMAX])
        x0 = np.clip(np.ravel(u0), -umax, umax)
        resp = self.manager(m).call(pack_parameters(problem, params).tolist(), initial_guess=x0.tolist())
        if not resp.is_ok():
            err = resp.get()
            return OpenResult(np.reshape(x0, (self.n, 2)), 0, f"error {err.code}: {err.message}", float("nan"))
        r = resp.get()
        return OpenResult(np.reshape(np.array(r.solution), (self.n, 2)), int(r.num_inner_iterations),
                          str(r.exit_status), 1e-3 * float(r.solve_time_ms))

    def close(self) -> None:
        """Stop every server started."""
        for mng in self._managers.values():
            mng.kill()
        self._managers.clear()
