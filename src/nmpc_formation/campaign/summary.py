"""A campaign's rows summarised per cell (p50 / p90 / p99 / max, runs below R_c) and plotted."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CELL_COLUMNS", "summarise", "markdown", "plot"]

CELL_COLUMNS = ("scenario", "variant", "noise", "mode", "comm_failure_at_s", "collision_radius_m_axis",
                "followers_axis", "position_sigma_m", "heading_sigma_deg", "duration_s")
"""What makes a cell: every axis of a run but its seed."""


def _cell(row: dict[str, Any]) -> tuple[Any, ...]:
    return tuple(row[c] for c in CELL_COLUMNS)


def _near(row: dict[str, Any]) -> float:
    """The closest any vehicle came to a follower [m] (rows from before that column: the smallest separation,
    the same without intruders)."""
    near = row.get("follower_min_separation_m")
    return float(row["min_separation_m"] if near is None else near)


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One entry per cell, in first-seen order: runs, failed, terminal range error p50/p90/p99/max [m] pooled
    over missions and followers, the smallest separation [m], runs with a follower below R_c, share of solves at the
    cap; with the safety filter on, the flights it changed a command in, its share of steps changed and its
    infeasible steps (and flights with one), and the steps a teammate seen flying harder than its bound was bounded
    at 2 g (``core.teammate_monitor``; and flights with one)."""
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault(_cell(r), []).append(r)
    out = []
    for key, cell in cells.items():
        ok = [r for r in cell if r["status"] == "ok"]
        entry: dict[str, Any] = dict(zip(CELL_COLUMNS, key))
        entry.update(runs=len(cell), failed=len(cell) - len(ok))
        if ok:
            term = np.concatenate([np.asarray(r["terminal_range_m"], dtype=float) for r in ok])
            entry.update(p50=float(np.median(term)), p90=float(np.percentile(term, 90)),
                         p99=float(np.percentile(term, 99)), max=float(term.max()),
                         min_sep=min(_near(r) for r in ok),
                         below_rc=sum(_near(r) < r["collision_radius_m"] for r in ok),
                         cap_share=sum(r["at_cap"] for r in ok) / max(sum(r["solves"] for r in ok), 1),
                         solve_p99_ms=float(np.median([r["solve_ms_p99"] for r in ok])))
            filtered = [r for r in ok if r.get("safety_interventions") is not None]
            if filtered:  # the safety filter on: flights it acted in, steps changed and infeasible over all solves
                solves = max(sum(r["solves"] for r in filtered), 1)
                entry.update(filter_runs=len(filtered),
                             filter_acting=sum(r["safety_interventions"] > 0 for r in filtered),
                             filter_step_share=sum(r["safety_interventions"] for r in filtered) / solves,
                             filter_infeasible=sum(r["safety_infeasible"] for r in filtered),
                             filter_infeasible_runs=sum(r["safety_infeasible"] > 0 for r in filtered),
                             filter_raised=sum(r.get("safety_raised") or 0 for r in filtered),
                             filter_raised_runs=sum((r.get("safety_raised") or 0) > 0 for r in filtered))
            near_leader = [float(r["leader_min_separation_m"]) for r in ok
                           if r.get("leader_min_separation_m") is not None]
            if near_leader:  # the closest any vehicle came to the leader (shown with leader.safety_filter somewhere)
                entry.update(leader_min_sep=min(near_leader))
            guarded = [r for r in ok if r.get("leader_safety_interventions") is not None]
            if guarded:  # leader.safety_filter: its steps changed and infeasible
                entry.update(leader_runs=len(guarded),
                             leader_changed=sum(r["leader_safety_interventions"] for r in guarded),
                             leader_acting=sum(r["leader_safety_interventions"] > 0 for r in guarded),
                             leader_infeasible=sum(r["leader_safety_infeasible"] for r in guarded),
                             leader_infeasible_runs=sum(r["leader_safety_infeasible"] > 0 for r in guarded))
        out.append(entry)
    return out


def markdown(summary: list[dict[str, Any]]) -> str:
    """The summary as a markdown table; axis columns that never vary are left out."""
    varying = [c for c in CELL_COLUMNS if len({str(s[c]) for s in summary}) > 1 or c in ("noise", "mode")]
    head = varying + ["runs", "failed", "terminal p50 (m)", "p90", "p99", "max", "min separation (m)",
                      "runs below R_c", "solves at cap", "solve p99 (ms, median)"]
    safety = any("filter_runs" in s for s in summary)  # columns of the safety filter only when it flew
    raised = any(s.get("filter_raised") for s in summary)  # a teammate bound that the monitor raised somewhere
    if safety:
        head += ["filter acted (flights)", "steps changed", "infeasible steps (flights)"]
        head += ["teammate at 2 g: steps (flights)"] if raised else []
    guarded = any("leader_runs" in s for s in summary)  # leader.safety_filter somewhere
    if guarded:
        head += ["closest to the leader (m)", "leader's filter: steps changed (flights)", "leader infeasible (flights)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summary:
        cells = [str(s[c]) for c in varying] + [str(s["runs"]), str(s["failed"])]
        if "p50" in s:
            cells += [f"{s['p50']:.2f}", f"{s['p90']:.2f}", f"{s['p99']:.2f}", f"{s['max']:.2f}", f"{s['min_sep']:.1f}",
                      str(s["below_rc"]), f"{100 * s['cap_share']:.2f} %", f"{s['solve_p99_ms']:.2f}"]
        else:
            cells += ["-"] * 8
        if safety and "filter_runs" in s:
            cells += [f"{s['filter_acting']} of {s['filter_runs']}", f"{100 * s['filter_step_share']:.3f} %",
                      f"{s['filter_infeasible']} ({s['filter_infeasible_runs']})"]
            cells += [f"{s['filter_raised']} ({s['filter_raised_runs']})"] if raised else []
        elif safety:
            cells += ["off"] * (3 + raised)
        if guarded:
            cells += [f"{s['leader_min_sep']:.1f}" if "leader_min_sep" in s else "-"]
            cells += ([f"{s['leader_changed']} ({s['leader_acting']})",
                       f"{s['leader_infeasible']} ({s['leader_infeasible_runs']})"] if "leader_runs" in s
                      else ["off", "off"])
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], folder: Path, worst_run: Any = None,
         variants: Sequence[str] | None = None, radio: Mapping[tuple[str, str], Any] | None = None) -> list[Path]:
    """PNGs into ``folder``: CDF of the minimum separation per mode, terminal error p90 against range noise per
    mode, with a ``variants`` axis (``variants``: their names in the campaign's order) the terminal error and the
    smallest separation per variant and mode, given ``radio`` (``radio_figure.radio_settings``: a sweep of the radio)
    one ``radio_<scenario>.png`` per scenario (p90 and runs below R_c against latency and loss), and (given
    ``worst_run``, a campaign Run) the map of the run with the smallest separation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return []
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    modes = sorted({r["mode"] for r in ok})
    fig, ax = plt.subplots(figsize=(6, 4))
    for m in modes:
        sep = np.sort([r["min_separation_m"] for r in ok if r["mode"] == m])
        ax.step(sep, np.arange(1, sep.size + 1) / sep.size, where="post", label=m)
    ax.axvline(min(r["collision_radius_m"] for r in ok), color="k", ls="--", lw=1, label="R_c")
    ax.set(xlabel="minimum separation in a flight (m)", ylabel="share of flights", title="Minimum separation")
    ax.legend()
    paths.append(_save(fig, folder / "min_separation_cdf.png"))
    fig, ax = plt.subplots(figsize=(6, 4))
    for m in modes:
        levels = sorted({r["range_noise_m"] for r in ok if r["mode"] == m})
        p90 = [np.percentile(np.concatenate([r["terminal_range_m"] for r in ok
                                             if r["mode"] == m and r["range_noise_m"] == lv]), 90) for lv in levels]
        ax.plot(levels, p90, "o-", label=m)
    ax.set(xlabel="range noise, 1 sigma (m)", ylabel="terminal abs(rho - rho_d), p90 (m)",
           title="Terminal error against noise")
    ax.legend()
    paths.append(_save(fig, folder / "terminal_error_vs_noise.png"))
    names = [v for v in (variants or sorted({str(r["variant"]) for r in ok if r.get("variant")}))
             if any(r.get("variant") == v for r in ok)]
    if names:
        paths.append(_variant_figure(ok, names, modes, folder / "terminal_error_by_variant.png", plt))
    if radio:
        from .radio_figure import radio_figure

        summary = summarise(ok)
        for scenario in dict.fromkeys(sc for sc, _ in radio):
            paths.append(radio_figure(summary, radio, scenario, folder / f"radio_{scenario}.png"))
    if worst_run is not None:
        paths.append(_worst_map(worst_run, folder / "worst_run_map.png", plt))
    return paths


def _variant_figure(ok: list[dict[str, Any]], names: list[str], modes: list[str], path: Path, plt: Any) -> Path:
    """Per variant (x, in the campaign's order) and mode: terminal abs(rho - rho_d) p50 and p90 pooled over missions
    and followers (left) and the smallest separation of the cell with R_c (right); a sweep's figure."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    x = np.arange(len(names))
    for i, m in enumerate(modes):
        cells = [[r for r in ok if r["mode"] == m and r.get("variant") == v] for v in names]
        have = [j for j, c in enumerate(cells) if c]
        if not have:
            continue
        term = [np.concatenate([np.asarray(r["terminal_range_m"], dtype=float) for r in cells[j]]) for j in have]
        colour = f"C{i}"
        ax.plot(x[have], [np.percentile(t, 90) for t in term], "o-", color=colour, label=f"{m} p90")
        ax.plot(x[have], [np.median(t) for t in term], "s--", color=colour, alpha=0.6, label=f"{m} p50")
        bx.plot(x[have], [min(r["min_separation_m"] for r in cells[j]) for j in have], "o-", color=colour, label=m)
    bx.axhline(min(r["collision_radius_m"] for r in ok), color="k", ls="--", lw=1, label="R_c")
    for a, title, ylabel in ((ax, "Terminal error by variant", "terminal abs(rho - rho_d) (m)"),
                             (bx, "Smallest separation by variant", "smallest separation in the cell (m)")):
        a.set_xticks(x, names, rotation=20, ha="right")
        a.set(title=title, ylabel=ylabel)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax.set_yscale("symlog", linthresh=1.0)
    return _save(fig, path)


def _worst_map(run: Any, path: Path, plt: Any) -> Path:
    from ..core.metrics import min_pair_distance
    from ..core.scenario import parse_scenario
    from ..core.simulator import run_scenario
    from .spec import apply_axes

    sc = parse_scenario(apply_axes(run.config), f"worst run {run.key}")
    s = run_scenario(sc, run.config["mode"], seed=int(run.config["seed"]))
    k = int(np.argmin(min_pair_distance(s.states).min(axis=1)))
    fig, ax = plt.subplots(figsize=(7, 6))
    for v, name in enumerate(s.names):
        ax.plot(s.states[:, v, 0], s.states[:, v, 1], lw=1, label=name)
        ax.plot(*s.states[k, v, :2], "kx")
    d = min_pair_distance(s.states)[k].min()
    ax.set(aspect="equal", xlabel="X (m)", ylabel="Y (m)",
           title=f"worst run {run.key}: {d:.1f} m at t = {k * sc.controller.dt:.1f} s (x)")
    ax.legend(fontsize=7)
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
