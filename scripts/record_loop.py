"""Fly one lockstep scenario with ``--record`` again and again; say which steps each bag lacks (docs/testing.md).

    .venv/bin/python scripts/record_loop.py [--runs N] [--scenario PATH] [--duration S] [--keep DIR]

Each flight runs in a domain of its own (``launch.reserve_domain``); for each bag the line lists the truth,
command and sensor topics that lack steps (and which), and what the recorder logged of its readiness and of what
it missed. Exit 1 when a bag lacked anything. A flight's folder is kept (in ``--keep``, default a temporary
folder) only when its bag lacked something. Load the machine yourself (e.g. ``nice -n 19`` busy loops).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _ranges(steps: list[int]) -> str:
    """'0-222,300' for [0, 1, ..., 222, 300]."""
    out: list[str] = []
    for k in steps:
        if out and int(out[-1].split("-")[-1]) == k - 1:
            out[-1] = f"{out[-1].split('-')[0]}-{k}"
        else:
            out.append(str(k))
    return ",".join(out)


def lacking(bag: Path, steps: int, dt: float) -> dict[str, str]:
    """{topic: missing step ranges} of every truth, command and sensor topic of ``bag`` that lacks a step."""
    from nmpc_formation.bag.reader import BagReader

    seen: dict[str, set[int]] = {}
    with BagReader(bag) as r:
        ends = ("/cmd_accel", "/truth/odom", "/sensors/nav", "/sensors/polar")
        names = [t for t in r.info.topics if t.endswith(ends)]
        for conn, _, raw in r.messages(names):
            st = r.decode(raw, conn.msgtype).header.stamp
            seen.setdefault(conn.topic, set()).add(round((st.sec + st.nanosec * 1e-9) / dt))
        for t in names:
            seen.setdefault(t, set())
    out = {}
    for t, ks in sorted(seen.items()):
        top = steps if t.endswith("/truth/odom") else steps - 1  # truth of steps 0..N, the rest of 0..N-1
        miss = [k for k in range(top + 1) if k not in ks]
        if miss:
            out[t] = _ranges(miss)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--scenario", default=str(ROOT / "config" / "scenarios" / "intruder_head_on.yaml"))
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--keep", default=None, help="folder for the flights whose bag lacked something")
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT / "src"))
    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.launch import reserve_domain, truncate_scenario

    keep = Path(a.keep or tempfile.mkdtemp(prefix="record_loop-"))
    keep.mkdir(parents=True, exist_ok=True)
    bad = 0
    for i in range(a.runs):
        d = Path(tempfile.mkdtemp(prefix=f"run{i}-", dir=keep))
        sc_path = truncate_scenario(a.scenario, a.duration, d / "scenario.yaml")
        sc = load_scenario(sc_path)
        dom, lock = reserve_domain()
        env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        t0 = time.monotonic()
        res = subprocess.run([str(ROOT / "scripts" / "run_formation.sh"), "--domain-id", str(dom), "--log-dir",
                              str(d), "--scenario", str(sc_path), "--record", str(d / "bag")], env=env,
                             capture_output=True, text=True, timeout=600, cwd=str(ROOT))
        lock.close()
        try:
            lack = lacking(d / "bag", sc.steps, sc.controller.dt)
        except Exception as exc:  # no bag, an unreadable one: that is a lack too
            lack = {"bag": str(exc).splitlines()[0][:200]}
        log = (d / "recorder.log").read_text(encoding="utf-8") if (d / "recorder.log").exists() else ""
        said = [ln.split("]: ", 1)[-1] for ln in log.splitlines() if "ready" in ln or "missed" in ln]
        print(f"run {i}: exit {res.returncode}, {time.monotonic() - t0:.1f} s, load {os.getloadavg()[0]:.2f}, "
              f"lacks {lack or 'nothing'}; recorder: {said}", flush=True)
        if lack or res.returncode:
            bad += 1
            print(f"    kept {d}", flush=True)
        else:
            shutil.rmtree(d, ignore_errors=True)
    print(f"{bad} of {a.runs} flights lacked messages in their bag (or failed)", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
