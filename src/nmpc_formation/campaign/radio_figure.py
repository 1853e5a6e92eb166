"""A radio sweep's figure and table: per mode, the terminal error p90 and the runs below R_c against the radio's
latency and against its loss, from a campaign's rows (issue 28: at what latency / loss does the estimate beat the
intent?)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .spec import Campaign, apply_axes

__all__ = ["RadioPoint", "radio_settings", "radio_markdown", "radio_figure"]

RadioPoint = dict[str, Any]
"""A variant's radio as flown: ``latency_s``, ``loss`` (the stationary loss rate), ``burst`` (bool),
``max_age_s``."""

_DEFAULT_AGE_S = 1.0  # communication.intent_max_age_s's default (core/scenario/schema.py)


def radio_settings(campaign: Campaign) -> dict[tuple[str, str], RadioPoint]:
    """(scenario name, variant name) -> the radio its runs fly: the ``communication`` block of the scenario document
    with every axis applied. Empty when no two variants of a scenario fly different radios (not a radio sweep)."""
    out: dict[tuple[str, str], RadioPoint] = {}
    for run in campaign.runs:
        if "variant" not in run.config:
            return {}
        key = (str(run.config["scenario"].get("name", "?")), run.config["variant"]["name"])
        if key not in out:
            out[key] = _point(apply_axes(run.config).get("communication") or {})
    scenarios = {s for s, _ in out}
    swept = any(len({tuple(p.items()) for (s, _), p in out.items() if s == name}) > 1 for name in scenarios)
    return out if swept else {}


def _point(comm: Mapping[str, Any]) -> RadioPoint:
    """Latency [s], stationary loss rate (Gilbert-Elliott: pi_b loss_bad + (1 - pi_b) p), burst, age bound [s]."""
    p = float(comm.get("loss_probability") or 0.0)
    burst = comm.get("burst")
    loss = p
    if isinstance(burst, Mapping):  # the schema's defaults for the keys the block leaves out
        gb, bg = float(burst.get("p_good_to_bad", 0.01)), float(burst.get("p_bad_to_good", 0.2))
        pi_b = gb / (gb + bg)
        loss = pi_b * float(burst.get("loss_bad", 1.0)) + (1.0 - pi_b) * p
    return {"latency_s": float(comm.get("latency_s") or 0.0), "loss": loss, "burst": isinstance(burst, Mapping),
            "max_age_s": float(comm.get("intent_max_age_s", _DEFAULT_AGE_S))}


def _axis(p: RadioPoint) -> str:
    """Where a variant sits: 'both' (a perfect radio: x = 0 of either axis), 'latency' (latency alone, the default
    bound), 'loss' (independent loss alone), else 'other' (bursts, another age bound, latency with loss)."""
    plain = not p["burst"] and p["max_age_s"] == _DEFAULT_AGE_S
    if plain and p["latency_s"] == 0.0 and p["loss"] == 0.0:
        return "both"
    if plain and p["loss"] == 0.0:
        return "latency"
    if plain and p["latency_s"] == 0.0:
        return "loss"
    return "other"


def _cells(summary: list[dict[str, Any]], scenario: str) -> dict[tuple[str, str], dict[str, Any]]:
    return {(s["variant"], s["mode"]): s for s in summary if s["scenario"] == scenario and "p90" in s}


def radio_markdown(summary: list[dict[str, Any]], settings: Mapping[tuple[str, str], RadioPoint]) -> str:
    """One line per scenario and variant (grouped by scenario), one column group per mode: terminal
    abs(rho - rho_d) p50 / p90 [m] and runs below R_c (a mode not flown in a variant: '-'); ``summary`` from
    ``summarise``."""
    modes = list(dict.fromkeys(s["mode"] for s in summary))
    head = ["scenario", "radio", "runs a cell"] + [f"{m}: p50 / p90 (m)" for m in modes] + \
        [f"{m}: below R_c" for m in modes] + ["closest (m)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    order = list(dict.fromkeys(s for s, _ in settings))
    for scenario, variant in sorted(settings, key=lambda sv: order.index(sv[0])):  # by scenario, variants in order
        cells = _cells(summary, scenario)
        got = [cells.get((variant, m)) for m in modes]
        flown = [c for c in got if c is not None]
        if not flown:
            continue
        runs = sorted({c["runs"] - c["failed"] for c in flown})
        row = [scenario, variant, "/".join(str(n) for n in runs)]
        row += ["-" if c is None else f"{c['p50']:.2f} / {c['p90']:.2f}" for c in got]
        row += ["-" if c is None else str(c["below_rc"]) for c in got]
        row.append(f"{min(c['min_sep'] for c in flown):.1f}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def radio_figure(summary: list[dict[str, Any]], settings: Mapping[tuple[str, str], RadioPoint], scenario: str,
                 path: Path) -> Path:
    """A 2 x 2 PNG for one scenario: terminal error p90 (top) and runs below R_c (bottom) against latency (left,
    the default age bound) and against the loss rate (right), one line per mode. A mode flown in one variant only
    (nmpcf-m, which flies no intent) is a horizontal line; bursts and other age bounds are hollow points, labelled,
    at their latency and stationary loss rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from .summary import _save

    cells = _cells(summary, scenario)
    variants = [v for s, v in settings if s == scenario]
    modes = list(dict.fromkeys(m for _, m in cells))
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharey="row")
    runs = sorted({c["runs"] - c["failed"] for c in cells.values()})
    labelled: list[list[set[str]]] = [[set(), set()], [set(), set()]]
    for i, m in enumerate(modes):
        flown = [v for v in variants if (v, m) in cells]
        colour = f"C{i}"
        for col, axis, x_of in ((0, "latency", "latency_s"), (1, "loss", "loss")):
            for row, value in ((0, "p90"), (1, "below_rc")):
                ax = axes[row, col]
                if len(flown) == 1:  # the radio does not change it: one cell, drawn across
                    ax.axhline(cells[(flown[0], m)][value], color=colour, ls="--", label=f"{m} ({flown[0]} only)")
                    continue
                line = sorted((settings[(scenario, v)][x_of], cells[(v, m)][value]) for v in flown
                              if _axis(settings[(scenario, v)]) in ("both", axis))
                if line:
                    ax.plot(*zip(*line), "o-", color=colour, label=m)
                for v in flown:
                    p = settings[(scenario, v)]
                    if _axis(p) == "other" and (p["burst"] if axis == "loss" else not p["burst"]):
                        y = cells[(v, m)][value]
                        ax.plot(p[x_of], y, "o", mfc="none", color=colour, ms=9 + 3 * i)
                        if v not in labelled[row][col]:
                            labelled[row][col].add(v)
                            ax.annotate(v, (p[x_of], y), fontsize=7, xytext=(6, 6), textcoords="offset points")
    for col, xlabel in ((0, "radio latency (s), age bound 1 s"), (1, "intents lost (share)")):
        axes[0, col].set(ylabel="terminal abs(rho - rho_d), p90 (m)", ylim=(0.0, None))
        axes[1, col].set(xlabel=xlabel, ylabel=f"runs below R_c (of {'/'.join(str(n) for n in runs)})")
        axes[1, col].yaxis.set_major_locator(MaxNLocator(integer=True))
        axes[1, col].set_ylim(-0.3, max(1.0, max(c["below_rc"] for c in cells.values()) + 0.5))
        for row in (0, 1):
            axes[row, col].grid(alpha=0.3)
        axes[0, col].legend(fontsize=7)
    axes[0, 0].set_title("against latency")
    axes[0, 1].set_title("against loss")
    fig.suptitle(f"{scenario}: the radio, {'/'.join(str(n) for n in runs)} runs a cell")
    return _save(fig, path)
