#!/usr/bin/env bash
# Create .venv (Python 3.11) and install the project with its pinned requirements; a no-op when up to date.
# Usage: scripts/setup_env.sh [--bench]    (--bench adds CasADi, acados and opengen for the solver benchmarks)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
py="${PYTHON:-python3}"
# The stamp holds the one state last installed (a --bench install also serves plain runs): going back
# to older pins reinstalls them. Everything pip reads for the install is hashed.
want="$(cat "$root/requirements.txt" "$root/pyproject.toml" "$root/setup.py" "$root/setup.cfg" | sha256sum | cut -c1-16)"
if [[ "${1:-}" == "--bench" ]]; then want="$want-bench-$(sha256sum < "$root/requirements-bench.txt" | cut -c1-8)"; fi
stamp="$venv/.installed"
if [[ -f "$stamp" ]]; then
  have="$(cat "$stamp")"
  if [[ "$have" == "$want" || "$have" == "$want"-bench-* ]]; then exit 0; fi
fi
if ! "$py" -c 'import sys; sys.exit(0 if sys.version_info[:2] >= (3, 11) else 1)' 2>/dev/null; then
  echo "setup_env: need Python >= 3.11 as '$py' (set PYTHON=...)" >&2; exit 1
fi
if [[ ! -x "$venv/bin/python" ]]; then
  "$py" -m venv "$venv" 2>/dev/null || {
    echo "setup_env: 'python3 -m venv' failed; on Debian: apt-get install python3-venv" >&2; exit 1; }
fi
echo "setup_env: installing into $venv (first run only)" >&2
"$venv/bin/python" -m pip install -q --upgrade pip >/dev/null
"$venv/bin/python" -m pip install -q -r "$root/requirements.txt"
"$venv/bin/python" -m pip install -q --no-deps -e "$root"
if [[ "${1:-}" == "--bench" ]]; then
  "$venv/bin/python" -m pip install -q -r "$root/requirements-bench.txt"
  # comma-deps-acados (the acados peer) vendors a slim casadi for CPython 3.12 into the same casadi/ folder,
  # without IPOPT: put the pinned casadi back over it (acados_template only needs casadi's code generation)
  casadi_pin="$(grep -E '^casadi==' "$root/requirements-bench.txt" || true)"
  if [[ -n "$casadi_pin" ]]; then "$venv/bin/python" -m pip install -q --force-reinstall --no-deps "$casadi_pin"; fi
fi
# Compile and cache the numba kernels now, so that nodes start in well under 3 s later.
"$venv/bin/python" -m nmpc_formation.core.warmup
echo "$want" > "$stamp"
