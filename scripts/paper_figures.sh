#!/usr/bin/env bash
# Fly the paper scenario in the three modes with every node in its own process, record each run, and
# make the paper's figures and the Table 4 comparison from the bags alone (see docs/bags.md).
# Usage: scripts/paper_figures.sh OUTDIR [--scenario PATH] [--realtime]
#   OUTDIR/bags/paper_<mode>/   the three bags (MCAP), replaced if they are bags already
#   OUTDIR/index.md             Table 4 (ours beside the paper's), tables, Figs. 2-6 (output errors with each
#                               mission's last 10 s), the leader's acceleration as NMPCF-M estimated it, trajectories
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ $# -lt 1 || "$1" == -* ]]; then
  echo "paper_figures.sh: usage: scripts/paper_figures.sh OUTDIR [--scenario PATH] [--realtime]" >&2; exit 2
fi
out="$1"; shift
scenario="$root/config/scenarios/paper.yaml"; extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --realtime) extra+=(--realtime); shift ;;
    *) echo "paper_figures.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
"$root/scripts/setup_env.sh"
mkdir -p "$out/bags" "$out/logs"
bags=()
for mode in nmpcf nmpcf-m nmpcf-zero; do
  bag="$out/bags/paper_$mode"
  if [[ -e "$bag" ]]; then
    if [[ -f "$bag/metadata.yaml" ]] || compgen -G "$bag/*.mcap" >/dev/null || compgen -G "$bag/*.db3" >/dev/null; then
      rm -rf -- "$bag"
    else
      echo "paper_figures.sh: $bag exists and is not a bag; not removing it" >&2; exit 2
    fi
  fi
  echo "paper_figures.sh: flying mode $mode -> $bag" >&2
  "$root/scripts/run_formation.sh" --scenario "$scenario" --mode "$mode" ${extra[@]+"${extra[@]}"} \
    --record "$bag" --log-dir "$out/logs/$mode" --json "$out/logs/$mode/run.json" > "$out/logs/$mode.txt"
  bags+=("$bag")
done
"$root/.venv/bin/formation-report" "${bags[@]}" --out "$out" --index "NMPC formation with passive sensing: the paper's Figs. 2-6 and Table 4 from recorded runs"
echo "paper_figures.sh: wrote $out/index.md" >&2
