#!/usr/bin/env bash
# Static checks: ruff (lint, import order) and mypy (strict for core and interfaces); config in pyproject.toml.
# Usage: scripts/check.sh    (installs .venv on first use)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
"$root/.venv/bin/ruff" check src test bench launch
"$root/.venv/bin/mypy"
