"""config/scenarios/README.md documents the scenario schema: every key with its default, and no other key."""

from __future__ import annotations

from typing import Any

import yaml

from nmpc_formation.core.scenario.schema import REQUIRED, Key, documented_keys
from support.paths import ROOT

README = ROOT / "config" / "scenarios" / "README.md"
HEADER = "| key | meaning | default |"


def _rows(text: str) -> list[tuple[str, str]]:
    """(key, default cell) of each row of the key table (the one whose header is HEADER)."""
    lines = text.splitlines()
    at = lines.index(HEADER) + 2  # past the header and its |---| line
    out = []
    for line in lines[at:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        out.append((cells[0].strip("`"), cells[-1]))
    return out


def _norm(v: Any) -> Any:
    return [_norm(x) for x in v] if isinstance(v, (list, tuple)) else v


def _default_ok(key: Key, cell: str) -> bool:
    if key.default is REQUIRED:
        return cell == "required"
    if key.shown:
        return cell == key.shown
    if not (cell.startswith("`") and cell.endswith("`")):
        return False
    return bool(_norm(yaml.safe_load(cell.strip("`"))) == _norm(key.default))


def problems(text: str) -> list[str]:
    """What the table gets wrong against the schema, one line each."""
    schema = documented_keys()
    rows = _rows(text)
    seen = [k for k, _ in rows]
    out = [f"{k}: not in the README" for k in schema if k not in seen]
    out += [f"{k}: documented twice" for k in sorted({k for k in seen if seen.count(k) > 1})]
    for k, cell in rows:
        if k not in schema:
            out.append(f"{k}: documented but not a key of the schema")
        elif not _default_ok(schema[k], cell):
            want = "required" if schema[k].default is REQUIRED else schema[k].shown or repr(schema[k].default)
            out.append(f"{k}: the README says {cell}, the schema {want}")
    return out


def test_readme_documents_every_schema_key_with_its_default_and_nothing_else() -> None:
    assert problems(README.read_text(encoding="utf-8")) == []


def test_the_check_finds_a_missing_key_a_wrong_default_and_an_unknown_key() -> None:
    text = README.read_text(encoding="utf-8")
    lines = text.splitlines()
    dt = next(i for i, x in enumerate(lines) if x.startswith("| `controller.dt_s` |"))
    mu = next(i for i, x in enumerate(lines) if x.startswith("| `controller.mu` |"))
    lines[mu] = lines[mu].replace("`1.0e+4`", "`1.0e+3`")
    lines[dt] = "| `controller.dt` | sampling time | `0.1` |"
    assert problems("\n".join(lines)) == [
        "controller.dt_s: not in the README",
        "controller.dt: documented but not a key of the schema",
        "controller.mu: the README says `1.0e+3`, the schema 10000.0",
    ]


def test_every_documented_default_is_what_the_loader_fills_in() -> None:
    # the table's defaults are the schema's; the schema's are the core's (read from SolverSettings & co)
    from nmpc_formation.core.scenario import SensorModel
    from nmpc_formation.core.solver import SolverSettings

    keys = documented_keys()
    assert keys["controller.u_max_g"].default * 9.81 == SolverSettings().u_max
    assert keys["controller.horizon_steps"].default == SolverSettings().horizon
    assert keys["sensors.max_range_m"].default == SensorModel().max_range
