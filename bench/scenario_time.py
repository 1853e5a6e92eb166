"""Wall and CPU time of whole 150 s scenarios in-process, this checkout against a reference commit.

    .venv/bin/python -m bench.scenario_time [--reference 7dbe3c7] [--runs 5] [--case sixteen_followers:auto ...]

Each (scenario, mode) is flown ``--runs`` times by this checkout and by the reference commit (a
temporary ``git worktree``, the same interpreter), alternating A, B, A, B, ... so that a busy moment
hits both alike; each flight is its own process, numba kernels loaded from the on-disk cache (one
warm-up flight per side first). Prints median wall and CPU seconds and the ratio reference / ours.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = (("paper", "nmpcf"), ("paper", "nmpcf-m"), ("paper_noisy", "nmpcf-m"), ("paper_noisy", "auto"))
CHILD = """
import json, sys, time
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
sc = load_scenario(sys.argv[1])
c0, w0 = time.process_time(), time.perf_counter()
run_scenario(sc, sys.argv[2])
print(json.dumps({"wall": time.perf_counter() - w0, "cpu": time.process_time() - c0}))
"""


def fly(src: Path, scenario: str, mode: str) -> dict[str, float]:
    """One flight in a fresh process with ``src`` first on the path and its own scenario file (each side flies
    its own defaults, e.g. the reference's solver): {"wall": s, "cpu": s}."""
    env = {"PYTHONPATH": str(src / "src"), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", CHILD, str(src / "config" / "scenarios" / f"{scenario}.yaml"), mode],
                         capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _case(ap: argparse.ArgumentParser, text: str) -> tuple[str, str]:
    """'sixteen_followers:auto' -> (scenario stem, mode), refused in one line unless both exist."""
    from nmpc_formation.core.follower import MODES

    scenario, _, mode = text.partition(":")
    if not (ROOT / "config" / "scenarios" / f"{scenario}.yaml").is_file() or mode not in MODES:
        ap.error(f"--case {text!r}: must be SCENARIO:MODE with config/scenarios/SCENARIO.yaml and a mode in "
                 f"{', '.join(MODES)}")
    return scenario, mode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default="7dbe3c7",
                    help="commit to compare with (default: before issue 9's speed work)")
    ap.add_argument("--runs", type=int, default=5, help="flights per side and case (default 5)")
    ap.add_argument("--case", action="append", default=None, metavar="SCENARIO:MODE",
                    help="a config/scenarios file's stem and a mode, instead of the default cases (repeatable)")
    args = ap.parse_args(argv)
    cases = CASES if not args.case else tuple(_case(ap, c) for c in args.case)
    with tempfile.TemporaryDirectory() as tmp:
        ref = Path(tmp) / "ref"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(ref), args.reference],
                       check=True, capture_output=True)
        try:
            print(f"| scenario | mode | ours wall median (s) | CPU | reference {args.reference} wall | CPU "
                  "| ratio (CPU) |")
            print("|---|---|---|---|---|---|---|")
            for scenario, mode in cases:
                for side in (ROOT, ref):
                    fly(side, scenario, mode)  # warm-up: numba cache written / loaded
                ours, theirs = [], []
                for _ in range(args.runs):
                    ours.append(fly(ROOT, scenario, mode))
                    theirs.append(fly(ref, scenario, mode))
                med = {k: (statistics.median(r[k] for r in ours), statistics.median(r[k] for r in theirs))
                       for k in ("wall", "cpu")}
                print(f"| {scenario} | {mode} | {med['wall'][0]:.2f} | {med['cpu'][0]:.2f} | {med['wall'][1]:.2f} "
                      f"| {med['cpu'][1]:.2f} | {med['cpu'][1] / med['cpu'][0]:.2f} |", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(ref)], capture_output=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
