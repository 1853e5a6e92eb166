"""The package's layers import only downward (issue 11): parsed from every module's imports, no import run.

    core        <- nothing else of the package
    interfaces  <- core
    ros, bag    <- core, interfaces (not each other)
    launch      <- core, interfaces, ros, bag (process supervision, node commands, the launcher)
    campaign    <- core (Monte Carlo on Dask)
    cli         <- anything below it (nothing imports cli: only entry points run it)

The fault tools are test support (test/support/faults), outside the package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from support.paths import ROOT

PKG = ROOT / "src" / "nmpc_formation"
NAME = "nmpc_formation"

ALLOWED = {
    "core": {"core"},
    "interfaces": {"core", "interfaces"},
    "ros": {"core", "interfaces", "ros"},
    "bag": {"core", "interfaces", "bag"},
    "campaign": {"core", "campaign"},
    "cli": {"core", "interfaces", "ros", "bag", "launch", "campaign", "cli"},
    "launch": {"core", "interfaces", "ros", "bag", "launch"},
}

KNOWN_DEBT: dict[tuple[str, str], str] = {}
"""(importing module, imported module) pairs that break the layering today, each with why; keep it short."""


def _modules() -> dict[str, Path]:
    return {".".join(p.relative_to(PKG).with_suffix("").parts): p for p in sorted(PKG.rglob("*.py"))}


def _imports(mod: str, path: Path) -> set[str]:
    """Package modules (dotted, without 'nmpc_formation.') that ``mod`` imports anywhere, lazily or not."""
    pkg = mod.split(".")[:-1]  # the package a relative import starts from ('a.b.__init__' -> a.b as well)
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name[len(NAME) + 1:] for a in node.names if a.name.startswith(NAME + ".")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith(NAME + "."):
                target = node.module[len(NAME) + 1:]
            else:
                continue
            # 'from . import topics' names submodules: count each name that is one
            subs = [f"{target}.{a.name}" if target else a.name for a in node.names]
            known = _modules()
            hits = [s for s in subs if s in known or f"{s}.__init__" in known]
            out |= set(hits) if hits else {target}
    return {m for m in out if m}


def _layer(mod: str) -> str:
    return mod.split(".")[0]


def _violations() -> dict[tuple[str, str], str]:
    bad: dict[tuple[str, str], str] = {}
    for mod, path in _modules().items():
        layer = _layer(mod)
        if layer not in ALLOWED:
            continue  # the package's own __init__
        for imp in _imports(mod, path):
            target = imp.removesuffix(".__init__")
            if _layer(target) not in ALLOWED[layer]:
                bad[(mod.removesuffix(".__init__"), target)] = f"{layer} may not import {_layer(target)}"
    return bad


def test_every_layer_is_known() -> None:
    layers = {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert layers <= set(ALLOWED), f"new subpackage(s) {sorted(layers - set(ALLOWED))}: give them a row in ALLOWED"


def test_imports_only_go_down() -> None:
    bad = {pair: why for pair, why in _violations().items() if pair not in KNOWN_DEBT}
    assert not bad, "imports against the layering: " + "; ".join(f"{a} -> {b} ({w})" for (a, b), w in bad.items())


def test_known_debt_is_still_debt() -> None:
    """An entry that no longer breaks the layering must leave KNOWN_DEBT (it cannot hide a new one)."""
    stale = set(KNOWN_DEBT) - set(_violations())
    assert not stale, f"paid off, remove from KNOWN_DEBT: {sorted(stale)}"


@pytest.mark.parametrize(("mod", "src", "want"), [
    ("ros.x", "from ..bag.reader import BagReader\n", {"bag.reader"}),
    ("ros.x", "from . import convert, qos\n", {"ros.convert", "ros.qos"}),
    ("bag.x", "def f():\n    from ..ros import qos\n", {"ros.qos"}),
    ("cli.x", "import nmpc_formation.core.solver\n", {"core.solver"}),
    ("core.x", "import numpy\nfrom numpy.typing import NDArray\n", set()),
])
def test_the_parser_sees_every_import_form(tmp_path: Path, mod: str, src: str, want: set[str]) -> None:
    p = tmp_path / "x.py"
    p.write_text(src, encoding="utf-8")
    assert _imports(mod, p) == want
