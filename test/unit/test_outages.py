"""Spells without guidance (core.metrics.outages) and the slot-error series they are judged by."""

from __future__ import annotations

import numpy as np
import pytest

from nmpc_formation.core.metrics import mission_metrics, outages, slot_errors
from nmpc_formation.core.scenario import Scenario
from nmpc_formation.core.simulator import run_scenario


@pytest.fixture(scope="module")
def run(paper: Scenario):  # type: ignore[no-untyped-def]
    return run_scenario(paper, "nmpcf")


def test_slot_errors_at_mission_ends_are_the_tables_slot_errors(paper: Scenario, run) -> None:  # type: ignore[no-untyped-def]
    errs = slot_errors(paper, run.states)
    assert errs.shape == (paper.steps + 1, len(paper.followers))
    for m in mission_metrics(paper, run.states, run.commands):
        ke = int(round(m["end_s"] / paper.controller.dt))
        for i, f in enumerate(paper.followers):
            assert errs[ke, i] == pytest.approx(m["followers"][f.name]["terminal_slot_error_m"], abs=1e-9)
    assert errs[0].min() > 50.0  # Table 2 starts far from the mission-I slots


def test_outage_spells_held_then_straight_and_the_rejoin(paper: Scenario, run) -> None:  # type: ignore[no-untyped-def]
    dt = paper.controller.dt
    src = np.zeros((paper.steps, len(paper.names)), dtype=np.int8)
    f1 = paper.names.index("F1")
    src[500:505, f1] = 1  # killed at t = 50 s: held 0.5 s ...
    src[505:540, f1] = 2  # ... then straight until t = 54 s
    src[700, 0] = 1  # one late leader command: not a spell
    src[900:910, 0] = 1  # a held second of the leader: a spell (>= min_s), no slot for the leader
    src[1400:, f1] = 2  # F1 gone for good at t = 140 s
    got = outages(paper, run.states, src, slot_tol_m=3.0)
    assert [(o["vehicle"], o["start_s"], o["end_s"]) for o in got] == [
        ("leader", pytest.approx(90.0), pytest.approx(91.0)), ("F1", pytest.approx(50.0), pytest.approx(54.0)),
        ("F1", pytest.approx(140.0), None)]
    lead, first, last = got
    assert "back_in_slot_s" not in lead and lead["held_s"] == pytest.approx(1.0) and lead["straight_s"] == 0.0
    assert first["held_s"] == pytest.approx(0.5) and first["straight_s"] == pytest.approx(3.5)
    err = slot_errors(paper, run.states)[540:, f1 - 1]
    assert first["back_in_slot_s"] == pytest.approx(54.0 + np.argmax(err <= 3.0) * dt)
    assert last["back_in_slot_s"] is None and last["straight_s"] == pytest.approx(10.0)
    loose = outages(paper, run.states, src, slot_tol_m=1e9)[1]
    assert loose["back_in_slot_s"] == pytest.approx(54.0)
    assert outages(paper, run.states, np.zeros_like(src)) == []
