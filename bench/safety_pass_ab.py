"""The safety filter's call against a reference revision's, on the same calls, interleaved in one process.

    .venv/bin/python bench/safety_pass_ab.py --reference 4d431a8 [--rounds 41] [--teammates]

Flies each case once with this tree's ``run_scenario`` (NMPCF-M, the filter on) and records the first 600 calls of
``FollowerController._safe`` that passed the command on and the first 300 that changed it. The reference's package
(``git archive`` of ``--reference`` into a temporary directory, renamed so that both import side by side) gets a
filter of the same settings. Every recorded call is made on both and must give the same command and status, bit for
bit; then the passes are timed on both in alternating rounds. Prints, per case, the median call [us] of each and the
median over rounds of this tree's time over the reference's: a ratio taken in the same seconds on the same inputs,
which the state of a shared VM changes far less than either time. ``--teammates`` adds the teammates' box and 1.5 s
horizon (the reference must have them: 81bed86 or later).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.follower import FollowerController
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario

CASES = (("paper.yaml", {}), ("four_followers_swap.yaml", {}), ("four_followers_swap.yaml", {"mu": 0.0}),
         ("intruder_head_on.yaml", {"mu": 0.0}), ("intruder_crossing_jsbsim.yaml", {}))
TEAMMATES = {"safety_teammate_envelope_residual": 1.25, "safety_teammate_horizon": 1.5}
PASSES, CHANGES = 600, 300
Call = tuple[Any, list[Any], Any, Any]


def reference_package(rev: str, into: Path) -> Any:
    """The reference revision's ``nmpc_formation.core.safety_filter``, imported as ``nmpc_formation_ref``."""
    root = Path(__file__).resolve().parents[1]
    tar = subprocess.run(["git", "-C", str(root), "archive", rev, "src/nmpc_formation"], check=True,
                         capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=tar, check=True)
    pkg = into / "nmpc_formation_ref"
    (into / "src" / "nmpc_formation").rename(pkg)
    for f in pkg.rglob("*.py"):
        f.write_text(re.sub(r"\bnmpc_formation\b", "nmpc_formation_ref", f.read_text()))
    sys.path.insert(0, str(into))
    return importlib.import_module("nmpc_formation_ref.core.safety_filter")


def record(name: str, opts: dict[str, Any], teammates: bool) -> tuple[list[Call], list[Call]]:
    """(passes, changes): the recorded calls of one flight as (filter, args, covariance, flown)."""
    sc = load_scenario(os.path.join("config", "scenarios", name))
    sc = dataclasses.replace(sc, controller=dataclasses.replace(
        sc.controller, safety_filter=True, **opts, **(TEAMMATES if teammates else {})))
    passes: list[Call] = []
    changes: list[Call] = []
    inner = FollowerController._safe

    def grab(self, *a):  # type: ignore[no-untyped-def]
        out = inner(self, *a)
        into, cap = (changes, CHANGES) if out[1].active else (passes, PASSES)
        if len(into) < cap:
            into.append((self.safety, [np.copy(x) if isinstance(x, np.ndarray) else x for x in a],
                         None if self._now is None else np.copy(self._now.p),
                         None if self._flown is None else np.copy(self._flown)))
        return out

    FollowerController._safe = grab  # type: ignore[method-assign]
    try:
        run_scenario(sc, "nmpcf-m", seed=0)
    finally:
        FollowerController._safe = inner  # type: ignore[method-assign]
    return passes, changes


def reference_filter(ref: Any, filt: Any, made: dict[int, Any]) -> Any:
    """The reference module's filter of ``filt``'s settings and teammates (one per filter, kept in ``made``)."""
    if id(filt) not in made:
        keep = {f.name: getattr(filt.settings, f.name) for f in dataclasses.fields(ref.SafetySettings)}
        team = (filt.teammates,) if "teammates" in inspect.signature(ref.SafetyFilter).parameters else ()
        made[id(filt)] = ref.SafetyFilter(ref.SafetySettings(**keep), *team)
    return made[id(filt)]


def timed(calls: list[Call]) -> float:
    """Mean time of one call [us] over ``calls``."""
    t = time.perf_counter()
    for filt, (cmd, own, init, lost, bounds), cov, flown in calls:
        filt.filter_tracks(cmd, own, init, cov, lost, flown=flown, accel_max=bounds)
    return (time.perf_counter() - t) / len(calls) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", required=True, help="the git revision to compare with")
    ap.add_argument("--rounds", type=int, default=41)
    ap.add_argument("--teammates", action="store_true", help="with the teammates' box and 1.5 s horizon")
    args = ap.parse_args()
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds}: must be at least 1")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            ref = reference_package(args.reference, Path(tmp))
        except (subprocess.CalledProcessError, OSError, ImportError) as exc:
            sys.exit(f"safety_pass_ab: --reference {args.reference}: not a revision with a safety filter to compare "
                     f"with ({type(exc).__name__}: {str(exc).splitlines()[0][:120]})")
        print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
              f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}; reference {args.reference}")
        print("| scenario | options | passes | changes (identical) | reference (us) | this tree (us) | ratio |")
        print("|---|---|---|---|---|---|---|")
        for name, opts in CASES:
            passes, changes = record(name, opts, args.teammates)
            refs: dict[int, Any] = {}
            ref_passes = [(reference_filter(ref, f, refs), *rest) for f, *rest in passes]
            for (f, (cmd, own, init, lost, bounds), cov, fl) in passes + changes:
                a = f.filter_tracks(cmd, own, init, cov, lost, flown=fl, accel_max=bounds)
                b = reference_filter(ref, f, refs).filter_tracks(cmd, own, init, cov, lost, flown=fl, accel_max=bounds)
                if not (np.array_equal(a[0], b[0]) and tuple(a[1]) == tuple(b[1])):
                    sys.exit(f"{name} {opts}: this tree's filter differs from {args.reference}'s: {a} against {b}")
            t_ref, t_new = [], []
            for _ in range(args.rounds):
                t_ref.append(timed(ref_passes))
                t_new.append(timed(passes))
            ratio = float(np.median(np.array(t_new) / np.array(t_ref)))
            print(f"| {name} | {opts or '-'} | {len(passes)} | {len(changes)} | {np.median(t_ref):.2f} | "
                  f"{np.median(t_new):.2f} | {ratio:.3f} |", flush=True)


if __name__ == "__main__":
    main()
