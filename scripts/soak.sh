#!/usr/bin/env bash
# Soak (issue 10): the real launcher flown flight after flight for --minutes (default 10) with hostile
# publishers on every topic the nodes read (python -m support.faults.soak --help).
# Usage: scripts/soak.sh [--minutes M] [--flight-s S] [--timing both|lockstep|realtime] [--out soak.json]
#          [--log-dir DIR] [--rate HZ] [--flood-x X] [--seed N]
# Prints and writes (JSON) attacks tried, messages sent per topic, refused per node and reason, unsafe commands,
# minimum separation, crashes, hangs, leftover processes. Exit: 0 every invariant held, 1 one did not, 2 bad arguments.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# the attack tools are test support (test/support/faults), not part of the installed package
export PYTHONPATH="$root/test${PYTHONPATH:+:$PYTHONPATH}"
exec "$root/.venv/bin/python" -m support.faults.soak "$@"
