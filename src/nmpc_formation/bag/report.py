"""``formation-report BAG [BAG ...] --out DIR``: Table 4 metrics, JSON and the paper's figures from bags alone.

Per bag: the per-mission table of ``core.metrics.format_table`` (with the paper's values beside) and
``core.metrics.mission_metrics`` as JSON, from the truth and cmd_accel topics and the /scenario text;
PNGs: trajectories with the formation slots (each labelled with its follower), the leader's acceleration
(Fig. 2), the output errors rho_d - rho and theta_d - theta of every bag with each mission's last 10 s zoomed
beside the flight (Figs. 3-4), the followers' commands (Fig. 5), the output difference NMPCF - NMPCF-M (Fig. 6)
when both are given, and the leader's acceleration as the followers estimated it against the truth (from the
bags' /diagnostics; the NMPCF-M bag's when there is one). Intruders (``intruders:``) count in every separation
and each one's closest approach to a follower is in table.txt and metrics.json. A truncated bag is said in red
on every figure of terminal values (trajectories, output errors) and on stderr beside their names.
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
from ..core.metrics import approach_line, format_table, intruder_approach, mission_metrics
from .errors import BagError
from .report_figures import (
    airframe_figure,
    airframe_summary,
    estimate_figure,
    leader_estimates,
    mission_labels,
    output_errors_figure,
    truncation,
    warn_truncated,
)
from .series import BagRun, load_run

__all__ = ["main", "outputs", "write_report", "MODE_LABELS"]

MODE_LABELS = {"nmpcf": "NMPCF", "nmpcf-m": "NMPCF-M", "nmpcf-zero": "NMPCF, zero assumption", "auto": "auto"}
_STYLE = {"nmpcf": ("tab:blue", "-"), "nmpcf-m": ("tab:red", "--"), "nmpcf-zero": ("tab:green", ":")}


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def outputs(run: BagRun) -> dict[str, NDArray[np.float64]]:
    """Per step and follower (K+1, F): rho, theta = gamma_L - lambda [rad], their desired values and errors."""
    sc, s = run.scenario, run.states[:, :len(run.scenario.names)]  # the team (intruders have no slot)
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
    mission_labels(ax, run)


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
    top = 1 - 0.12 / fig.get_figheight()
    fig.legend(handles, labs, loc="upper right", ncol=min(len(labs), 4), frameon=False,
               bbox_to_anchor=(0.995, top + 0.01))
    fig.suptitle(title, x=0.01, y=top, ha="left", va="top", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.32 / fig.get_figheight()))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _trajectories(plt: Any, run: BagRun, label: str, path: Path) -> None:
    """Left: every vehicle in the I-frame with the slots at each mission's end. Right: the followers in
    the leader frame (x forward, y left), where the slots of Table 1 are fixed points."""
    sc, s = run.scenario, run.states
    fig, (ax, axl) = plt.subplots(1, 2, figsize=(13.5, 6.2), gridspec_kw={"width_ratios": [1.25, 1]})
    dt = sc.controller.dt
    marks = ["s", "^", "D", "v", "P", "*"]
    for i, name in enumerate(sc.all_names):  # intruders in magenta, dashed (as the live view draws them)
        intruder = i >= len(sc.names)
        col = "m" if intruder else "k" if i == 0 else f"C{i - 1}"
        ax.plot(s[:, i, 0], s[:, i, 1], color=col, lw=1.6 if i == 0 else 1.2, ls="--" if intruder else "-",
                label=f"{name} (intruder)" if intruder else name)
        ax.plot(s[0, i, 0], s[0, i, 1], "o", color=col, ms=5)
    g = s[:, 0, 3]
    for i, f in enumerate(sc.followers, start=1):
        d = s[:, i, :2] - s[:, 0, :2]
        xl = np.cos(g) * d[:, 0] + np.sin(g) * d[:, 1]
        yl = -np.sin(g) * d[:, 0] + np.cos(g) * d[:, 1]
        axl.plot(xl, yl, color=f"C{i - 1}", lw=1.0, label=f.name)
        axl.plot(xl[0], yl[0], "o", color=f"C{i - 1}", ms=5)
    axl.plot(0.0, 0.0, marker=(3, 0, -90), color="k", ms=12, ls="none", label=sc.leader.name)
    fixed: dict[tuple[float, float], dict[tuple[str, int], list[str]]] = {}
    for mi, m in enumerate(sc.missions):
        k = min(int(round(m.end / dt)), s.shape[0] - 1)
        lead = s[k, 0]
        mk = marks[mi % len(marks)]
        lab = f"slots, mission {m.name} ({m.start:g}-{m.end:g} s)"
        for i, f in enumerate(sc.followers, start=1):
            rho_d, theta_d = m.slots[f.name]
            slot = slot_position(lead, rho_d, theta_d)
            ax.plot(slot[0], slot[1], mk, mfc="none", mec="0.25", ms=11, mew=1.3, label=lab if i == 1 else None)
            ax.annotate(f.name, (slot[0], slot[1]), xytext=(6, 4), textcoords="offset points", fontsize=7.5,
                        color=f"C{i - 1}")
            ax.plot(s[k, i, 0], s[k, i, 1], ".", color=f"C{i - 1}", ms=6)
            xs, ys = -rho_d * math.cos(theta_d), rho_d * math.sin(theta_d)
            axl.plot(xs, ys, mk, mfc="none", mec="0.25", ms=12, mew=1.3, label=lab if i == 1 else None)
            fixed.setdefault((round(xs, 3), round(ys, 3)), {}).setdefault((f.name, i), []).append(m.name)
        ax.plot(lead[0], lead[1], mk, color="k", ms=5, label=f"{sc.leader.name} at the end of mission {m.name}")
    for (xs, ys), owners in fixed.items():  # one label per point: whose slot, in which missions
        text = "; ".join(f"{name} ({', '.join(ms)})" for (name, _), ms in owners.items())
        col = f"C{next(iter(owners))[1] - 1}" if len(owners) == 1 else "0.2"
        axl.annotate(text, (xs, ys), xytext=(7, 5), textcoords="offset points", fontsize=7.5, color=col)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_title("I-frame (o: start; open markers: slots at the mission's end)", fontsize=10)
    axl.set_xlabel("along the leader's velocity $x_L$ (m)")
    axl.set_ylabel("to the leader's left $y_L$ (m)")
    axl.set_aspect("equal", adjustable="datalim")
    axl.grid(alpha=0.3)
    axl.set_title("Leader frame (o: start; open markers: slots)", fontsize=10)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = axl.get_legend_handles_labels()
    seen = dict(zip(l1, h1))
    seen.update({lb: h for h, lb in zip(h2, l2) if lb not in seen})
    notes = warn_truncated(fig, [run])
    fig.legend(list(seen.values()), list(seen.keys()), loc="lower center", ncol=min(len(seen), 6), fontsize=8.5,
               frameon=False, bbox_to_anchor=(0.5, 0.035 * len(notes)))
    fig.suptitle(f"Trajectories, {label}", fontsize=11)
    fig.tight_layout(rect=(0, 0.07 + 0.03 * len(notes), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _leader_accel(plt: Any, run: BagRun, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 3.8))
    t = run.t[: run.commands.shape[0]]
    ax.plot(t, run.commands[:, 0, 0], color="tab:blue", label="$a_{LT}$ (tangential)")
    ax.plot(t, run.commands[:, 0, 1], color="tab:red", ls="--", label="$a_{LN}$ (normal)")
    mission_labels(ax, run)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("acceleration (m/s$^2$)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(f"Leader's acceleration profile (Fig. 2), {run.scenario.leader.name}", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _safe(label: str) -> str:
    """A label as a file-name part: letters, digits, '-' and single '_' (never '__'), lower case."""
    raw = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in label)
    return "_".join(p for p in raw.split("_") if p).lower()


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
        sc = run.scenario  # the separations count the intruders (as in-process); each one's closest approach
        result[lab] = {"bag": str(run.path), "mode": run.mode, "scenario": sc.name,
                       "steps": int(run.states.shape[0] - 1), "missing": run.missing, "missions": missions,
                       "intruders": intruder_approach(run.states, len(sc.followers), sc.all_names)}
        for x, a in result[lab]["intruders"].items():
            tables[-1] += "\n" + approach_line(x, a, sc.controller.dt)
        airframes = airframe_summary(run)
        if airframes is not None:  # a 6-DOF truth: what the flight asked of each airframe
            result[lab]["airframes"] = airframes
    (out / "table.txt").write_text("\n\n".join(tables) + "\n", encoding="utf-8")
    (out / "metrics.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    figures = []
    for run, lab in zip(runs, labels):
        name = f"trajectories_{_safe(lab)}.png"
        _trajectories(plt, run, lab, out / name)
        figures.append(name)
        if run.poses is not None:
            name = f"airframes_{_safe(lab)}.png"
            airframe_figure(plt, run, lab, out / name)
            figures.append(name)
    _leader_accel(plt, runs[0], out / "leader_accel.png")
    figures.append("leader_accel.png")
    outs = [outputs(r) for r in runs]
    output_errors_figure(plt, runs, labels, outs, [_style(r, i) for i, r in enumerate(runs)],
                         out / "output_errors.png")
    figures.append("output_errors.png")
    team = len(runs[0].scenario.names)  # the followers' commands (the intruders' rows follow)
    _per_follower(plt, runs, labels, [[r.commands[:, 1:team, 0], r.commands[:, 1:team, 1]] for r in runs],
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
    est_run = next((r for r in runs if r.mode == "nmpcf-m"), runs[0])
    estimates = leader_estimates(est_run)
    if estimates:
        estimate_figure(plt, est_run, labels[list(runs).index(est_run)], estimates, out / "leader_accel_estimate.png")
        figures.append("leader_accel_estimate.png")
    result_files = {"tables": "table.txt", "metrics": "metrics.json", "figures": figures}
    (out / "files.json").write_text(json.dumps(result_files, indent=2) + "\n", encoding="utf-8")
    return result


_CAPTIONS = {
    "leader_accel.png": "Leader's acceleration a_LT, a_LN (paper Fig. 2, Eq. 37).",
    "output_errors.png": "Output errors rho_d - rho and theta_d - theta of every follower, one line per mode "
                         "(paper Figs. 3-4); right: the last 10 s of each mission.",
    "leader_accel_estimate.png": "The leader's acceleration as each follower estimated it (its /diagnostics) "
                                 "against the truth (the paper's NMPCF-M figure).",
    "follower_commands.png": "Followers' acceleration commands a_FT, a_FN (paper Fig. 5).",
    "output_difference.png": "Output difference NMPCF - NMPCF-M (paper Fig. 6): bounded, goes to zero.",
}


def write_index(runs: Sequence[BagRun], result: dict[str, Any], out: Path, title: str) -> Path:
    """index.md: Table 4 (ours beside the paper's), the full tables and every figure of ``out``."""
    files = json.loads((out / "files.json").read_text(encoding="utf-8"))["figures"]
    lines = [f"# {title}", "", f"Made by `formation-report` from {len(runs)} bag(s) alone:", ""]
    lines += [f"- `{r.path}`: mode {r.mode}, scenario {r.scenario.name}, {r.states.shape[0] - 1} steps"
              + (f", steps missing: {r.missing}" if r.missing else "")
              + "".join(f"; intruder {x}: closest approach {a['min_distance_m']:.2f} m to {a['follower']}, "
                        f"{a['leader_distance_m']:.2f} m to the leader" for x, a in data["intruders"].items())
              for r, data in zip(runs, result.values())]
    lines += ["", "## Table 4: terminal |rho - rho_d| and minimum distance (m), ours (paper)", ""]
    sc = runs[0].scenario
    head = "| mode | follower | " + " | ".join(f"terminal {m.name}" for m in sc.missions) + " | " + \
        " | ".join(f"min dist {m.name}" for m in sc.missions) + " |"
    lines += [head, "|" + "---|" * (2 + 2 * len(sc.missions))]
    for run, (label, data) in zip(runs, result.items()):
        ref = run.scenario.reference.get(run.mode, {}) if isinstance(run.scenario.reference, dict) else {}
        for f in run.scenario.followers:
            cells = []
            for key, rkey in (("terminal_range_error_m", "terminal_distance_m"), ("min_distance_m", "min_distance_m")):
                for m in data["missions"]:
                    p = ref.get(m["name"], {}).get(f.name, {}).get(rkey)
                    cells.append(f"{m['followers'][f.name][key]:.2f}" + (f" ({p:.2f})" if p is not None else ""))
            lines.append(f"| {label} | {f.name} | " + " | ".join(cells) + " |")
    lines += ["", "## Per-mission tables (`core.metrics.format_table`)", "", "```",
              (out / "table.txt").read_text(encoding="utf-8").rstrip(), "```", "", "## Figures", ""]
    warnings = [w for w in (truncation(r) for r in runs) if w]
    for name in files:
        default = ("Trajectories of every vehicle with the formation slots (I-frame and leader frame)."
                   if name.startswith("trajectories_") else "Bank and altitude of every aircraft (6-DOF truth)."
                   if name.startswith("airframes_") else name)
        cap = _CAPTIONS.get(name, default)
        lines += [f"### {name[:-4]}", "", cap, ""]
        if name == "output_errors.png" or name.startswith("trajectories_"):  # terminal values
            lines += [f"**Warning:** {w}." for w in warnings] + ([""] if warnings else [])
        lines += [f"![{name[:-4]}]({name})", ""]
    path = out / "index.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``formation-report``."""
    ap = argparse.ArgumentParser(prog="formation-report", description=__doc__.splitlines()[0])
    ap.add_argument("bags", nargs="+", type=Path, help="rosbag2 folders (MCAP or sqlite3)")
    ap.add_argument("--out", type=Path, required=True, help="folder for table.txt, metrics.json and PNGs")
    ap.add_argument("--index", default=None, metavar="TITLE", help="also write index.md with this title")
    ap.add_argument("--mode", action="append", default=None,
                    help="follower mode of each bag, in order (default: from the bag's metadata or folder name)")
    args = ap.parse_args(argv)
    modes = args.mode or []
    if modes and len(modes) != len(args.bags):
        ap.error(f"--mode given {len(modes)} times for {len(args.bags)} bags: give it once per bag or not at all")
    try:
        runs = [load_run(b, modes[i] if modes else None) for i, b in enumerate(args.bags)]
        names = {r.names for r in runs}
        if len(names) > 1:
            msg = f"bags {', '.join(map(str, args.bags))}: different vehicles ({' vs '.join(map(str, names))})"
            raise BagError(msg)
        result = write_report(runs, args.out)
        if args.index:
            write_index(runs, result, args.out, args.index)
    except BagError as exc:
        print(f"formation-report: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"formation-report: {exc.filename or args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    labels = _labels(runs)
    for r in runs:
        for topic, n in r.missing.items():
            print(f"formation-report: warning: bag {r.path}: {n} steps without {topic}", file=sys.stderr)
        if warning := truncation(r):
            terminal = ", ".join(["table.txt", "output_errors.png", f"trajectories_{_safe(labels[runs.index(r)])}.png"])
            print(f"formation-report: warning: {warning} ({terminal})", file=sys.stderr)
    print((args.out / "table.txt").read_text(encoding="utf-8"), end="")
    print(f"formation-report: wrote {args.out}/table.txt, metrics.json and PNGs", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
