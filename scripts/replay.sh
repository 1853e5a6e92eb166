#!/usr/bin/env bash
# Publish a recorded bag with its original timing (see docs/bags.md).
# Usage: scripts/replay.sh BAG [--rate R] [--start-offset S] [--duration D] [--loop] [--topics T ...]
#                              [--exclude T ...] [--remap FROM:=TO ...] [--clock] [--wait-subscribers SECONDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
exec "$root/.venv/bin/python" -m nmpc_formation.bag.player_node "$@"
