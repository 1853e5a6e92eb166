"""formation-report's figures beyond Figs. 2-6: the leader's acceleration as each follower estimates it against
the truth (the paper's NMPCF-M figure, from ``/diagnostics``), output errors with the last 10 s of every mission
zoomed beside the full flight, mission labels, and the warning a truncated bag puts on every terminal figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..interfaces import topics
from .diagnostics import follower_statuses
from .reader import BagReader
from .series import BagRun

__all__ = ["ZOOM_S", "leader_estimates", "truncation", "mission_labels", "warn_truncated", "estimate_figure",
           "output_errors_figure"]

ZOOM_S = 10.0
"""The zoomed panels show the last this many seconds of each mission [s]."""

_EST_KEYS = ("est_leader_a_T_mps2", "est_leader_a_N_mps2")


def leader_estimates(run: BagRun) -> dict[str, NDArray[np.float64]]:
    """follower -> (K+1, 2) its estimate of the leader's [a_T, a_N] (m/s^2) at each step k, from the
    ``/diagnostics`` statuses ``/<F>/follower`` in the bag (keys est_leader_a_T/N_mps2, step); NaN where none.
    Empty when the bag has no /diagnostics (e.g. one written by ``series_to_bag``)."""
    n = run.states.shape[0]
    out: dict[str, NDArray[np.float64]] = {}
    with BagReader(run.path) as reader:
        if topics.DIAGNOSTICS not in reader.info.topics:
            return {}
        statuses = follower_statuses(reader, run.scenario)
    for f, per_step in statuses.items():
        for k, vals in per_step.items():
            try:
                a = (float(vals[_EST_KEYS[0]]), float(vals[_EST_KEYS[1]]))
            except (KeyError, ValueError):
                continue
            if k < n:
                out.setdefault(f, np.full((n, 2), np.nan))[k] = a
    return out


def truncation(run: BagRun) -> str:
    """'' for a complete bag; else one sentence on what is missing (the run ends early or has steps missing)."""
    sc = run.scenario
    flown = (run.states.shape[0] - 1) * sc.controller.dt
    parts = []
    if run.states.shape[0] - 1 < sc.steps:
        parts.append(f"ends at t = {flown:g} s of {sc.duration:g} s")
    if run.missing:
        worst = max(run.missing.items(), key=lambda kv: kv[1])
        parts.append(f"{worst[1]} steps without {worst[0]}")
    if not parts:
        return ""
    return f"bag {run.path.name} is truncated ({'; '.join(parts)}): terminal values are not the missions' ends"


def warn_truncated(fig: Any, runs: Sequence[BagRun]) -> list[str]:
    """Print each truncated bag's sentence at the foot of ``fig`` (red); returns the sentences."""
    notes = [w for w in (truncation(r) for r in runs) if w]
    for i, w in enumerate(notes):
        fig.text(0.01, 0.005 + 0.03 * i, f"WARNING: {w}", color="tab:red", fontsize=9, ha="left", va="bottom")
    return notes


def mission_labels(ax: Any, run: BagRun) -> None:
    """Dotted lines at the mission boundaries and each mission's name at the top of ``ax``."""
    tr = ax.get_xaxis_transform()
    for i, m in enumerate(run.scenario.missions):
        if i:
            ax.axvline(m.start, color="0.6", lw=0.8, ls=(0, (2, 3)))
        ax.text(m.start + 0.5, 0.97, m.name, transform=tr, ha="left", va="top", fontsize=8, color="0.35")


def estimate_figure(plt: Any, run: BagRun, label: str, estimates: dict[str, NDArray[np.float64]], path: Path) -> None:
    """The leader's a_T (top) and a_N (bottom): the truth (its commands) and each follower's estimate."""
    fig, axes = plt.subplots(2, 1, figsize=(9.5, 6.2), sharex=True)
    t_cmd = run.t[: run.commands.shape[0]]
    for q, (ax, name) in enumerate(zip(axes, ("a_{LT}", "a_{LN}"))):
        ax.plot(t_cmd, run.commands[:, 0, q], color="k", lw=1.6, label="true (the leader's command)")
        for j, f in enumerate(run.scenario.followers):
            est = estimates.get(f.name)
            if est is not None:
                ax.plot(run.t, est[:, q], color=f"C{j}", lw=1.1, ls="--", label=f"estimated by {f.name}")
        mission_labels(ax, run)
        ax.grid(alpha=0.3)
        ax.set_ylabel(f"${name}$ (m/s$^2$)")
    axes[-1].set_xlabel("time t (s)")
    axes[0].legend(loc="upper right", fontsize=8.5, ncol=3)
    fig.suptitle(f"Leader's acceleration, estimated against true ({label}; from /diagnostics)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _windows(run: BagRun) -> list[tuple[str, float, float]]:
    """(mission name, t0, t1) of each mission's last ZOOM_S seconds, clipped to its start."""
    return [(m.name, max(m.start, m.end - ZOOM_S), m.end) for m in run.scenario.missions]


def output_errors_figure(plt: Any, runs: Sequence[BagRun], labels: list[str], outs: list[dict[str, Any]],
                         styles: list[tuple[str, str]], path: Path) -> list[str]:
    """Figs. 3-4: per follower rho_d - rho (m) and theta_d - theta (deg) over the flight (left column) and in
    the last ZOOM_S s of each mission (one column each, own y scale); returns the truncation warnings printed."""
    sc = runs[0].scenario
    wins = _windows(runs[0])
    rows = [(f, q) for f in range(len(sc.followers)) for q in range(2)]
    fig, axes = plt.subplots(len(rows), 1 + len(wins), figsize=(4.6 + 2.6 * len(wins), 2.2 * len(rows) + 1.2),
                             squeeze=False, gridspec_kw={"width_ratios": [2.2] + [1.0] * len(wins)})
    ylab = ("$\\rho_d - \\rho$ (m)", "$\\theta_d - \\theta$ (deg)")
    for r, (j, q) in enumerate(rows):
        for c in range(1 + len(wins)):
            ax = axes[r, c]
            for run, lab, o, (col, ls) in zip(runs, labels, outs, styles):
                y = o["rho_err"][:, j] if q == 0 else np.degrees(o["theta_err"][:, j])
                t = run.t[: y.shape[0]]
                if c == 0:
                    ax.plot(t, y, color=col, ls=ls, lw=1.2, label=lab)
                    continue
                _, t0, t1 = wins[c - 1]
                sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
                ax.plot(t[sel], y[sel], color=col, ls=ls, lw=1.2)
            ax.axhline(0.0, color="k", lw=0.5)
            ax.grid(alpha=0.3)
            if c == 0:
                mission_labels(ax, runs[0])
                ax.set_ylabel(f"{sc.followers[j].name}: {ylab[q]}")
            else:
                name, t0, t1 = wins[c - 1]
                ax.set_xlim(t0, t1)
                if r == 0:
                    ax.set_title(f"mission {name}: last {t1 - t0:g} s", fontsize=9.5)
    axes[0, 0].set_title("whole flight", fontsize=9.5)
    for c in range(1 + len(wins)):
        axes[-1, c].set_xlabel("time t (s)")
    handles, labs = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labs, loc="upper right", ncol=min(len(labs), 4), frameon=False, fontsize=9)
    fig.suptitle("Output errors of the followers (Figs. 3-4), with each mission's terminal phase", x=0.01,
                 ha="left", fontsize=11)
    notes = warn_truncated(fig, runs)
    fig.tight_layout(rect=(0, 0.03 * len(notes), 1, 1 - 0.35 / fig.get_figheight()))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return notes


def airframe_summary(run: Any) -> dict[str, dict[str, float]] | None:
    """Per vehicle of a 6-DOF bag (``run.poses``; None for the point mass): altitude band [m], largest bank and
    pitch [deg], largest body rates [deg/s], over the recorded steps."""
    poses = getattr(run, "poses", None)
    if poses is None:
        return None
    out = {}
    for i, name in enumerate(run.names):
        p = poses[:, i]
        ok = np.isfinite(p[:, 0])
        if not ok.any():
            continue
        p = p[ok]
        out[name] = {"altitude_min_m": float(p[:, 0].min()), "altitude_max_m": float(p[:, 0].max()),
                     "bank_max_deg": float(np.degrees(np.abs(p[:, 1]).max())),
                     "pitch_max_deg": float(np.degrees(np.abs(p[:, 2]).max())),
                     "roll_rate_max_degps": float(np.degrees(np.abs(p[:, 4]).max()))}
    return out


def airframe_figure(plt: Any, run: Any, label: str, path: Any) -> None:
    """Bank [deg] and altitude [m] of every aircraft of a 6-DOF bag against time, missions marked."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i, name in enumerate(run.names):
        axes[0].plot(run.t, np.degrees(run.poses[:, i, 1]), lw=1, label=name)
        axes[1].plot(run.t, run.poses[:, i, 0], lw=1, label=name)
    axes[0].set(ylabel="bank (deg, right wing down +)", title=f"Airframes ({run.scenario.truth.aircraft}): {label}")
    axes[1].set(xlabel="t (s)", ylabel="altitude (m)")
    for ax in axes:
        mission_labels(ax, run)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
