#!/usr/bin/env bash
# Fly a scenario with every node in its own ROS 2 process; print the per-mission table beside the paper's.
# Usage: scripts/run_formation.sh [--scenario PATH] [--mode auto|nmpcf|nmpcf-m|nmpcf-zero] [--no-intent]
#          [--comm-failure-at T] [--realtime [--trigger arrival|timer]] [--domain-id N] [--json PATH]
#          [--record PATH [--storage mcap|sqlite3] [--compression none|zstd] [--overwrite]]
#          [--duration S] [--collision-radius M] [--log-dir DIR] [--viz] [--foxglove [--foxglove-port N]]
#          [--namespace NS] [--slot-change T:MISSION]
# Exit: 0 ok, 1 a node died, 2 bad arguments, 3 collision (separation < R_c), 130/143 interrupted.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
exec "$root/.venv/bin/python" -m nmpc_formation.launch "$@"
