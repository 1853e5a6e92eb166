#!/usr/bin/env bash
# Solver peers (BENCHMARKS.md): ours against acados SQP / SQP-RTI (HPIPM), OpEn (PANOC) and IPOPT on the
# instances of the IPOPT benchmark, then the paper's missions flown with each as the followers' solver.
# The peers are the bench extra; acados' and OpEn's generated code is built under .cache/peers/ (gitignored).
# Usage: scripts/bench_peers.sh [--instances N] [--repeats R] [--no-open] [--no-closed-loop] [--json PATH]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh" --bench
cd "$root"
echo "bench_peers: $(nproc) cores, load: $(uptime)" >&2
exec "$root/.venv/bin/python" -m bench.peers_bench "$@"
