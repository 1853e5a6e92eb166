#!/usr/bin/env bash
# Run the test suite (unit tests + integration tests that start real ROS 2 processes).
# Installs .venv on first use. Extra arguments go to pytest, e.g. scripts/test.sh test/unit -x
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
# --durations: the slowest tests are named at the end of every run (docs/testing.md keeps the suite under 20 min)
exec "$root/.venv/bin/python" -m pytest -q -p no:cacheprovider --durations=15 "$@"
