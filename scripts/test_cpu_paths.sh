#!/usr/bin/env bash
# Run the in-process tests (test/unit and the integration tests that start no ROS process) on each CPU code path
# this machine can show: numpy dispatches its loops by CPU (AVX-512, AVX2, baseline) and glibc's libm picks its
# own, and a closed-loop flight amplifies the last bit, so an assertion on a flight must hold on all of them.
#
# Usage: scripts/test_cpu_paths.sh [--paths native,no-avx512,no-avx2,libm-baseline] [PYTEST ARGS]
#   default: every path, on test/unit and `test/integration -m "not ros"`; extra arguments replace that selection,
#   e.g. scripts/test_cpu_paths.sh test/unit/test_simulator.py -k closing
# Prints the machine's CPU features, one result line per path, then the margins table: every closed-loop check that
# records itself (the tests' ``margins`` fixture, test/support/margins.py) with its value on each path, the spread
# across paths and the smallest margin to its bound. Exits 1 if any path failed (logs and the table, margins.md, in
# ${TMPDIR:-/tmp}/cpu_paths.*). A path is a no-op where the CPU lacks what it turns off (then it repeats native).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"

paths="native,no-avx512,no-avx2,libm-baseline"
if [[ "${1:-}" == "--paths" ]]; then
    [[ $# -ge 2 ]] || { echo "test_cpu_paths: --paths needs a comma-separated list" >&2; exit 2; }
    paths="$2"; shift 2
fi
selection=("$@")
[[ ${#selection[@]} -gt 0 ]] || selection=(test/unit test/integration -m "not ros")

path_env() {  # the environment of one path, as VAR=value words for env(1)
    case "$1" in
        native) ;;
        no-avx512) echo "NPY_DISABLE_CPU_FEATURES=X86_V4,AVX512_ICL,AVX512_SPR" ;;
        no-avx2) echo "NPY_DISABLE_CPU_FEATURES=X86_V3,X86_V4,AVX512_ICL,AVX512_SPR" ;;
        libm-baseline) echo "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F" ;;
        *) echo "test_cpu_paths: unknown path '$1' (native, no-avx512, no-avx2, libm-baseline)" >&2; return 2 ;;
    esac
}
IFS=',' read -r -a path_list <<<"$paths"
for p in "${path_list[@]}"; do path_env "$p" >/dev/null || exit 2; done

cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
flags="$(grep -m1 '^flags' /proc/cpuinfo | tr ' ' '\n' | grep -E '^(avx2|fma|avx512f|avx512bw|avx512vl)$' | tr '\n' ' ')"
echo "test_cpu_paths: CPU: $cpu; $(nproc) cores; features: ${flags:-none of avx2 fma avx512}"

logdir="$(mktemp -d "${TMPDIR:-/tmp}/cpu_paths.XXXXXX")"
failed=0
summary=()
for p in "${path_list[@]}"; do
    read -r -a extra <<<"$(path_env "$p")"
    simd="$(env "${extra[@]}" .venv/bin/python -c \
        'from numpy._core._multiarray_umath import __cpu_dispatch__ as d, __cpu_features__ as f
print(",".join(x for x in d if f.get(x)) or "baseline")' 2>/dev/null \
        || echo "?")"
    log="$logdir/$p.log"
    start=$SECONDS
    if env "${extra[@]}" MARGINS_OUT="$logdir/$p.margins.jsonl" .venv/bin/python -m pytest -q -p no:cacheprovider "${selection[@]}" >"$log" 2>&1; then
        result="ok"
    else
        result="FAILED"; failed=1
    fi
    line="$(grep -E '[0-9]+ (passed|failed)' "$log" | tail -1)"
    summary+=("$(printf '%-14s %-6s %4ds  numpy dispatch: %-28s %s' "$p" "$result" $((SECONDS - start)) "$simd" "$line")")
    echo "${summary[-1]}"
    [[ $result == ok ]] || grep -E '^(FAILED|ERROR) ' "$log" | sed 's/^/    /' || true
done
PYTHONPATH="$root/test" .venv/bin/python - "$logdir" "${path_list[@]}" >"$logdir/margins.md" <<'PY'
import sys
from pathlib import Path
from support.margins import margin_table
logdir = Path(sys.argv[1])
print(margin_table({p: logdir / f"{p}.margins.jsonl" for p in sys.argv[2:]}))
PY
cat "$logdir/margins.md"
echo "test_cpu_paths: logs in $logdir"
exit $failed
