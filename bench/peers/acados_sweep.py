"""Which acados SQP settings to put against ours: a small sweep on the peer benchmark's instances.

``python -m bench.peers.acados_sweep [--instances 48]`` solves the same instances (the IPOPT benchmark's
selection) with a few acados SQP settings (QP condensing, globalization, HPIPM preset, tolerance) and
prints median / p99 time and the cost gap to IPOPT, scored by our cost function. Each setting is its own
compiled solver (cached under ``.cache/peers/acados``).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from bench.peers.acados_model import AcadosConfig
from bench.peers.acados_peer import AcadosPeer
from bench.solver_bench import DEFAULT_SCENARIO, MODES, IpoptReference, capture_instances, kernel_cost, select_instances
from nmpc_formation.core import kernels as K
from nmpc_formation.core.scenario import load_scenario

BASE = AcadosConfig(m=0, tol=1e-6)
VARIANTS: list[tuple[str, AcadosConfig]] = [
    ("partial cond N=5, merit, BALANCE, tol 1e-6", BASE),
    ("partial cond N=5, full steps", replace(BASE, globalization="FIXED_STEP")),
    ("partial cond N=10, merit", replace(BASE, cond_n=10)),
    ("full condensing, merit", replace(BASE, qp_solver="FULL_CONDENSING_HPIPM")),
    ("partial cond N=5, merit, SPEED", replace(BASE, hpipm_mode="SPEED")),
    ("partial cond N=5, merit, tol 1e-4", replace(BASE, tol=1e-4)),
    ("partial cond N=5, merit, tol 1e-3 (the peer benchmark's)", replace(BASE, tol=1e-3)),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=int, default=48)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    sc = load_scenario(DEFAULT_SCENARIO)
    pool = [x for mode in MODES for x in capture_instances(sc, mode)]
    insts = select_instances(pool, args.instances, sc.controller.collision_radius)
    refs = {m: IpoptReference(sc.controller.horizon, m) for m in {x.problem.others.shape[0] for x in insts}}
    j_ip = np.array([kernel_cost(x, refs[x.problem.others.shape[0]].solve(x)[4]) for x in insts])
    print(f"{len(insts)} instances\n\n| acados SQP variant | median [ms] | p99 [ms] | mean it | gap median | gap max "
          "| within 1e-4 |\n|---|---|---|---|---|---|---|")
    for label, cfg in VARIANTS:
        peer = AcadosPeer(replace(cfg, n=sc.controller.horizon))
        times, gaps, its = [], [], []
        for x, jr in zip(insts, j_ip):
            rc = np.full(x.problem.others.shape[0], x.params[K.P_RC])
            rs = [peer.solve(x.problem, x.params, rc, x.u0) for _ in range(args.repeats)]
            u = np.clip(rs[-1].inputs, -sc.controller.u_max, sc.controller.u_max)
            times.append(min(r.wall_s for r in rs))
            gaps.append((kernel_cost(x, u) - jr) / abs(jr))
            its.append(rs[-1].iterations)
        t, g = 1e3 * np.array(times), np.array(gaps)
        print(f"| {label} | {np.median(t):.3f} | {np.percentile(t, 99):.3f} | {np.mean(its):.1f} "
              f"| {np.median(g):+.1e} | {g.max():+.1e} | {100 * np.mean(g <= 1e-4):.0f} % |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
