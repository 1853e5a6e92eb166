#!/usr/bin/env bash
# Replay one follower's recorded inputs into a fresh follower node and compare its commands with the bag's.
# Usage: scripts/replay_follower.sh BAG FOLLOWER [--tolerance X] [--mode MODE] [--domain-id N] [--keep DIR]
# Exit: 0 within tolerance (lockstep: identical), 1 above it or commands missing, 2 bad bag or arguments.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
exec "$root/.venv/bin/python" -m nmpc_formation.launch.replay_follower "$@"
