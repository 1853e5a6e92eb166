#!/usr/bin/env bash
# Timings of the multi-process ROS 2 system (docs/ros.md, "Measured timings"):
#   1. lockstep wall time of the paper scenario (150 s simulated), auto mode;
#   2. realtime latency p50/p99 and missed deadlines (late, missing) with 2 followers (paper) and 8 (eight_followers),
#      as the simulator measures them: truth of step k published -> command of step k in, per step, on its clock
#      (docs/ros.md, Latency); the followers' solve times beside them.
# Usage: scripts/bench_ros.sh [--realtime-duration S] [--out DIR] [--realtime-only]   (default 60 s, out/bench_ros)
# Run it on a quiet machine: the figures are wall-clock figures.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dur=60
out="$root/out/bench_ros"
lockstep=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --realtime-duration) dur="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --realtime-only) lockstep=0; shift ;;
    *) echo "bench_ros.sh: unknown option '$1' (allowed: --realtime-duration S, --out DIR, --realtime-only)" >&2; exit 2 ;;
  esac
done
"$root/scripts/setup_env.sh"
mkdir -p "$out"
run() {  # name, args...
  local name="$1"; shift
  echo "== $name: scripts/run_formation.sh $*" >&2
  local rc=0
  "$root/scripts/run_formation.sh" --log-dir "$out/$name" --json "$out/$name.json" "$@" > "$out/$name.txt" || rc=$?
  echo "$rc" > "$out/$name.rc"
  if [[ $rc -ne 0 && $rc -ne 3 ]]; then echo "bench_ros.sh: $name failed (exit $rc), see $out/$name.txt" >&2; exit 1; fi
}
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)" > "$out/load.txt"
rm -f "$out/lockstep_paper.json"
if [[ $lockstep -eq 1 ]]; then run lockstep_paper --scenario "$root/config/scenarios/paper.yaml"; fi
run realtime_2 --scenario "$root/config/scenarios/paper.yaml" --realtime --duration "$dur"
run realtime_8 --scenario "$root/config/scenarios/eight_followers.yaml" --realtime --duration "$dur"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/load.txt"
"$root/.venv/bin/python" - "$out" "$(nproc)" <<'PY'
import json, sys
from pathlib import Path
out, cores = Path(sys.argv[1]), sys.argv[2]
print(f"machine: {cores} cores, shared; " + "; ".join((out / "load.txt").read_text().splitlines()) + " (1, 5, 15 min)")
if (out / "lockstep_paper.json").exists():
    lock = json.loads((out / "lockstep_paper.json").read_text())
    print(f"lockstep paper (150 s simulated, {len(lock['ros']['followers'])} followers): simulator "
          f"{lock['wall_time_s']:.1f} s wall, whole run_formation.sh {lock['ros']['run_wall_time_s']:.1f} s")
for name in ("realtime_2", "realtime_8"):
    d = json.loads((out / f"{name}.json").read_text())
    lat = d["ros"]["latency"]  # the simulator's: truth of step k published -> command of k in
    f = {n: lat["vehicles"][n] for n in d["ros"]["followers"]}
    p50 = sorted(s["latency_p50_ms"] for s in f.values())
    p99 = max(s["latency_p99_ms"] for s in f.values())
    worst = max(s["latency_max_ms"] for s in f.values())
    late = sum(s["late_commands"] for s in f.values())
    missing = sum(s["missing_commands"] for s in f.values())
    total = sum(s["steps"] for s in f.values())
    sp99 = max(s["solve_time_p99_ms"] for s in d["ros"]["followers"].values())
    print(f"{name}: {len(f)} followers, latency p50 {p50[len(p50) // 2]:.1f} ms (median follower), "
          f"p99 {p99:.1f} ms (worst follower), max {worst:.1f} ms; missed deadlines {late + missing} of {total}"
          f" follower steps (late {late}, missing {missing}; deadline {lat['deadline_ms']:.0f} ms); solve p99 "
          f"{sp99:.2f} ms; min separation {d['ros']['team_min_distance_m']:.1f} m "
          f"(exit {(out / f'{name}.rc').read_text().strip()})")
PY
