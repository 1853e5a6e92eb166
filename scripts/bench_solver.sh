#!/usr/bin/env bash
# Solver benchmark (BENCHMARKS.md): ours ('bb', 'gradient') against CasADi + IPOPT on NMPC instances
# captured from closed-loop paper runs, plus the whole-scenario wall time. About 1.5 min on 2 cores.
# Usage: scripts/bench_solver.sh [--instances N] [--repeats R] [--all] [--scenario-runs K] [--no-sweep] [--json PATH]
#   --instances N   about N instances, evenly spread over modes, followers and missions (default 600)
#   --repeats R     solves per instance and solver, the fastest is timed (default 3)
#   --all           every captured instance (6000; with --repeats 1 about 4 min)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh" --bench
cd "$root"
echo "bench_solver: $(nproc) cores, load: $(uptime)" >&2
exec "$root/.venv/bin/python" -m bench.solver_bench "$@"
