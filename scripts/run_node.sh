#!/usr/bin/env bash
# Run one node of the system: scripts/run_node.sh NODE [ARGS...]
#   NODE: simulator | leader | follower | sensor_emulator | recorder | player
#   e.g. scripts/run_node.sh follower --ros-args --params-file config/ros/follower.yaml -r __ns:=/F1 -p name:=F1
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
nodes="simulator leader follower sensor_emulator recorder player"
if [[ $# -lt 1 || " $nodes " != *" $1 "* ]]; then
  echo "run_node.sh: NODE = '${1:-}': must be one of: ${nodes// /, }" >&2; exit 2
fi
node="$1"; shift
"$root/scripts/setup_env.sh"
pkg=ros; if [[ "$node" == recorder || "$node" == player ]]; then pkg=bag; fi  # the bag nodes live in bag/
exec "$root/.venv/bin/python" -m "nmpc_formation.${pkg}.${node}_node" "$@"
