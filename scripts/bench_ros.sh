#!/usr/bin/env bash
# Timings of the multi-process ROS 2 system (docs/ros.md, "Measured timings"):
#   1. lockstep wall time of the paper scenario (150 s simulated), auto mode;
#   2. realtime at 10 Hz with 2, 4, 8 and 16 followers (paper, four_followers, eight_followers, sixteen_followers):
#      latency p50/p99 and missed deadlines as the simulator measures them (truth of step k published -> command of
#      step k in, per step, on its clock: docs/ros.md, Latency), the followers' solve times, and CPU seconds and peak
#      memory per node (the launcher's /proc samples, launch/usage.py);
#   3. with --large: 32 followers in lockstep (150 s) and in realtime (overload: does the team keep R_c?), 8 to a
#      process (one process each cannot connect under LOCALHOST discovery: docs/ros.md, "Followers per process").
# Usage: scripts/bench_ros.sh [--realtime-duration S] [--teams "2 4 8 16"] [--large] [--realtime-only]
#   [--followers-per-process N] [--out DIR] (default 60 s, 1 follower a process, out/bench_ros). Run it on a quiet
#   machine: the figures are wall-clock figures.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dur=60
out="$root/out/bench_ros"
lockstep=1
large=0
teams="2 4 8 16"
fpp=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --realtime-duration) dur="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --teams) teams="$2"; shift 2 ;;
    --realtime-only) lockstep=0; shift ;;
    --large) large=1; shift ;;
    --followers-per-process) fpp="$2"; shift 2 ;;
    *) echo "bench_ros.sh: unknown option '$1' (allowed: --realtime-duration S, --teams LIST, --large," \
            "--realtime-only, --followers-per-process N, --out DIR)" >&2; exit 2 ;;
  esac
done
declare -A scenario=([2]=paper [4]=four_followers [8]=eight_followers [16]=sixteen_followers [32]=thirty_two_followers)
for n in $teams; do
  [[ -n "${scenario[$n]:-}" ]] || { echo "bench_ros.sh: --teams: $n: must be among ${!scenario[*]}" >&2; exit 2; }
done
"$root/scripts/setup_env.sh"
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.rc
run() {  # name, args...
  local name="$1"; shift
  echo "== $name: scripts/run_formation.sh $* ($(cut -d' ' -f1 /proc/loadavg) load)" >&2
  local rc=0
  "$root/scripts/run_formation.sh" --log-dir "$out/$name" --json "$out/$name.json" "$@" > "$out/$name.txt" || rc=$?
  echo "$rc" > "$out/$name.rc"
  echo "$(cut -d' ' -f1-3 /proc/loadavg)" > "$out/$name.load"
  if [[ $rc -ne 0 && $rc -ne 3 ]]; then echo "bench_ros.sh: $name failed (exit $rc), see $out/$name.txt" >&2; exit 1; fi
}
sc() { echo "$root/config/scenarios/${scenario[$1]}.yaml"; }
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)" > "$out/load.txt"
if [[ $lockstep -eq 1 ]]; then run lockstep_2 --scenario "$(sc 2)"; fi
for n in $teams; do
  run "realtime_$n" --scenario "$(sc "$n")" --realtime --duration "$dur" --followers-per-process "$fpp"
done
if [[ $large -eq 1 ]]; then
  run lockstep_32 --scenario "$(sc 32)" --followers-per-process 8
  run realtime_32 --scenario "$(sc 32)" --realtime --duration "$dur" --followers-per-process 8
fi
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/load.txt"
"$root/.venv/bin/python" - "$out" "$(nproc)" <<'PY'
import json, sys
from pathlib import Path
out, cores = Path(sys.argv[1]), sys.argv[2]
print(f"machine: {cores} cores; " + "; ".join((out / "load.txt").read_text().splitlines()) + " (1, 5, 15 min)")
for path in sorted(out.glob("lockstep_*.json"), key=lambda p: int(p.stem.split("_")[1])):
    d = json.loads(path.read_text())
    print(f"{path.stem}: {len(d['ros']['followers'])} followers, 150 s simulated: simulator {d['wall_time_s']:.1f} s "
          f"wall, whole run_formation.sh {d['ros']['run_wall_time_s']:.1f} s; min separation "
          f"{d['ros']['team_min_distance_m']:.1f} m (exit {(out / f'{path.stem}.rc').read_text().strip()})")
print("| followers | latency p50 / p99 / max (ms) | missed deadlines | solve p99 (ms) | CPU s: simulator, emulator, "
      "leader, launcher, follower median / max | peak MiB: follower max, all nodes | min separation (m) | load |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for path in sorted(out.glob("realtime_*.json"), key=lambda p: int(p.stem.split("_")[1])):
    d = json.loads(path.read_text())
    lat = d["ros"]["latency"]  # the simulator's: truth of step k published -> command of k in
    f = {n: lat["vehicles"][n] for n in d["ros"]["followers"]}
    p50 = sorted(s["latency_p50_ms"] for s in f.values() if s["latency_p50_ms"] is not None)
    p99 = max((s["latency_p99_ms"] for s in f.values() if s["latency_p99_ms"] is not None), default=float("nan"))
    worst = max((s["latency_max_ms"] for s in f.values() if s["latency_max_ms"] is not None), default=float("nan"))
    late = sum(s["late_commands"] for s in f.values())
    missing = sum(s["missing_commands"] for s in f.values())
    total = sum(s["steps"] for s in f.values())
    sp99 = max(s["solve_time_p99_ms"] or 0.0 for s in d["ros"]["followers"].values())
    pr = d["ros"].get("processes", {})
    cpu = lambda n: f"{pr[n]['cpu_s']:.1f}" if n in pr else "-"  # noqa: E731
    fol = sorted(v["cpu_s"] for n, v in pr.items() if n.startswith("follower"))  # a follower's or a group's process
    frss = max((v["peak_rss_mib"] for n, v in pr.items() if n.startswith("follower")), default=0.0)
    allrss = sum(v["peak_rss_mib"] for v in pr.values())
    fcpu = f"{fol[len(fol) // 2]:.1f} / {fol[-1]:.1f}" if fol else "-"
    load = (out / f"{path.stem}.load").read_text().strip().split()[0]
    print(f"| {len(f)} | {p50[len(p50) // 2] if p50 else float('nan'):.1f} / {p99:.1f} / {worst:.1f} | "
          f"{late + missing} of {total} (late {late}, missing {missing}) | {sp99:.2f} | {cpu('simulator')}, "
          f"{cpu('sensor_emulator')}, {cpu('leader')}, {cpu('launcher')}, {fcpu} | {frss:.0f}, {allrss:.0f} | "
          f"{d['ros']['team_min_distance_m']:.1f} (exit {(out / f'{path.stem}.rc').read_text().strip()}) | {load} |")
PY
