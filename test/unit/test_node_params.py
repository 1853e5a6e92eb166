"""Node parameters: config/ros/<node>.yaml gives every parameter of core.node_params, with its default."""

from __future__ import annotations

import math
from typing import Any

import pytest
import yaml

from nmpc_formation.core.node_params import NODES, Param, table
from support.paths import ROOT


def _file_params(node: str) -> dict[str, Any]:
    doc = yaml.safe_load((ROOT / "config" / "ros" / f"{node}.yaml").read_text(encoding="utf-8"))
    (section,) = doc.values()
    params: dict[str, Any] = section["ros__parameters"]
    return params


def problems(params: tuple[Param, ...], given: dict[str, Any]) -> list[str]:
    """Where a params file and the table disagree, one line each."""
    known = table(params)
    out = [f"{k}: not in the params file" for k in known if k not in given]
    out += [f"{k}: in the params file but not a parameter" for k in given if k not in known]
    for k, v in given.items():
        p = known.get(k)
        if p is None:
            continue
        if p.required:  # the file may set it (the paper scenario) or leave it to -p (a follower's name)
            if type(v) is not type(p.default):
                out.append(f"{k}: {v!r} is not a {type(p.default).__name__}")
        elif type(v) is not type(p.default) or v != p.default:
            out.append(f"{k}: the params file says {v!r}, the table {p.default!r}")
    return out


@pytest.mark.parametrize("node", list(NODES))
def test_params_file_gives_every_parameter_with_the_tables_default(node: str) -> None:
    assert problems(NODES[node], _file_params(node)) == []


def test_the_check_finds_a_missing_an_unknown_and_a_changed_parameter() -> None:
    given = dict(_file_params("follower"))
    given.pop("max_speed_mps")
    given["max_range"] = 1.0
    given["intent_grace_s"] = 2.0
    given["sensor_grace_s"] = 1  # an integer where ROS would then refuse a float
    assert problems(NODES["follower"], given) == [
        "max_speed_mps: not in the params file",
        "max_range: in the params file but not a parameter",
        "intent_grace_s: the params file says 2.0, the table 1.0",
        "sensor_grace_s: the params file says 1, the table 1.0",
    ]


@pytest.mark.parametrize(("node", "name", "good", "bad"), [
    ("follower", "intent_timeout_s", [1e-9, 0.35, 1e6], [0.0, -1.0, math.inf]),
    ("simulator", "deadline_s", [0.0, 2.0], [-1e-9, math.inf]),
    ("leader", "comm_failure_at_s", [0.0, 30.0, math.inf, -1.0], [-0.5, -2.0]),
    ("sensor_emulator", "seed", [-1, 0, 7], [-2]),
])
def test_bounds_of_numbers(node: str, name: str, good: list[float], bad: list[float]) -> None:
    p = table(NODES[node])[name]
    assert p.check is not None
    assert [p.check(v) for v in good] == [True] * len(good)
    assert [p.check(v) for v in bad] == [False] * len(bad)


def test_every_number_says_what_is_allowed_and_every_parameter_what_it_is() -> None:
    for params in NODES.values():
        for p in params:
            assert p.doc, p.name
            assert (p.kind in ("number", "integer")) == bool(p.allowed), p.name


def test_recorder_storages_are_the_sinks() -> None:
    from nmpc_formation.bag.sink import STORAGES

    assert table(NODES["recorder"])["storage"].choices == tuple(STORAGES)
