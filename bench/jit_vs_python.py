"""Why numba: the same solver kernels compiled and as plain Python (NUMBA_DISABLE_JIT=1), one instance.

Run: ``.venv/bin/python bench/jit_vs_python.py`` — prints the median solve time of each and the ratio.
"""

from __future__ import annotations

import os
import subprocess
import sys

CODE = r"""
import time, numpy as np
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings
own = np.array([30.0, 0.0])
oth = np.array([[212.0, 1.23, -5.0, 0.02, 30.0, 0.0], [400.0, 1.57, 0.0, 0.0, 30.0, 0.0]])
prob = Problem(own, oth, np.zeros((50, 2, 2)), rho_d=70.0, theta_d=-0.785)
s = NmpcSolver(SolverSettings(max_iter=10, tol=1e-15))
s.solve(prob, u0=np.zeros((50, 2)))
ts = []
for _ in range(REPS):
    t0 = time.perf_counter(); r = s.solve(prob, u0=np.zeros((50, 2))); ts.append(time.perf_counter() - t0)
print(np.median(ts), r.iterations)
"""


def _run(jit: bool, reps: int) -> tuple[float, int]:
    env = dict(os.environ)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = subprocess.run([sys.executable, "-c", CODE.replace("REPS", str(reps))], env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1])


def main() -> None:
    t_jit, it = _run(True, 200)
    t_py, it_py = _run(False, 5)
    assert it == it_py
    print(f"one solve, N = 50, M = 2, {it} iterations: numba {t_jit * 1e3:.3f} ms, plain Python "
          f"{t_py * 1e3:.1f} ms, ratio {t_py / t_jit:.0f}x")


if __name__ == "__main__":
    main()
