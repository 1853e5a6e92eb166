#!/usr/bin/env bash
# Measure the estimator's choices (jerk density, horizon model, margins) against each other; Markdown tables.
# Usage: scripts/sweep_estimator.sh [--seeds 20] [--part all|estimator|margin]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
exec "$root/.venv/bin/python" -m nmpc_formation.cli.sweep_estimator "$@"
