#!/usr/bin/env bash
# Run the test suite (unit tests + integration tests that start real ROS 2 processes).
# Installs .venv on first use. Extra arguments go to pytest, e.g. scripts/test.sh test/unit -x
# Without arguments: test/integration one test at a time (realtime flights: their timing needs the machine to
# themselves), then test/unit spread over the cores (in-process and deterministic: pytest-xdist, docs/testing.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
py="$root/.venv/bin/python"
# --durations: the slowest tests are named at the end of every run (docs/testing.md keeps the suite under 20 min)
if [[ $# -gt 0 ]]; then
  exec "$py" -m pytest -q -p no:cacheprovider --durations=15 "$@"
fi
workers="$("$py" -c 'import os; print(max(1, min(len(os.sched_getaffinity(0)), 8)))')"
rc=0 rc2=0
"$py" -m pytest -q -p no:cacheprovider --durations=15 test/integration || rc=$?
"$py" -m pytest -q -p no:cacheprovider --durations=15 -n "$workers" test/unit || rc2=$?
echo "scripts/test.sh: test/integration exit $rc, test/unit exit $rc2 ($workers workers)"
if [[ $rc -ne 0 ]]; then exit "$rc"; fi
exit "$rc2"
