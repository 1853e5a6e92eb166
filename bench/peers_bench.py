"""Ours against its real peers (acados SQP / SQP-RTI with HPIPM, OpEn) and IPOPT, in one run.

Usage (from the repository root, after ``scripts/setup_env.sh --bench``)::

    .venv/bin/python -m bench.peers_bench [--instances 360] [--repeats 3] [--no-open] [--no-closed-loop]

1. The instances of the IPOPT benchmark (``solver_bench.capture_instances`` + ``select_instances``: the
   paper scenario flown in nmpcf and nmpcf-m, about N instances evenly per mode, follower and mission),
   each solved from the same warm start by ours ('lbfgs', the default), IPOPT (the reference), acados
   SQP, acados SQP-RTI (one QP) and OpEn (PANOC), interleaved, the fastest of ``--repeats`` calls timed.
2. Every solution is scored by one cost function, ours (``kernels.total_cost`` of the inputs projected
   onto |u| <= u_max), and compared with IPOPT's solution scored the same way.
3. The paper's missions flown in closed loop with each solver as the followers' solver (Table 4).

The peers are the optional ``bench`` extra and live in ``bench/peers/``; nothing in ``src/`` imports them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bench.peers.acados_env import acados_available
from bench.peers.closed_loop import FlightResult, fly_with, summary_row, table4
from bench.peers.open_peer import open_available
from bench.solver_bench import (
    DEFAULT_SCENARIO,
    MODES,
    Instance,
    IpoptReference,
    capture_instances,
    kernel_cost,
    machine_info,
    select_instances,
    solve_ours,
)
from nmpc_formation.core import kernels as K
from nmpc_formation.core.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
Solve = Any  # (Instance) -> (u (N, 2), iterations, status, wall s, cpu s)
PHASES: dict[str, list[tuple[float, float, float]]] = {}
"""acados' own (time_lin, time_qp, time_tot) of every instance solve, by label."""


def _solvers(sc: Any, use_open: bool) -> tuple[dict[str, Solve], dict[str, Any], list[str]]:
    """The instance solvers by label, the peer objects (for closed loop and cleanup), and what was skipped."""
    s = sc.controller
    refs: dict[int, IpoptReference] = {}
    skipped: list[str] = []

    def ipopt(inst: Instance) -> tuple[Any, ...]:
        m = inst.problem.others.shape[0]
        if m not in refs:
            refs[m] = IpoptReference(s.horizon, m)
            refs[m].solve(inst)
        _, it, st, wall, u, cpu = refs[m].solve(inst)
        return u, it, st, wall, cpu

    def ours(inst: Instance) -> tuple[Any, ...]:
        _, it, st, wall, u, cpu = solve_ours(inst, "lbfgs", s.tol, s.max_iter)
        return u, it, {0: "converged", 1: "max_iterations", 2: "step_too_small"}.get(st, str(st)), wall, cpu

    solvers: dict[str, Solve] = {"ours lbfgs": ours, "IPOPT": ipopt}
    peers: dict[str, Any] = {}
    why = acados_available()
    if why is None:
        from bench.peers.acados_model import AcadosConfig
        from bench.peers.acados_peer import AcadosPeer

        for label, nlp in (("acados SQP", "SQP"), ("acados SQP-RTI", "SQP_RTI")):
            peer = AcadosPeer(AcadosConfig(m=0, n=s.horizon, dt=s.dt, u_max=s.u_max, nlp=nlp))
            peers[label] = peer

            def run(inst: Instance, peer: Any = peer, label: str = label) -> tuple[Any, ...]:
                rc = np.full(inst.problem.others.shape[0], inst.params[K.P_RC])
                r = peer.solve(inst.problem, inst.params, rc, inst.u0)
                PHASES.setdefault(label, []).append((r.lin_s, r.qp_s, r.acados_time_s))
                return r.inputs, r.iterations, r.status, r.wall_s, r.cpu_s

            solvers[label] = run
    else:
        skipped.append(f"acados: {why}")
    why = open_available() if use_open else "skipped by --no-open"
    if why is None:
        from bench.peers.open_peer import OpenPeer

        op = OpenPeer(s.horizon)
        peers["OpEn PANOC"] = op

        def run_open(inst: Instance) -> tuple[Any, ...]:
            r = op.solve(inst.problem, inst.params, inst.u0)
            return r.inputs, r.iterations, r.status, r.solve_s, float("nan")  # its CPU time is the server's

        solvers["OpEn PANOC"] = run_open
    else:
        skipped.append(f"OpEn: {why}")
    return solvers, peers, skipped


def _pct(x: NDArray[np.float64], q: float) -> float:
    return float(np.percentile(x, q)) if len(x) else float("nan")


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.3f}" if np.isfinite(seconds) else "-"


def _closed_loop_peer(label: str, peer: Any) -> Any:
    """The PeerSolve of fly_with for one peer."""
    if label.startswith("acados"):
        def run(problem: Any, params: Any, rc: Any, u0: Any) -> tuple[Any, int, str, float]:
            r = peer.solve(problem, params, rc, u0)
            return r.inputs, r.iterations, r.status, r.wall_s
        return run

    def run_open(problem: Any, params: Any, rc: Any, u0: Any) -> tuple[Any, int, str, float]:
        # OpEn's cost has one collision radius (the IPOPT reference's): the largest of the per-vehicle radii
        p = np.array(params, dtype=np.float64)
        p[K.P_RC] = float(np.max(rc))
        r = peer.solve(problem, p, u0)
        return r.inputs, r.iterations, r.status, r.solve_s
    return run_open


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=int, default=360)
    ap.add_argument("--repeats", type=int, default=3, help="solves per instance and solver, the fastest timed")
    ap.add_argument("--scenario", default=str(DEFAULT_SCENARIO))
    ap.add_argument("--no-open", action="store_true", help="leave OpEn out")
    ap.add_argument("--no-closed-loop", action="store_true", help="skip the closed-loop Table 4 flights")
    ap.add_argument("--json", default=str(ROOT / "out" / "peers_bench.json"))
    args = ap.parse_args(argv)
    wall0 = time.perf_counter()
    info = machine_info()
    sc = load_scenario(args.scenario)
    s = sc.controller
    print(f"peers_bench: scenario {sc.name}, N={s.horizon}, load: {info['uptime']}", flush=True)
    from nmpc_formation.core.warmup import warm_up

    warm_up()
    pool: list[Instance] = []
    for mode in MODES:
        pool += capture_instances(sc, mode)
    insts = select_instances(pool, args.instances, s.collision_radius)
    solvers, peers, skipped = _solvers(sc, not args.no_open)
    for x in {inst.problem.others.shape[0]: inst for inst in insts}.values():  # build / compile / first calls
        for fn in solvers.values():
            fn(x)
    print(f"{len(insts)} instances; solvers {list(solvers)}; skipped {skipped or 'none'}", flush=True)
    umax = s.u_max
    rec: dict[str, dict[str, list[Any]]] = {k: {f: [] for f in ("J", "t", "cpu", "it", "st", "viol")}
                                            for k in solvers}
    t0 = time.perf_counter()
    for idx, inst in enumerate(insts):
        best = dict.fromkeys(solvers, np.inf)
        best_cpu = dict.fromkeys(solvers, np.inf)
        outs: dict[str, Any] = {}
        for _ in range(args.repeats):
            for key, fn in solvers.items():
                outs[key] = fn(inst)
                best[key] = min(best[key], outs[key][3])
                best_cpu[key] = min(best_cpu[key], outs[key][4])
        for key, (u, it, st, _, _) in outs.items():
            u = np.asarray(u, dtype=np.float64)
            rec[key]["J"].append(kernel_cost(inst, np.clip(u, -umax, umax)))
            rec[key]["viol"].append(float(np.abs(u).max() - umax))
            for f, v in (("t", best[key]), ("cpu", best_cpu[key]), ("it", it), ("st", str(st))):
                rec[key][f].append(v)
        if (idx + 1) % 60 == 0:
            print(f"  solved {idx + 1}/{len(insts)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    j_ip = np.array(rec["IPOPT"]["J"])
    lines = ["", "## Machine", ""] + [f"- {k}: {v}" for k, v in info.items()]
    lines += ["", f"## {len(insts)} instances (of {len(pool)} captured), fastest of {args.repeats}; cost: ours "
              "(kernels.total_cost of the inputs projected onto |u| <= u_max); gap (J - J_IPOPT) / |J_IPOPT|", "",
              "| solver | median [ms] | p99 [ms] | max [ms] | CPU median [ms] | ratio to ours (median) | mean it "
              "| gap median | gap p99 | gap max | within 1 % | max (abs(u) - u_max) | statuses |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    med_ours = float(np.median(rec["ours lbfgs"]["t"]))
    for key, r in rec.items():
        t, c, g = np.array(r["t"]), np.array(r["cpu"]), (np.array(r["J"]) - j_ip) / np.abs(j_ip)
        vals, counts = np.unique(np.array(r["st"]), return_counts=True)
        lines.append(f"| {key} | {1e3 * np.median(t):.3f} | {1e3 * _pct(t, 99):.3f} | {1e3 * t.max():.3f} "
                     f"| {_ms(float(np.median(c)))} | {np.median(t) / med_ours:.1f} | {np.mean(r['it']):.1f} "
                     f"| {np.median(g):+.1e} | {_pct(g, 99):+.1e} | {g.max():+.1e} | {100 * np.mean(g <= 0.01):.1f} % "
                     f"| {max(r['viol']):+.1e} | " + ", ".join(f"{v}: {n}" for v, n in zip(vals, counts)) + " |")
    for key, ph in PHASES.items():
        a = 1e3 * np.median(np.array(ph), axis=0)
        lines.append(f"- {key}, acados' own timers (median over all calls): linearisation {a[0]:.3f} ms, QP "
                     f"(condensing + HPIPM) {a[1]:.3f} ms, total {a[2]:.3f} ms")
    flights: list[FlightResult] = []
    if not args.no_closed_loop:
        for mode in MODES:
            flights.append(fly_with(sc, mode, "ours lbfgs", None))
            for label, peer in peers.items():
                print(f"  closed loop {mode} with {label}", flush=True)
                flights.append(fly_with(sc, mode, label, _closed_loop_peer(label, peer)))
        lines += ["", "## Closed loop: Table 4 flown with each solver as the followers' solver", ""]
        lines += table4(sc, flights)
        lines += ["", "| mode | solver | min separation (m) | max abs(u) (m/s^2) | worst abs(rho-rho_d) (m) "
                  "| solve median (ms) | p99 (ms) |", "|---|---|---|---|---|---|---|"]
        lines += [summary_row(fl) for fl in flights]
    for peer in peers.values():
        if hasattr(peer, "close"):
            peer.close()
    info["uptime_end"] = machine_info()["uptime"]
    lines += ["", f"- load at the end: {info['uptime_end']}", f"- skipped: {'; '.join(skipped) or 'none'}",
              f"- benchmark wall time {time.perf_counter() - wall0:.0f} s"]
    print("\n".join(lines))
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    raw = {"machine": info, "skipped": skipped,
           "instances": [{"mode": x.mode, "follower": x.follower, "t": x.t, "mission": x.mission,
                          "m": int(x.problem.others.shape[0])} for x in insts],
           "solvers": rec, "flights": [{"solver": f.solver, "mode": f.mode, "missions": f.missions,
                                        "statuses": f.statuses, "min_separation_m": f.min_separation_m,
                                        "solve_s": f.solve_s.tolist()} for f in flights]}
    out.write_text(json.dumps(raw, indent=1, default=float))
    print(f"raw results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
