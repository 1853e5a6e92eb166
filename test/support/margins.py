"""Closed-loop assertions that say how far they are from failing: ``Margins`` asserts a value against its bound
and, when ``MARGINS_OUT`` names a file, appends one JSON line per check (test, quantity, value, bound, sense), so
that ``scripts/test_cpu_paths.sh --margins`` can put the values each CPU code path gave side by side."""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["Margins", "margin_table"]


class Margins:
    """One test's checks: ``above(name, value, bound)`` asserts value > bound, ``below`` value < bound."""

    def __init__(self, test_id: str) -> None:
        self.test_id = test_id
        out = os.environ.get("MARGINS_OUT")
        self._out = Path(out) if out else None

    def above(self, name: str, value: float, bound: float, context: object = None) -> None:
        self._record(name, value, bound, "above")
        assert value > bound, f"{name} = {value:.4g}, must be above {bound:g} ({context})"

    def below(self, name: str, value: float, bound: float, context: object = None) -> None:
        self._record(name, value, bound, "below")
        assert value < bound, f"{name} = {value:.4g}, must be below {bound:g} ({context})"

    def _record(self, name: str, value: float, bound: float, sense: str) -> None:
        if self._out is None:
            return
        row = {"test": self.test_id, "name": name, "value": float(value), "bound": float(bound), "sense": sense}
        with self._out.open("a") as f:
            f.write(json.dumps(row) + "\n")


def margin_table(files: dict[str, Path]) -> str:
    """A Markdown table, one row per check: the value on each path (columns in ``files``' order), the spread
    across paths and the smallest margin to the bound (negative: it failed somewhere)."""
    values: dict[tuple[str, str], dict[str, float]] = {}
    bounds: dict[tuple[str, str], tuple[float, str]] = {}
    for path, f in files.items():
        if not f.exists():
            continue
        for line in f.read_text().splitlines():
            r = json.loads(line)
            key = (r["test"].split("::", 1)[-1], r["name"])
            values.setdefault(key, {})[path] = r["value"]
            bounds[key] = (r["bound"], r["sense"])
    head = ["test", "check", "bound", *files, "spread", "margin"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, per_path in values.items():
        bound, sense = bounds[key]
        vals = list(per_path.values())
        margin = (min(vals) - bound) if sense == "above" else (bound - max(vals))
        cells = [key[0], key[1], ("> " if sense == "above" else "< ") + f"{bound:g}",
                 *(f"{per_path[p]:.2f}" if p in per_path else "-" for p in files),
                 f"{max(vals) - min(vals):.2f}", f"{margin:.2f}"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)
