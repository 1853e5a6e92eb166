#!/usr/bin/env bash
# A Monte Carlo campaign on Dask: scripts/campaign.sh CAMPAIGN.yaml --out DIR [--scheduler tcp://HOST:8786]
# (config/campaigns/README.md). Installs .venv on first use; a rerun resumes from DIR.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
exec "$root/.venv/bin/python" -m nmpc_formation.cli.campaign "$@"
