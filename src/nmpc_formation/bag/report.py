"""``formation-report BAG [BAG ...] --out DIR``: Table 4 metrics, JSON and the paper's figures from bags alone.

Per bag: the per-mission table of ``core.metrics.format_table`` (with the paper's values beside) and
``core.metrics.mission_metrics`` as JSON, from the truth and cmd_accel topics and the /scenario text;
PNGs: trajectories with the formation slots, the leader's acceleration (Fig. 2), the output errors
rho_d - rho and theta_d - theta of every bag (Figs. 3-4), the followers' commands (Fig. 5) and the
output difference NMPCF - NMPCF-M (Fig. 6) when both are given.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.dynamics import slot_position
from ..core.metrics import format_table, mission_metrics
from .errors import BagError
from .series import BagRun, load_run

__all__ = ["main", "outputs", "write_report", "MODE_LABELS"]

MODE_LABELS = {"nmpcf": "NMPCF", "nmpcf-m": "NMPCF-M", "nmpcf-zero": "NMPCF, zero assumption", "auto": "auto"}
_STYLE = {"nmpcf": ("tab:blue", "-"), "nmpcf-m": ("tab:red", "--"), "nmpcf-zero": ("tab:green", ":")}


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def outputs(run: BagRun) -> dict[str, NDArray[np.float64]]:
    """Per step and follower (K+1, F): rho, theta = gamma_L - lambda [rad], their desired values and errors."""
    sc, s = run.scenario, run.states
    d = s[:, :1, :2] - s[:, 1:, :2]  # follower -> leader
    rho = np.hypot(d[..., 0], d[..., 1])
    theta = _wrap(s[:, :1, 3] - np.arctan2(d[..., 1], d[..., 0]))
    rho_d = np.empty_like(rho)
    theta_d = np.empty_like(rho)
    for k, t in enumerate(run.t):
        m = sc.mission_at(float(t))
        for i, f in enumerate(sc.followers):
            rho_d[k, i], theta_d[k, i] = m.slots[f.name]
    return {"rho": rho, "theta": theta, "rho_d": rho_d, "theta_d": theta_d,
            "rho_err": rho_d - rho, "theta_err": _wrap(theta_d - theta)}


def _labels(runs: Sequence[BagRun]) -> list[str]:
    base = [MODE_LABELS.get(r.mode, r.mode) for r in runs]
    return [b if base.count(b) == 1 else f"{b} ({r.path.name})" for b, r in zip(base, runs)]


def _style(run: BagRun, i: int) -> tuple[str, str]:
    return _STYLE.get(run.mode, (f"C{(i + 3) % 10}", "-"))


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 4)
    return math.ceil(n / cols), cols


def _missions(ax: Any, run: BagRun) -> None:
    for m in run.scenario.missions[1:]:
        ax.axvline(m.start, color="0.6", lw=0.8, ls=(0, (2, 3)))


def _per_follower(plt: Any, runs: Sequence[BagRun], labels: list[str], series: list[list[NDArray[np.float64]]],
                  ylabels: tuple[str, ...], title: str, path: Path) -> None:
    """One column per follower (wrapping every 4), one row per quantity; one line per run; one legend."""
    sc = runs[0].scenario
    names = [f.name for f in sc.followers]
    gr, gc = _grid(len(names))
    nq = len(ylabels)
    fig, axes = plt.subplots(gr * nq, gc, figsize=(4.2 * gc + 0.8, 2.4 * gr * nq + 0.9), sharex=True,
                             squeeze=False)
    for j, fname in enumerate(names):
        r0, c = divmod(j, gc)
        for q in range(nq):
            ax = axes[r0 * nq + q, c]
            for i, (run, lab) in enumerate(zip(runs, labels)):
                col, ls = _style(run, i)
                y = series[i][q]
                ax.plot(run.t[: y.shape[0]], y[:, j], color=col, ls=ls, lw=1.3, label=lab)
            _missions(ax, runs[0])
            ax.axhline(0.0, color="k", lw=0.5)
            ax.grid(alpha=0.3)
            ax.set_ylabel(ylabels[q])
            if q == 0:
                ax.set_title(fname)
    for c in range(gc):
        axes[-1, c].set_xlabel("time t (s)")
    for j in range(len(names), gr * gc):  # unused cells of the last row
        r0, c = divmod(j, gc)
        for q in range(nq):
            axes[r0 * nq + q, c].set_visible(False)
    handles, labs = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labs, loc="upper center", ncol=min(len(labs), 4), frameon=False,
               bbox_to_anchor=(0.5, 1.0))
    fig.suptitle(title, y=1.0 - 0.45 / fig.get_figheight(), fontsize=11, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.55 / fig.get_figheight()))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _trajectories(plt: Any, run: BagRun, label: str, path: Path) -> None:
    sc, s = run.scenario, run.states
    fig, ax = plt.subplots(figsize=(8.5, 6.5))
    for i, name in enumerate(sc.names):
        col = "k" if i == 0 else f"C{i - 1}"
        ax.plot(s[:, i, 0], s[:, i, 1], color=col, lw=1.6 if i == 0 else 1.2, label=name)
        ax.plot(s[0, i, 0], s[0, i, 1], "o", color=col, ms=5)
    dt = sc.controller.dt
    marks = ["s", "^", "D", "v", "P", "*"]
    for mi, m in enumerate(sc.missions):
        k = min(int(round(m.end / dt)), s.shape[0] - 1)
        lead = s[k, 0]
        for i, f in enumerate(sc.followers, start=1):
            slot = slot_position(lead, *m.slots[f.name])
            ax.plot(slot[0], slot[1], marks[mi % len(marks)], mfc="none", mec=f"C{i - 1}", ms=11, mew=1.5,
                    label=f"slots at end of mission {m.name} (t = {s.shape[0] and run.t[k]:g} s)" if i == 1 else None)
            ax.plot(s[k, i, 0], s[k, i, 1], ".", color=f"C{i - 1}", ms=6)
        ax.plot(lead[0], lead[1], marks[mi % len(marks)], color="k", ms=5)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"Trajectories, {label} (o: start; open markers: formation slots)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _leader_accel(plt: Any, run: BagRun, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 3.8))
    t = run.t[: run.commands.shape[0]]
    ax.plot(t, run.commands[:, 0, 0], color="tab:blue", label="a_LT (tangential)")
    ax.plot(t, run.commands[:, 0, 1], color="tab:red", ls="--", label="a_LN (normal)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("acceleration (m/s$^2$)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(f"Leader's acceleration profile (Fig. 2), {run.scenario.leader.name}", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _safe(label: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in label).strip("_").lower()


def write_report(runs: Sequence[BagRun], out: Path) -> dict[str, Any]:
    """Write table.txt, metrics.json and the PNGs into ``out``; returns what metrics.json holds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    labels = _labels(runs)
    result: dict[str, Any] = {}
    tables = []
    for run, lab in zip(runs, labels):
        missions = mission_metrics(run.scenario, run.states, run.commands)
        tables.append(f"{run.path}\n{format_table(run.scenario, missions, run.mode)}")
        result[lab] = {"bag": str(run.path), "mode": run.mode, "scenario": run.scenario.name,
                       "steps": int(run.states.shape[0] - 1), "missing": run.missing, "missions": missions}
    (out / "table.txt").write_text("\n\n".join(tables) + "\n", encoding="utf-8")
    (out / "metrics.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    figures = []
    for run, lab in zip(runs, labels):
        name = f"trajectories_{_safe(lab)}.png"
        _trajectories(plt, run, lab, out / name)
        figures.append(name)
    _leader_accel(plt, runs[0], out / "leader_accel.png")
    figures.append("leader_accel.png")
    outs = [outputs(r) for r in runs]
    _per_follower(plt, runs, labels, [[o["rho_err"], np.degrees(o["theta_err"])] for o in outs],
                  ("$\\rho_d - \\rho$ (m)", "$\\theta_d - \\theta$ (deg)"),
                  "Output errors of the followers (Figs. 3-4)", out / "output_errors.png")
    figures.append("output_errors.png")
    _per_follower(plt, runs, labels, [[r.commands[:, 1:, 0], r.commands[:, 1:, 1]] for r in runs],
                  ("$a_{FT}$ (m/s$^2$)", "$a_{FN}$ (m/s$^2$)"),
                  "Followers' acceleration commands (Fig. 5)", out / "follower_commands.png")
    figures.append("follower_commands.png")
    by_mode = {r.mode: (r, o) for r, o in zip(runs, outs)}
    if "nmpcf" in by_mode and "nmpcf-m" in by_mode:
        (ra, oa), (rb, ob) = by_mode["nmpcf"], by_mode["nmpcf-m"]
        n = min(ra.states.shape[0], rb.states.shape[0])
        diff = [oa["rho"][:n] - ob["rho"][:n], np.degrees(_wrap(oa["theta"][:n] - ob["theta"][:n]))]
        short = ra if ra.states.shape[0] == n else rb
        _per_follower(plt, [short], ["NMPCF - NMPCF-M"], [diff],
                      ("$\\rho_{NMPCF} - \\rho_{NMPCF-M}$ (m)", "$\\theta_{NMPCF} - \\theta_{NMPCF-M}$ (deg)"),
                      "Output difference between NMPCF and NMPCF-M (Fig. 6)", out / "output_difference.png")
        figures.append("output_difference.png")
    result_files = {"tables": "table.txt", "metrics": "metrics.json", "figures": figures}
    (out / "files.json").write_text(json.dumps(result_files, indent=2) + "\n", encoding="utf-8")
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``formation-report``."""
    ap = argparse.ArgumentParser(prog="formation-report", description=__doc__.splitlines()[0])
    ap.add_argument("bags", nargs="+", type=Path, help="rosbag2 folders (MCAP or sqlite3)")
    ap.add_argument("--out", type=Path, required=True, help="folder for table.txt, metrics.json and PNGs")
    ap.add_argument("--mode", action="append", default=None,
                    help="follower mode of each bag, in order (default: from the bag's metadata or folder name)")
    args = ap.parse_args(argv)
    modes = args.mode or []
    if modes and len(modes) != len(args.bags):
        ap.error(f"--mode given {len(modes)} times for {len(args.bags)} bags: give it once per bag or not at all")
    try:
        runs = [load_run(b, modes[i] if modes else None) for i, b in enumerate(args.bags)]
        names = {r.scenario.names for r in runs}
        if len(names) > 1:
            msg = f"bags {', '.join(map(str, args.bags))}: different vehicles ({' vs '.join(map(str, names))})"
            raise BagError(msg)
        write_report(runs, args.out)
    except BagError as exc:
        print(f"formation-report: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"formation-report: {exc.filename or args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    for r in runs:
        for topic, n in r.missing.items():
            print(f"formation-report: warning: bag {r.path}: {n} steps without {topic}", file=sys.stderr)
    print((args.out / "table.txt").read_text(encoding="utf-8"), end="")
    print(f"formation-report: wrote {args.out}/table.txt, metrics.json and PNGs", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
