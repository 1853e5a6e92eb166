"""Plausible garbage on a follower's sensor topics (issue 10, item 1): current stamps, finite, in-range values
that no flight can produce (a range of 1e-300 m, a range 5 km off the last one 0.1 s before, rates of 1e308,
an own speed of 0 or -1 m/s, a 2 rad turn in one step). Before, about 6 % of such messages passed the
per-message checks and were flown (two collisions in two realtime runs). Now core ``MeasurementGate`` refuses
each: counted per reason, and the follower flies exactly as without them.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.dynamics import relative_polar
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import canonical_states, yaw_to_quaternion
from nmpc_formation.faults.garbage import impossible_nav, impossible_polar
from nmpc_formation.faults.harness import FollowerHarness
from nmpc_formation.faults.system import Domain
from nmpc_formation.ros import convert
from nmpc_formation.ros.orchestrator import truncate_scenario

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
PER_STEP = 5
"""Garbage nav and polar messages per step (each topic; the reader is 10 deep): 50 Hz per topic in 10 Hz steps."""


@pytest.fixture()
def domain():
    d = Domain()
    d.apply()
    yield d
    d.close()


def test_impossible_sensor_values_are_refused_and_change_nothing(tmp_path: Path, domain: Domain) -> None:
    sc_path = truncate_scenario(PAPER, 8.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    ref = run_scenario(sc, "auto")  # the flight the node must fly: its truth gives the true measurements
    rng = np.random.default_rng(10)
    sent: Counter[str] = Counter()
    nav_kinds: Counter[str] = Counter()
    row_kinds: Counter[str] = Counter()

    def after_intents(h: FollowerHarness, k: int) -> None:
        """After /clock and the intents of step k, BEFORE its true sensors: the node would solve at once on an
        accepted pair."""
        if not 3 <= k < sc.steps - 10:
            return
        st = canonical_states(ref.states[k])
        true_polar = relative_polar(st[1], st[[0, 2]])
        for _ in range(PER_STEP):
            v, g, why = impossible_nav(rng, float(st[1, 2]), float(st[1, 3]))
            h.pub_nav.publish(convert.nav_to_msg("F1", k, dt, v, yaw_to_quaternion(g)))
            nav_kinds[why] += 1
            polar, whys = impossible_polar(rng, true_polar)
            h.pub_polar.publish(convert.polar_to_msg(k, dt, ("leader", "F2"), polar))
            row_kinds.update(whys)
            sent["nav"] += 1
            sent["polar"] += 1

    with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
        res = h.run(after_intents=after_intents, step_timeout=8.0)
    rep = res.report
    print("sent", dict(sent), "nav", dict(nav_kinds), "rows", dict(row_kinds))
    print("refused", rep["rejected_by_input"], rep.get("refused_nav_by_reason"), rep["refused_rows_by_reason"])
    print("max |du|", float(np.abs(res.commands - ref.commands).max()), "max |u| F1", float(np.abs(res.commands[:, 1]).max()))
    assert sent == Counter({"nav": 335, "polar": 335})  # steps 3..69
    assert rep["rejected_by_input"] == dict(sent)
    assert rep["refused_nav_by_reason"] == dict(nav_kinds)
    assert rep["refused_rows_by_reason"] == dict(row_kinds)
    last = res.diag[sc.steps - 1]
    assert last["refused_nav"] == "335" and last["refused_rows"] == "670" and last["rejected_inputs"] == "670"
    assert rep["sensor_dropout_steps"] == 0 and rep["solver_failures"] == 0
    np.testing.assert_array_equal(res.commands, ref.commands)
