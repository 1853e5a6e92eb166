#!/usr/bin/env bash
# Publish a recorded bag with its original timing (see docs/bags.md).
# BAG: a bag folder or one bare .mcap / .db3 file.
# Usage: scripts/replay.sh BAG [--rate R] [--start-offset S] [--duration D] [--loop] [--topics T ...]
#                              [--exclude T ...] [--remap FROM:=TO ...] [--clock] [--clock-from bag|header]
#                              [--wait-subscribers SECONDS]
# Exit 0 played; 1 some messages did not decode as their declared type (counted in one line, never
# published); 2 a bad bag or argument.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
exec "$root/.venv/bin/python" -m nmpc_formation.bag.player_node "$@"
