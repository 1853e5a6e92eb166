"""Bad input a follower can only refuse with its own context (refused and counted since 1f772d6).

Stamps out of order or from the future, absurd but finite ranges, speeds and LOS angles, intents that
are not one horizon long, /clock jumping back or ahead. The requirement (issue 5, item 2) is the same as
for malformed input: each refused and counted, the follower flies exactly as without them
(RELIABILITY.md, item 2). Run it with
    .venv/bin/python -m pytest -q -p no:cacheprovider test/integration/test_faults_contextual.py
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import yaw_to_quaternion
from nmpc_formation.launch import truncate_scenario
from nmpc_formation.ros import convert
from support.faults.harness import FollowerHarness
from support.faults.mutate import CONTEXTUAL, Fuzzer, template_clock
from support.faults.system import Domain
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")



@pytest.mark.parametrize("kind", ["nav", "polar", "intent:leader", "intent:F2", "clock"])
def test_contextual_bad_input_refused(tmp_path: Path, domain: Domain, kind: str) -> None:
    sc_path = truncate_scenario(PAPER, 6.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    fuzz = Fuzzer(CONTEXTUAL, seed=3, max_mutations=1)
    sent: Counter[str] = Counter()
    polar = np.array([[100.0, 0.5, -1.0, 0.01], [300.0, 1.0, 0.5, 0.001]])

    def make(k: int):
        if kind == "nav":
            return lambda: convert.nav_to_msg("F1", k, dt, 30.0, yaw_to_quaternion(0.3))
        if kind == "polar":
            return lambda: convert.polar_to_msg(k, dt, ("leader", "F2"), polar)
        if kind == "clock":
            return lambda: template_clock(k, dt)
        return lambda: convert.intent_to_msg(kind.split(":")[1], k, dt, np.ones((sc.controller.horizon, 2)))

    def before(h: FollowerHarness, k: int) -> None:
        if k < 3 or k >= sc.steps - 10:
            return
        pub = {"nav": h.pub_nav, "polar": h.pub_polar, "clock": h.pub_clock}.get(kind) or h.pub_intent[kind.split(":")[1]]
        for _ in range(2):
            pub.publish(fuzz.break_(kind.split(":")[0], make(k), k, dt))
            sent[kind] += 1

    with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
        res = h.run(before=before, step_timeout=8.0)
    ref = run_scenario(sc, "auto")
    print(kind, dict(fuzz.used), "report", res.report.get("rejected_by_input"), "skipped", res.report.get("skipped_steps"))
    print("max |du|", float(np.abs(res.commands - ref.commands).max()))
    assert res.report["rejected_by_input"] == dict(sent)
    np.testing.assert_array_equal(res.commands, ref.commands)


ROGUE_STEP = 50
"""The step after which the rogue sends its one future-stamped intent (t ~ 5 s)."""


def test_one_future_stamped_intent_does_not_cut_the_radio_link_realtime(tmp_path: Path, domain: Domain) -> None:
    """Realtime: ONE well-formed leader intent stamped 1000 steps ahead, sent at t ~ 5 s by a rogue process.
    The follower keeps only intents not older than its newest (follower_node._on_intent), so every true
    intent after it is dropped: wanted, the link to the leader stays up. The link comes up when the leader's
    first intents arrive: on a quiet machine no switch at all, in a loaded CI run once lost at step 0 and up at step 21
    (DDS discovery); what is asserted is that it was up when the rogue's intent came (step 50) and never switched
    after it."""
    from support.faults.system import FormationRun, python_module
    sc_path = truncate_scenario(PAPER, 15.0, tmp_path / "scenario.yaml")
    run = FormationRun(sc_path, tmp_path, domain.env, timing="realtime",
                       extra_procs=[("rogue", python_module("support.faults.rogue", "--scenario", sc_path,
                                                            "--mode", "plausible", "--count", "1", "--stamp-offset",
                                                            "1000", "--after-step", str(ROGUE_STEP), "--wait-s", "60",
                                                            "--matches", "2"))])
    try:
        run.start()
        code = run.wait(60.0)
        run.wait_reports()
    finally:
        run.stop()
    assert code == 0, run.logs()
    rep = run.report()
    for f in ("F1", "F2"):
        leader_links = [s for s in rep.followers[f]["switches"] if s.get("link") == "leader"]
        print(f, "leader link switches:", leader_links)
        before = [s["state"] for s in leader_links if s["step"] < ROGUE_STEP]
        assert (before or ["up"])[-1] == "up", leader_links  # up when the rogue's intent came (no switch: up throughout)
        assert [s for s in leader_links if s["step"] >= ROGUE_STEP] == [], leader_links  # and never lost after it
