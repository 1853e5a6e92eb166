"""Bad input on every topic a follower reads: thousands of invalid messages at a real follower process.

The follower runs in the one-follower harness (``support.faults.harness``): the harness is the
rest of the team, in-process, publishing with the same publishers the fuzz uses. Every fuzzed message is
invalid by construction (``faults.mutate.MALFORMED``), so the follower must refuse and count each one and
fly exactly as without them: its commands are compared bit for bit with ``run_scenario``.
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
from support.faults.mutate import MALFORMED, Fuzzer, template_clock
from support.faults.system import Domain
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
DURATION_S = 12.0
FUZZ_STEPS = 110
"""Steps 0..109 get fuzz; the last 10 are clean so that every bad message is counted before the report."""
PER_STEP = 27
"""Invalid messages per step, spread over the five topics: at most 7 per topic (QoS depth 10), at most 3 on
/clock, which the follower reads but does not wait for, so its queue may hold two steps' worth."""
CAP = np.array([7, 7, 7, 7, 3])



def test_fuzz_every_input_topic_refused_counted_and_flown_through(tmp_path: Path, domain: Domain) -> None:
    sc_path = truncate_scenario(PAPER, DURATION_S, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    others = ("leader", "F2")
    fuzz = Fuzzer(MALFORMED, seed=20261214)
    rng = np.random.default_rng(7)
    sent: Counter[str] = Counter()
    polar = np.array([[100.0, 0.5, -1.0, 0.01], [300.0, 1.0, 0.5, 0.001]])
    topics_ = ("nav", "polar", "intent:leader", "intent:F2", "clock")

    def make(kind: str, k: int):  # a valid message of step k, broken afterwards
        if kind == "nav":
            return lambda: convert.nav_to_msg("F1", k, dt, 30.0, yaw_to_quaternion(0.3))
        if kind == "polar":
            return lambda: convert.polar_to_msg(k, dt, others, polar)
        if kind == "clock":
            return lambda: template_clock(k, dt)
        sender = kind.split(":")[1]
        return lambda: convert.intent_to_msg(sender, k, dt, np.ones((sc.controller.horizon, 2)))

    def before(h: FollowerHarness, k: int) -> None:
        if k >= FUZZ_STEPS:
            return
        pubs = {"nav": h.pub_nav, "polar": h.pub_polar, "clock": h.pub_clock,
                "intent:leader": h.pub_intent["leader"], "intent:F2": h.pub_intent["F2"]}
        counts = rng.multinomial(PER_STEP, [0.2] * 5)
        counts = np.minimum(counts, CAP)
        for kind, n in zip(topics_, counts):
            for _ in range(int(n)):
                pubs[kind].publish(fuzz.break_(kind.split(":")[0], make(kind, k), k, dt))
                sent[kind] += 1

    with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
        res = h.run(before=before)
    ref = run_scenario(sc, "auto")

    total = sum(sent.values())
    assert total >= 2500
    assert len(fuzz.used) == sum(len(v) for v in MALFORMED.values())  # every mutation was exercised
    # refused and counted, one by one, per input, in the report and on /diagnostics
    assert res.report["rejected_by_input"] == dict(sent)
    assert int(res.diag[sc.steps - 1]["rejected_inputs"]) == total
    # it kept flying on its good information only: the very commands of the fault-free in-process run
    u = res.commands[:, 1]
    assert np.all(np.isfinite(u))
    assert np.abs(u).max() <= sc.controller.u_max
    np.testing.assert_array_equal(res.commands, ref.commands)
    assert res.report["steps_solved"] == sc.steps
    assert res.report["solver_failures"] == 0
    print(f"fuzz: {total} invalid messages in {FUZZ_STEPS} steps, by topic {dict(sent)}; mutations "
          f"{dict(sorted(fuzz.used.items()))}; largest |u| {np.abs(u).max():.2f} m/s^2")
