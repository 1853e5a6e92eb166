"""Loaded scenarios stay what they were: every field (value and type, bit for bit) of every scenario file.

``data/scenarios_loaded.json`` was written by the loader before the schema refactor (issue 11) with
``python test/unit/test_scenario_frozen.py --write``. Regenerate it only when a scenario file or a
default changes on purpose, and say so in the commit.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario, parse_scenario
from support.paths import ROOT

FROZEN = Path(__file__).resolve().parent / "data" / "scenarios_loaded.json"
WAITING = {"thirty_two_followers.yaml": "32 followers: the loader takes MAX_FOLLOWERS = 16 (issue 14 item 1)"}
"""Scenario files the loader refuses today, and why; test_templates checks that it still does."""
FILES = sorted(f for f in (ROOT / "config" / "scenarios").glob("*.yaml") if f.name not in WAITING)


def snap(x: Any) -> Any:
    """x as JSON that keeps every type and every float's bits (repr round-trips)."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"__type__": type(x).__name__,
                **{f.name: snap(getattr(x, f.name)) for f in dataclasses.fields(x)}}
    if isinstance(x, np.ndarray):
        return {"__ndarray__": str(x.dtype), "shape": list(x.shape), "data": [snap(v) for v in x.ravel().tolist()]}
    if isinstance(x, bool) or x is None:
        return x
    if isinstance(x, (int, float, str)):
        return [type(x).__name__, repr(x)]
    if isinstance(x, tuple):
        return {"tuple": [snap(v) for v in x]}
    if isinstance(x, list):
        return {"list": [snap(v) for v in x]}
    if isinstance(x, dict):
        return {"dict": [[snap(k), snap(v)] for k, v in x.items()]}
    msg = f"cannot snapshot {type(x).__name__}"
    raise TypeError(msg)


def _minimal() -> dict[str, Any]:
    """paper.yaml without any key that has a default: the loader's defaults decide."""
    d = yaml.safe_load((ROOT / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    for k in ("name", "description", "seed", "controller", "estimator", "sensors", "communication",
              "truth_substeps", "reference"):
        d.pop(k, None)
    d["leader"].pop("name", None)
    for m in d["missions"]:
        m.pop("name", None)
    d["leader"]["acceleration"] = {"tangential": {"type": "damped_sine"},
                                   "normal": {"type": "constant", "value": 1}}
    return d


def _piecewise() -> dict[str, Any]:
    """paper.yaml with a piecewise-constant leader and integers where numbers are expected."""
    d = copy.deepcopy(_minimal())
    d["leader"]["acceleration"]["tangential"] = {"type": "piecewise_constant", "times_s": [0, 10, 20.5],
                                                 "values": [1, -2.5, 0]}
    d["controller"] = {"dt_s": 0.05, "u_max_g": 3, "p0_diag": [2, 4000], "method": "bb", "tolerance": 1e-6}
    d["sensors"] = {"los_noise_deg": 1, "rates": "estimated", "max_range_m": 5000}
    d["estimator"] = {"type": "paper", "gain": 0.5, "maneuver_tau_s": float("inf")}
    d["communication"] = {"failure_at_s": 30}
    return d


VARIANTS = {"minimal": _minimal, "piecewise": _piecewise}


def loaded() -> dict[str, Any]:
    out = {f.name: snap(load_scenario(f)) for f in FILES}
    out.update({name: snap(parse_scenario(make(), f"<{name}>")) for name, make in VARIANTS.items()})
    for v in out.values():
        v.pop("source")  # the path as given, which depends on the checkout
    return out


def test_frozen_covers_every_scenario_file() -> None:
    frozen = json.loads(FROZEN.read_text(encoding="utf-8"))
    assert sorted(frozen) == sorted([f.name for f in FILES] + list(VARIANTS))


@pytest.mark.parametrize("name", [f.name for f in FILES] + list(VARIANTS))
def test_loaded_scenario_equals_the_pre_refactor_loader(name: str) -> None:
    frozen = json.loads(FROZEN.read_text(encoding="utf-8"))
    assert loaded()[name] == frozen[name]


def test_snapshot_tells_types_and_bits_apart() -> None:
    assert snap(1) != snap(1.0)
    assert snap((1.0,)) != snap([1.0])
    assert snap(0.1 + 0.2) != snap(0.3)


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    FROZEN.write_text(json.dumps(loaded(), indent=1, sort_keys=True) + "\n", encoding="utf-8")
