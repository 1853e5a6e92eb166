#!/usr/bin/env bash
# Measure the effect of the choices the paper leaves open (dt, horizon, mu, iteration); Markdown table.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
exec "$root/.venv/bin/python" -m nmpc_formation.cli.sweep "$@"
