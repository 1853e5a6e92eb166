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
from nmpc_formation.launch import truncate_scenario
from nmpc_formation.ros import convert
from support.faults.garbage import impossible_nav, impossible_polar
from support.faults.harness import FollowerHarness
from support.faults.system import Domain
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
STEPS = 67
"""Steps 3..69 of the 80 get garbage; the last 10 are clean so that every bad message is counted before the report."""



@pytest.mark.parametrize("per_step", [5, 20])
def test_impossible_sensor_values_are_refused_and_change_nothing(tmp_path: Path, domain: Domain, per_step: int) -> None:
    """``per_step`` garbage nav and polar messages per step: 5, and 20 (a flood of 20x the sensor rate, which the
    sensor readers, 100 deep, must hold with the true sample of the step; they were 10 deep)."""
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
        for _ in range(per_step):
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
    n = STEPS * per_step
    assert sent == Counter({"nav": n, "polar": n})  # steps 3..69
    assert rep["rejected_by_input"] == dict(sent)
    assert rep["received_by_input"]["nav"] == n + sc.steps and rep["received_by_input"]["polar"] == n + sc.steps
    assert rep["refused_nav_by_reason"] == dict(nav_kinds)
    assert rep["refused_rows_by_reason"] == dict(row_kinds)
    last = res.diag[sc.steps - 1]
    assert last["refused_nav"] == str(n) and last["refused_rows"] == str(2 * n) and last["rejected_inputs"] == str(2 * n)
    assert rep["sensor_dropout_steps"] == 0 and rep["solver_failures"] == 0
    np.testing.assert_array_equal(res.commands, ref.commands)


def test_random_plausible_garbage_in_realtime_no_collision(tmp_path: Path, domain: Domain) -> None:
    """The attack of issue 10 item 1 on the whole team in realtime: a rogue per follower sends 2000 random
    finite, in-range sensor messages at 200 Hz (nav and polar in turn: 10x each topic's rate, for 10 s from
    t = 5 s; ranges down to 1e-300 m, rates up to 1e308, own speeds 0 or -1 m/s). Before: a collision in 2 of 2
    runs at 100 Hz (28.1 m, 24.9 m; R_c 30 m). What must hold whatever the timing: no collision, every applied
    command finite and within u_max per axis (steps solved and what was received are printed)."""
    import json
    import subprocess

    from support.faults.system import FormationRun, python_module
    sc_path = truncate_scenario(PAPER, 30.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    run = FormationRun(sc_path, tmp_path, domain.env, timing="realtime")
    rogues: list[subprocess.Popen[str]] = []
    try:
        run.start()
        for i, f in enumerate(("F1", "F2")):
            rogues.append(subprocess.Popen(
                python_module("support.faults.rogue", "--scenario", sc_path, "--vehicle", f, "--mode", "sensors",
                              "--count", "2000", "--rate", "200", "--after-step", "50", "--wait-s", "60",
                              "--seed", str(i + 1)),
                env=domain.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT)))
        code = run.wait(150.0)
        outs = [json.loads(p.communicate(timeout=60.0)[0].strip().splitlines()[-1]) for p in rogues]
        run.wait_reports()
    finally:
        for p in rogues:
            if p.poll() is None:
                p.kill()
                p.wait()
        run.stop()
    assert code == 0, run.logs()
    rep = run.report()
    pos = rep.states[:, :, :2]
    sep = min(float(np.hypot(*(pos[:, i] - pos[:, j]).T).min()) for i in range(3) for j in range(i + 1, 3))
    for f, o in zip(("F1", "F2"), outs):
        r = rep.followers[f]
        print(f, "sent", o["sent"], "received", r["received_by_input"], "refused", r["rejected_by_input"],
              r["refused_nav_by_reason"], r["refused_rows_by_reason"], "solved", r["steps_solved"],
              "skipped", r["skipped_steps"])
    print("min separation", sep, "held", int((rep.source == 1).sum()), "straight", int((rep.source == 2).sum()),
          "max |u|", float(np.abs(rep.commands).max()))
    assert [o["sent"] for o in outs] == [2000, 2000]
    assert sep >= sc.controller.collision_radius
    assert np.all(np.isfinite(rep.commands)) and np.abs(rep.commands).max() <= sc.controller.u_max
