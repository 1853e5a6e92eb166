"""Solver benchmark: NMPCF instances captured from closed-loop paper runs, solved by ours and by CasADi + IPOPT.

Usage (from the repository root, after ``scripts/setup_env.sh --bench``)::

    .venv/bin/python -m bench.solver_bench [--instances 400] [--repeats 3] [--json out/solver_bench.json]

What it does (BENCHMARKS.md gives the method and the results):

1. Flies the paper scenario in process for each mode (``nmpcf``, ``nmpcf-m``) with ``NmpcSolver.solve``
   wrapped (no core file is changed) to record every follower's ``Problem``, the warm start ``u0``
   the controller used, and the kernel parameter vector.
2. Picks instances evenly in time in every (mode, follower, mission) stratum, plus steps where the
   collision penalty is active in the warm start or the solution, if any.
3. Solves each from the same warm start with our kernels, methods 'lbfgs' (the default), 'bb' and
   'gradient' (the kernel call only is timed, after a compile), and with IPOPT on the identical
   problem (an ``nlpsol`` built once with the instance data as parameters ``p``; the solve call only
   is timed).
4. Reports solve times, the cost gap (J_ours - J_ipopt) / |J_ipopt|, a tolerance / iteration-cap
   sweep of 'bb', and the whole-scenario wall time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nmpc_formation.core import kernels as K
from nmpc_formation.core.lbfgs import solve_lbfgs
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings

__all__ = ["Instance", "capture_instances", "select_instances", "pack_parameters", "casadi_cost",
           "IpoptReference", "solve_ours", "kernel_cost", "main"]

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENARIO = ROOT / "config" / "scenarios" / "paper.yaml"
MODES = ("nmpcf", "nmpcf-m")
IPOPT_TOL = 1.0e-10
"""IPOPT's ``tol`` (scaled NLP error); the acceptable-point heuristic is disabled."""
IPOPT_MAX_ITER = 3000
SWEEP = ((1.0e-7, 200), (1.0e-7, 1000), (1.0e-9, 200), (1.0e-9, 1000), (1.0e-11, 1000), (1.0e-11, 5000))
"""(tol, max_iter) settings of 'bb' tried in the sweep; the first is the core default."""


@dataclass
class Instance:
    """One captured NMPCF solve: where it came from, the problem, the warm start and the kernel parameters."""

    mode: str
    follower: str
    k: int
    t: float
    mission: str
    problem: Problem
    u0: NDArray[np.float64]
    """(N, 2) the warm start the controller used [m/s^2]."""
    params: NDArray[np.float64]
    """(N_PARAMS,) kernel parameter vector of ``NmpcSolver.params_for``."""
    min_rho_warm: float
    """Smallest predicted range to any other vehicle over states 1..N for u0 [m]."""
    min_rho_solution: float
    """The same for the controller's solution [m]."""


# --------------------------------------------------------------------------------------------- capture


def _min_rho(tr: NDArray[np.float64]) -> float:
    return float(tr[1:, :, 0].min())


def _rollout(inst_problem: Problem, u: NDArray[np.float64], params: NDArray[np.float64]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    n = u.shape[0]
    m = inst_problem.others.shape[0]
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, m, 6))
    K.rollout(np.ascontiguousarray(inst_problem.own, dtype=np.float64),
              np.ascontiguousarray(inst_problem.others, dtype=np.float64),
              np.ascontiguousarray(inst_problem.accel, dtype=np.float64),
              np.ascontiguousarray(u, dtype=np.float64), params, own_tr, oth_tr)
    return own_tr, oth_tr


def capture_instances(sc: Scenario, mode: str) -> list[Instance]:
    """Every follower solve of one closed-loop run of ``sc`` in ``mode``, in call order."""
    original = NmpcSolver.solve
    calls: list[tuple[Problem, NDArray[np.float64], NDArray[np.float64], float]] = []

    def spy(self: NmpcSolver, problem: Problem, u0: NDArray[np.float64] | None = None) -> Any:
        start = np.array(self.warm_start() if u0 is None else u0, dtype=np.float64)
        frozen = dataclasses.replace(problem, own=np.array(problem.own, dtype=np.float64),
                                     others=np.array(problem.others, dtype=np.float64),
                                     accel=np.array(problem.accel, dtype=np.float64))
        result = original(self, problem, u0)
        calls.append((frozen, start, self.params_for(frozen), _min_rho(result.other_states)))
        return result

    NmpcSolver.solve = spy  # type: ignore[method-assign]
    try:
        run_scenario(sc, mode)
    finally:
        NmpcSolver.solve = original  # type: ignore[method-assign]
    nf = len(sc.followers)
    if len(calls) != sc.steps * nf:
        msg = f"captured {len(calls)} solves, expected {sc.steps} steps x {nf} followers"
        raise RuntimeError(msg)
    out = []
    for c, (problem, u0, params, min_sol) in enumerate(calls):
        k, i = divmod(c, nf)
        t = k * sc.controller.dt
        _, oth_tr = _rollout(problem, np.clip(u0, -params[K.P_UMAX], params[K.P_UMAX]), params)
        out.append(Instance(mode=mode, follower=sc.followers[i].name, k=k, t=t, mission=sc.mission_at(t).name,
                            problem=problem, u0=u0, params=params, min_rho_warm=_min_rho(oth_tr),
                            min_rho_solution=min_sol))
    return out


def select_instances(pool: list[Instance], count: int, rc: float) -> list[Instance]:
    """About ``count`` instances: evenly spaced in time per (mode, follower, mission), plus penalty-active ones.

    Penalty-active instances (predicted range < R_c in the warm start or the solution) are all kept
    up to a tenth of ``count``; the rest is shared equally by the strata.
    """
    active = [x for x in pool if min(x.min_rho_warm, x.min_rho_solution) < rc]
    if len(active) > count // 10:
        pick = np.linspace(0, len(active) - 1, count // 10).round().astype(int)
        active = [active[j] for j in np.unique(pick)]
    strata: dict[tuple[str, str, str], list[Instance]] = {}
    for x in pool:
        strata.setdefault((x.mode, x.follower, x.mission), []).append(x)
    per = max(1, (count - len(active)) // len(strata))
    chosen = {id(x): x for x in active}
    for members in strata.values():
        for j in np.unique(np.linspace(0, len(members) - 1, per).round().astype(int)):
            chosen.setdefault(id(members[j]), members[j])
    return sorted(chosen.values(), key=lambda x: (x.mode, x.k, x.follower))


# --------------------------------------------------------------------------------------------- our solver


def solve_ours(inst: Instance, method: str, tol: float, max_iter: int
               ) -> tuple[float, int, int, float, NDArray[np.float64], float]:
    """Our kernel from the instance's warm start: (J, iterations, status, kernel wall s, u, process CPU s)."""
    p = inst.problem
    own = np.ascontiguousarray(p.own, dtype=np.float64)
    oth = np.ascontiguousarray(p.others, dtype=np.float64)
    acc = np.ascontiguousarray(p.accel, dtype=np.float64)
    n = inst.u0.shape[0]
    u = np.array(inst.u0, dtype=np.float64, order="C")
    own_tr = np.empty((n + 1, 2))
    oth_tr = np.empty((n + 1, oth.shape[0], 6))
    params = inst.params
    step0 = 1.0 / max(params[K.P_R1], params[K.P_R2], 1e-9)  # as NmpcSolver.solve
    code = K.METHOD_BB if method == "bb" else K.METHOD_GRADIENT
    rc = np.full(oth.shape[0], params[K.P_RC])  # the benchmark instances carry no track margins
    c0 = time.process_time()
    t0 = time.perf_counter()
    if method == "lbfgs":
        j, iters, status, _ = solve_lbfgs(own, oth, acc, u, params, rc, tol, max_iter, step0, own_tr, oth_tr)
    else:
        j, iters, status, _ = K.solve_kernel(own, oth, acc, u, params, rc, code, tol, max_iter, step0, own_tr, oth_tr)
    elapsed = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return float(j), int(iters), int(status), elapsed, u, cpu


def kernel_cost(inst: Instance, u: NDArray[np.float64]) -> float:
    """J the solver minimises (kernels.total_cost) for inputs u (N, 2), by our kernels, no projection."""
    u = np.ascontiguousarray(u, dtype=np.float64)
    own_tr, oth_tr = _rollout(inst.problem, u, inst.params)
    rc = np.full(oth_tr.shape[1], inst.params[K.P_RC])
    return float(K.total_cost(u, own_tr, oth_tr, inst.params, rc))


# --------------------------------------------------------------------------------------------- CasADi / IPOPT


def pack_parameters(problem: Problem, params: NDArray[np.float64]) -> NDArray[np.float64]:
    """The NLP parameter vector p = [own (2), others (M*6), accel (N*M*2), kernel params (N_PARAMS)]."""
    return np.concatenate([np.ravel(problem.own), np.ravel(problem.others), np.ravel(problem.accel),
                           np.ravel(params)]).astype(np.float64)


def casadi_cost(ca: Any, u: Any, p: Any, n: int, m: int) -> Any:
    """J(u; p) as a CasADi expression: the same Euler rollout (Eq. 8, 12) and cost as ``kernels.total_cost``.

    ``u`` is the (2N,) decision vector, row-major (u[i, c] = u[2 i + c]); ``p`` as ``pack_parameters``.
    Cost: Eq. 19 (control, collision penalty mu * fmax(0, R_c - rho)^2 at states 1..N for every other
    vehicle, terminal cost) plus the speed envelope mu_v * (fmax(0, V_lo - V_F)^2 + fmax(0, V_F - V_hi)^2)
    at states 1..N. ``fmax(0, s)^2`` is C1, like the kernels' ``if s > 0``. The v_min / rho_min guards are
    kept (``fmax``); the terminal angle error is wrapped with ``floor`` exactly as ``kernels.wrap_angle``.
    """
    off_oth = 2
    off_acc = off_oth + 6 * m
    off_par = off_acc + 2 * n * m

    def par(idx: int) -> Any:
        return p[off_par + idx]

    dt, vmin, rhomin = par(K.P_DT), par(K.P_VMIN), par(K.P_RHOMIN)
    mu, rc = par(K.P_MU), par(K.P_RC)
    v_lo, v_hi, mu_v = par(K.P_V_LO), par(K.P_V_HI), par(K.P_MU_V)
    vf, gf = p[0], p[1]
    oth = [[p[off_oth + 6 * j + s] for s in range(6)] for j in range(m)]
    j_cost = 0
    for i in range(n):
        u1 = u[2 * i]
        u2 = u[2 * i + 1]
        j_cost += 0.5 * (par(K.P_R1) * u1 * u1 + par(K.P_R2) * u2 * u2)
        nxt = []
        for jm in range(m):
            rho, lam, rd, ld, vm, gm = oth[jm]
            at = p[off_acc + 2 * (i * m + jm)]
            an = p[off_acc + 2 * (i * m + jm) + 1]
            ca_, sa = ca.cos(gm - lam), ca.sin(gm - lam)
            cb, sb = ca.cos(gf - lam), ca.sin(gf - lam)
            rr = ca.fmax(rho, rhomin)
            f3 = rho * ld * ld + at * ca_ - an * sa - u1 * cb + u2 * sb
            f4 = (-2.0 * rd * ld + at * sa + an * ca_ - u1 * sb - u2 * cb) / rr
            nxt.append([rho + dt * rd, lam + dt * ld, rd + dt * f3, ld + dt * f4, vm + dt * at,
                        gm + dt * an / ca.fmax(vm, vmin)])
        vf, gf = vf + dt * u1, gf + dt * u2 / ca.fmax(vf, vmin)
        oth = nxt
        lo, hi = ca.fmax(0.0, v_lo - vf), ca.fmax(0.0, vf - v_hi)
        j_cost += mu_v * (lo * lo + hi * hi)
        for jm in range(m):
            s = ca.fmax(0.0, rc - oth[jm][0])
            j_cost += mu * s * s
    e_rho = par(K.P_RHO_D) - oth[0][0]
    a = par(K.P_THETA_D) - (oth[0][5] - oth[0][1])
    e_th = a - 2.0 * math.pi * ca.floor((a + math.pi) / (2.0 * math.pi))
    j_cost += 0.5 * (par(K.P_W_RHO) * e_rho * e_rho + par(K.P_W_THETA) * e_th * e_th)
    return j_cost


class IpoptReference:
    """IPOPT (via CasADi ``nlpsol``) on the identical problem, built once for horizon N and M others."""

    def __init__(self, n: int, m: int, tol: float = IPOPT_TOL, max_iter: int = IPOPT_MAX_ITER) -> None:
        import casadi as ca

        self.n, self.m = n, m
        u = ca.SX.sym("u", 2 * n)
        p = ca.SX.sym("p", 2 + 6 * m + 2 * n * m + K.N_PARAMS)
        j_cost = casadi_cost(ca, u, p, n, m)
        self.cost = ca.Function("J", [u, p], [j_cost])
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": tol,
                "ipopt.max_iter": max_iter, "ipopt.acceptable_iter": 0}
        self.solver = ca.nlpsol("ipopt_ref", "ipopt", {"x": u, "p": p, "f": j_cost}, opts)

    def cost_of(self, inst: Instance, u: NDArray[np.float64]) -> float:
        """J(u) by the CasADi expression."""
        return float(self.cost(np.ravel(u), pack_parameters(inst.problem, inst.params)))

    def solve(self, inst: Instance) -> tuple[float, int, str, float, NDArray[np.float64], float]:
        """(J, iterations, return status, wall s of the solver call, u, process CPU s) from the warm start."""
        umax = float(inst.params[K.P_UMAX])
        x0 = np.clip(np.ravel(inst.u0), -umax, umax)
        pv = pack_parameters(inst.problem, inst.params)
        c0 = time.process_time()
        t0 = time.perf_counter()
        sol = self.solver(x0=x0, p=pv, lbx=-umax, ubx=umax)
        elapsed = time.perf_counter() - t0
        cpu = time.process_time() - c0
        st = self.solver.stats()
        u = np.array(sol["x"]).reshape(self.n, 2)
        return float(sol["f"]), int(st.get("iter_count", -1)), str(st.get("return_status", "?")), elapsed, u, cpu


# --------------------------------------------------------------------------------------------- report


def _sh(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "?"


def machine_info() -> dict[str, str]:
    """What the numbers were measured on."""
    import numba

    model = next((line.split(":", 1)[1].strip() for line in _sh(["lscpu"]).splitlines()
                  if line.startswith("Model name")), "?")
    try:
        import casadi
        casadi_version = casadi.__version__
    except ImportError:
        casadi_version = "not installed"
    env = {k: v for k, v in os.environ.items() if k.startswith(("OPENBLAS", "OMP_", "MKL_", "NUMBA_"))}
    return {"nproc": _sh(["nproc"]), "cpu": model, "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__, "casadi": casadi_version,
            "env": json.dumps(env, sort_keys=True) if env else "(none of OPENBLAS_*, OMP_*, MKL_*, NUMBA_* set)",
            "uptime": _sh(["uptime"])}


def _pct(x: NDArray[np.float64], q: float) -> float:
    return float(np.percentile(x, q)) if len(x) else float("nan")


def _gap_row(label: str, g: NDArray[np.float64]) -> str:
    within = float(np.mean(g <= 0.01))
    return (f"| {label} | {np.median(g):+.2e} | {_pct(g, 99):+.2e} | {g.max():+.2e} | {g.min():+.2e} "
            f"| {100 * within:.2f} % |")


def _status_counts(codes: list[Any]) -> str:
    vals, counts = np.unique(np.array([str(c) for c in codes]), return_counts=True)
    return ", ".join(f"{v}: {c}" for v, c in zip(vals, counts))


def _guards(inst: Instance, u: NDArray[np.float64], s: SolverSettings) -> tuple[bool, bool, bool, bool]:
    """Along the rollout of u: v_min guard active (own speed, another's speed), rho_min guard, speed envelope."""
    own_tr, oth_tr = _rollout(inst.problem, np.clip(u, -s.u_max, s.u_max), inst.params)
    v = own_tr[1:, 0]
    return (bool(own_tr[:-1, 0].min() <= s.v_min), bool(oth_tr[:-1, :, 4].min() <= s.v_min),
            bool(oth_tr[:-1, :, 0].min() <= s.rho_min), bool(v.min() < s.speed_min or v.max() > s.speed_max))


def run_with_cap_fallback(sc: Scenario, mode: str) -> Any:
    """run_scenario with a bench-only wrapper of NmpcSolver.solve: a solve that hits max_iter is redone from u = 0.

    The lower-J solution of the two is applied and becomes the next warm start. No core file changes.
    """
    original = NmpcSolver.solve

    def solve(self: NmpcSolver, problem: Problem, u0: NDArray[np.float64] | None = None) -> Any:
        start = np.array(self.warm_start() if u0 is None else u0, dtype=np.float64)
        first = original(self, problem, start)
        if first.status != "max_iterations":
            return first
        second = original(self, problem, np.zeros_like(start))
        second.solve_time_s += first.solve_time_s
        if second.cost < first.cost:
            return second
        self._warm = first.inputs.copy()
        return first

    NmpcSolver.solve = solve  # type: ignore[method-assign]
    try:
        return run_scenario(sc, mode)
    finally:
        NmpcSolver.solve = original  # type: ignore[method-assign]


def _min_separation(series: Any) -> float:
    xy = series.states[:, :, :2]
    v = xy.shape[1]
    return float(min(np.hypot(*(xy[:, a] - xy[:, b]).T).min() for a in range(v) for b in range(a + 1, v)))


def _best_of(repeats: int, inst: Instance, tol: float, max_iter: int
             ) -> tuple[float, int, int, float, NDArray[np.float64], float]:
    """solve_ours with 'bb', the fastest of ``repeats`` calls as its time."""
    outs = [solve_ours(inst, "bb", tol, max_iter) for _ in range(repeats)]
    return outs[-1][:3] + (min(o[3] for o in outs), outs[-1][4], min(o[5] for o in outs))


def _git_head() -> str:
    head = _sh(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"])
    dirty = _sh(["git", "-C", str(ROOT), "status", "--porcelain", "--", "src"])
    return head + (" (src/ has uncommitted changes)" if dirty else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=int, default=600, help="about how many NMPC instances to solve (default 600)")
    ap.add_argument("--all", action="store_true", help="solve every captured instance (6000 for the paper; minutes)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="solves per instance and solver; the fastest is its time (default 3)")
    ap.add_argument("--scenario-runs", type=int, default=5, help="whole-scenario runs per mode (default 5)")
    ap.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario YAML (default: paper)")
    ap.add_argument("--no-sweep", action="store_true", help="skip the 'bb' settings sweep")
    ap.add_argument("--json", default=str(ROOT / "out" / "solver_bench.json"), help="where to write raw results")
    args = ap.parse_args(argv)
    if args.instances < 12 or args.repeats < 1 or args.scenario_runs < 0:
        ap.error("--instances must be >= 12, --repeats >= 1, --scenario-runs >= 0")
    wall0 = time.perf_counter()
    info = machine_info()
    info["commit"] = _git_head()
    sc = load_scenario(args.scenario)
    s: SolverSettings = sc.controller
    print(f"solver_bench: scenario {sc.name}, N={s.horizon}, method default {s.method}, tol {s.tol:g}, "
          f"max_iter {s.max_iter}; load: {info['uptime']}", flush=True)

    from nmpc_formation.core.warmup import warm_up
    warm_up()  # compile (or load) every kernel before anything is timed

    t0 = time.perf_counter()
    pool: list[Instance] = []
    for mode in MODES:
        pool += capture_instances(sc, mode)
    insts = pool if args.all else select_instances(pool, args.instances, s.collision_radius)
    n_active = sum(min(x.min_rho_warm, x.min_rho_solution) < s.collision_radius for x in pool)
    n_active_sel = sum(min(x.min_rho_warm, x.min_rho_solution) < s.collision_radius for x in insts)
    min_rho_pool = min(min(x.min_rho_warm, x.min_rho_solution) for x in pool)
    print(f"captured {len(pool)} solves in {time.perf_counter() - t0:.1f} s; {n_active} with the collision "
          f"penalty active (smallest predicted range {min_rho_pool:.2f} m); selected {len(insts)}", flush=True)

    refs: dict[int, IpoptReference] = {}  # one NLP per number of predicted other vehicles M, built once
    for x in insts:
        m = x.problem.others.shape[0]
        if m not in refs:
            t0 = time.perf_counter()
            refs[m] = IpoptReference(s.horizon, m)
            print(f"IPOPT NLP for M = {m} built once in {time.perf_counter() - t0:.2f} s (SX, exact Hessian)",
                  flush=True)
            refs[m].solve(x)  # first-call overheads out of the timings
    m_counts = np.unique([x.problem.others.shape[0] for x in insts], return_counts=True)

    keys = ("lbfgs", "bb", "gradient", "ipopt")
    fields = ("J", "t", "cpu", "it", "st", "v_guard", "vm_guard", "rho_guard", "env")
    rec: dict[str, dict[str, list[Any]]] = {k: {f: [] for f in fields} for k in keys + ("warm",)}
    check_err = 0.0
    t0 = time.perf_counter()
    for idx, inst in enumerate(insts):
        best = dict.fromkeys(keys, math.inf)
        best_cpu = dict.fromkeys(keys, math.inf)
        for _ in range(args.repeats):  # interleaved, so that a busy moment hits every solver alike
            outs = {"lbfgs": solve_ours(inst, "lbfgs", s.tol, s.max_iter),
                    "bb": solve_ours(inst, "bb", s.tol, s.max_iter),
                    "gradient": solve_ours(inst, "gradient", s.tol, s.max_iter),
                    "ipopt": refs[inst.problem.others.shape[0]].solve(inst)}
            for key in keys:
                best[key] = min(best[key], outs[key][3])
                best_cpu[key] = min(best_cpu[key], outs[key][5])
        for key in keys:
            j, it, st, _, u, _ = outs[key]
            for f, v in (("J", j), ("t", best[key]), ("cpu", best_cpu[key]), ("it", it), ("st", st)):
                rec[key][f].append(v)
            for f, v in zip(("v_guard", "vm_guard", "rho_guard", "env"), _guards(inst, u, s)):
                rec[key][f].append(v)
        for f, v in zip(("v_guard", "vm_guard", "rho_guard", "env"), _guards(inst, inst.u0, s)):
            rec["warm"][f].append(v)
        j_k = kernel_cost(inst, outs["ipopt"][4])  # the two formulations agree at IPOPT's solution
        check_err = max(check_err, abs(j_k - outs["ipopt"][0]) / max(abs(outs["ipopt"][0]), 1e-12))
        if (idx + 1) % 100 == 0:
            print(f"  solved {idx + 1}/{len(insts)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    solve_s = time.perf_counter() - t0

    arr = {k: {f: np.array(rec[k][f]) for f in ("J", "t", "cpu", "it")} for k in keys}
    j_ip = arr["ipopt"]["J"]
    gaps = {k: (arr[k]["J"] - j_ip) / np.abs(j_ip) for k in ("lbfgs", "bb", "gradient")}

    sweep_rows = []
    if not args.no_sweep:
        zero = [_best_of(args.repeats, dataclasses.replace(x, u0=np.zeros_like(x.u0)), s.tol, s.max_iter)
                for x in insts]
        variants: list[tuple[str, list[tuple[float, float, bool]]]] = []
        for tol, cap in SWEEP:
            res = [_best_of(args.repeats, x, tol, cap) for x in insts]
            variants.append((f"tol {tol:g}, max_iter {cap}", [(r[0], r[3], r[2] == K.STATUS_MAX_ITER) for r in res]))
        base = variants[0][1]
        variants.append((f"tol {s.tol:g}, max_iter {s.max_iter}; if it hits the cap, re-solve from u = 0, "
                         "keep the lower J",
                         [(min(b[0], z[0]), b[1] + z[3], b[2]) if b[2] else b for b, z in zip(base, zero)]))
        variants.append((f"tol {s.tol:g}, max_iter {s.max_iter}; always also from u = 0, keep the lower J",
                         [(min(b[0], z[0]), b[1] + z[3], b[2]) for b, z in zip(base, zero)]))
        variants.append((f"tol {s.tol:g}, max_iter {s.max_iter}; from u = 0 only (no warm start)",
                         [(z[0], z[3], z[2] == K.STATUS_MAX_ITER) for z in zero]))
        for label, res in variants:
            tt = np.array([r[1] for r in res])
            g = (np.array([r[0] for r in res]) - j_ip) / np.abs(j_ip)
            sweep_rows.append({"variant": label, "t_med": float(np.median(tt)), "t_p99": _pct(tt, 99),
                               "t_max": float(tt.max()), "gap_med": float(np.median(g)), "gap_p99": _pct(g, 99),
                               "gap_max": float(g.max()), "within": float(np.mean(g <= 0.01)),
                               "capped": int(sum(r[2] for r in res))})

    scen: dict[str, list[float]] = {}
    scen_cpu: dict[str, list[float]] = {}
    for mode in MODES if args.scenario_runs else ():
        walls, cpus = [], []
        for _ in range(args.scenario_runs):
            c0 = time.process_time()
            w0 = time.perf_counter()
            run_scenario(sc, mode)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
        scen[mode] = walls
        scen_cpu[mode] = cpus
    fallback_rows = []
    if not args.no_sweep:
        for mode in MODES:
            base, fb = run_scenario(sc, mode), run_with_cap_fallback(sc, mode)
            capped = base.iterations >= s.max_iter
            fallback_rows.append({
                "mode": mode, "capped_base": int(capped.sum()),
                "capped_fallback": int((fb.iterations >= s.max_iter).sum()),
                "steps": [(float(base.t[k]), base.names[1 + f], float(base.cost[k, f]), float(fb.cost[k, f]))
                          for k, f in zip(*np.nonzero(capped))],
                "min_sep": (_min_separation(base), _min_separation(fb)),
                "solve_ms": (1e3 * float(base.solve_time[capped].sum()), 1e3 * float(fb.solve_time[capped].sum()))})
    info["uptime_end"] = _sh(["uptime"])

    # ----- summary (markdown)
    lines = ["", "## Machine", ""]
    lines += [f"- {k}: {v}" for k, v in info.items()]
    lines += ["", f"## Instances: {len(insts)} of {len(pool)} captured solves", ""]
    by: dict[tuple[str, str], int] = {}
    for x in insts:
        by[(x.mode, x.mission)] = by.get((x.mode, x.mission), 0) + 1
    lines.append("- per (mode, mission): " + ", ".join(f"{a} {b}: {c}" for (a, b), c in sorted(by.items())))
    lines.append(f"- collision penalty active (predicted range < R_c = {s.collision_radius:g} m in the warm start "
                 f"or the controller's solution): {n_active} in the pool, {n_active_sel} selected; smallest "
                 f"predicted range {min_rho_pool:.2f} m")
    lines.append("- prediction guards active along the rollout (instances with V_F <= v_min / another's V <= v_min "
                 "/ rho <= rho_min): " + "; ".join(f"{k} {sum(rec[k]['v_guard'])} / {sum(rec[k]['vm_guard'])} / "
                                                    f"{sum(rec[k]['rho_guard'])}" for k in ("warm",) + keys))
    lines.append("- predicted other vehicles M (leader, followers, robust-intent copies): " + ", ".join(
        f"M = {a}: {b}" for a, b in zip(*m_counts)))
    lines.append(f"- speed envelope [{s.speed_min:g}, {s.speed_max:g}] m/s penalty active (instances): " + "; ".join(
        f"{k} {sum(rec[k]['env'])}" for k in ("warm",) + keys))
    lines.append(f"- CasADi J vs kernel J at IPOPT's solutions: max relative difference {check_err:.1e}")
    lines += ["", f"## Solve time per instance [ms] (fastest of {args.repeats}; ours: kernel call; IPOPT: nlpsol call)",
              "", "| solver | median | p99 | max | mean | CPU median | CPU p99 | mean iterations |",
              "|---|---|---|---|---|---|---|---|"]
    for key, label in (("lbfgs", f"ours 'lbfgs' (tol {s.tol:g}, max_iter {s.max_iter})"),
                       ("bb", f"ours 'bb' (tol {s.tol:g}, max_iter {s.max_iter})"),
                       ("gradient", f"ours 'gradient' (tol {s.tol:g}, max_iter {s.max_iter})"),
                       ("ipopt", f"IPOPT (tol {IPOPT_TOL:g})")):
        t, c = arr[key]["t"], arr[key]["cpu"]
        lines.append(f"| {label} | {1e3 * np.median(t):.3f} | {1e3 * _pct(t, 99):.3f} | {1e3 * t.max():.3f} "
                     f"| {1e3 * t.mean():.3f} | {1e3 * np.median(c):.3f} | {1e3 * _pct(c, 99):.3f} "
                     f"| {arr[key]['it'].mean():.1f} |")
    med = {k: float(np.median(arr[k]["t"])) for k in keys}
    p99 = {k: _pct(arr[k]["t"], 99) for k in keys}
    lines += ["", f"- ratio of medians IPOPT / lbfgs: {med['ipopt'] / med['lbfgs']:.0f}; bb / lbfgs: "
              f"{med['bb'] / med['lbfgs']:.2f}; CPU IPOPT / lbfgs: "
              f"{float(np.median(arr['ipopt']['cpu'])) / float(np.median(arr['lbfgs']['cpu'])):.0f}",
              f"- ratio of medians IPOPT / bb: {med['ipopt'] / med['bb']:.0f}; IPOPT / gradient: "
              f"{med['ipopt'] / med['gradient']:.0f}; gradient / bb: {med['gradient'] / med['bb']:.2f} "
              f"(p99: {p99['ipopt'] / p99['bb']:.0f}, {p99['ipopt'] / p99['gradient']:.0f}, "
              f"{p99['gradient'] / p99['bb']:.2f})"]
    cmed = {k: float(np.median(arr[k]["cpu"])) for k in keys}
    lines.append(f"- ratio of CPU-time medians IPOPT / bb: {cmed['ipopt'] / cmed['bb']:.0f}; IPOPT / gradient: "
                 f"{cmed['ipopt'] / cmed['gradient']:.0f}; gradient / bb: {cmed['gradient'] / cmed['bb']:.2f}")
    names = {K.STATUS_CONVERGED: "converged", K.STATUS_MAX_ITER: "max_iter", K.STATUS_STEP_TOO_SMALL: "step_too_small"}
    for k in keys:
        codes = [names.get(c, c) if k != "ipopt" else c for c in rec[k]["st"]]
        lines.append(f"- {k}: iterations median {np.median(arr[k]['it']):.0f}, max {arr[k]['it'].max()}; "
                     f"status {_status_counts(codes)}")
    lines += ["", "## Cost gap (J_ours - J_ipopt) / |J_ipopt| (positive: ours worse)", "",
              "| solver | median | p99 | max | min | within 1 % |", "|---|---|---|---|---|---|"]
    lines.append(_gap_row("ours 'lbfgs'", gaps["lbfgs"]))
    lines.append(_gap_row("ours 'bb'", gaps["bb"]))
    lines.append(_gap_row("ours 'gradient'", gaps["gradient"]))
    for key in ("lbfgs", "bb", "gradient"):
        bad = np.where(gaps[key] > 0.01)[0]
        lines.append(f"- {key} beyond 1 %: {len(bad)}" + (": " if len(bad) else "") + "; ".join(
            f"{insts[w].mode} {insts[w].follower} t={insts[w].t:.1f} s ({insts[w].mission}) gap {gaps[key][w]:+.2f}, "
            f"{arr[key]['it'][w]} it, J {arr[key]['J'][w]:.4g} vs {j_ip[w]:.4g}, own-speed guard "
            f"{'on' if rec[key]['v_guard'][w] else 'off'} (IPOPT {'on' if rec['ipopt']['v_guard'][w] else 'off'})"
            for w in bad[:8]))
    if sweep_rows:
        lines += ["", f"## 'bb' settings sweep (fastest of {args.repeats}; gap against the same IPOPT solutions)", "",
                  "| variant | t median [ms] | t p99 [ms] | t max [ms] | gap median | gap p99 | gap max | within 1 % "
                  "| warm solve hit cap |", "|---|---|---|---|---|---|---|---|---|"]
        for r in sweep_rows:
            lines.append(f"| {r['variant']} | {1e3 * r['t_med']:.3f} | {1e3 * r['t_p99']:.3f} | {1e3 * r['t_max']:.3f} "
                         f"| {r['gap_med']:+.1e} | {r['gap_p99']:+.1e} | {r['gap_max']:+.2f} "
                         f"| {100 * r['within']:.2f} % | {r['capped']} |")
    if fallback_rows:
        lines += ["", "## Closed loop with the cap fallback (bench-only wrapper: a capped solve is redone from u = 0)",
                  "",
                  "| mode | capped solves (default / fallback) | J at the capped steps (default -> fallback) "
                  "| min separation [m] | solve time of those steps [ms] |", "|---|---|---|---|---|"]
        for r in fallback_rows:
            steps = "; ".join(f"{name} t={t:.1f} s: {a:.4g} -> {b:.4g}" for t, name, a, b in r["steps"]) or "-"
            lines.append(f"| {r['mode']} | {r['capped_base']} / {r['capped_fallback']} | {steps} "
                         f"| {r['min_sep'][0]:.2f} / {r['min_sep'][1]:.2f} "
                         f"| {r['solve_ms'][0]:.2f} / {r['solve_ms'][1]:.2f} |")
    if scen:
        lines += ["", f"## Whole scenario ({sc.duration:g} s, {len(sc.followers)} followers, in process) [s]", "",
                  "| mode | wall median | wall min | wall max | CPU median | runs |", "|---|---|---|---|---|---|"]
        for mode, walls in scen.items():
            lines.append(f"| {mode} | {np.median(walls):.3f} | {min(walls):.3f} | {max(walls):.3f} "
                         f"| {np.median(scen_cpu[mode]):.3f} | {len(walls)} |")
    lines += ["", f"benchmark wall time {time.perf_counter() - wall0:.0f} s (instance solves {solve_s:.0f} s)"]
    print("\n".join(lines))

    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    raw = {"machine": info, "settings": {"tol": s.tol, "max_iter": s.max_iter, "repeats": args.repeats,
                                         "ipopt_tol": IPOPT_TOL},
           "instances": [{"mode": x.mode, "follower": x.follower, "t": x.t, "mission": x.mission,
                          "min_rho_warm": x.min_rho_warm, "min_rho_solution": x.min_rho_solution} for x in insts],
           "solvers": {k: {"J": rec[k]["J"], "t": rec[k]["t"], "cpu": rec[k]["cpu"], "it": rec[k]["it"],
                           "status": [str(c) for c in rec[k]["st"]], "v_min_guard_own": rec[k]["v_guard"],
                           "v_min_guard_other": rec[k]["vm_guard"],
                           "rho_min_guard": rec[k]["rho_guard"]} for k in keys},
           "sweep": sweep_rows, "fallback_closed_loop": fallback_rows, "scenario_wall_s": scen,
           "scenario_cpu_s": scen_cpu}
    out.write_text(json.dumps(raw, indent=1))
    print(f"raw results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
