"""The soak's machinery in CI (issue 10): one lockstep flight of the real launcher, 20 s of the paper scenario,
with ``faults.hostile`` on every topic a node reads (malformed, contextual, plausible garbage, forged /clock and
truth, future stamps at 5 Hz each, and from 6 s to 14 s a flood of 10x each topic's own rate on all of them at
once), asserting what ``scripts/soak.sh`` asserts over >= 10 minutes: no applied command not finite or beyond
u_max on an axis, no separation below R_c, no crash, no hang, no process left, the launcher's exit 0, and every
node's refusals in the final report. (The long run and its figures: RELIABILITY.md section 10.)

    scripts/test.sh test/integration/test_soak.py -s
"""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.interfaces import topics
from nmpc_formation.launch import reserve_domain
from support.faults.soak import flight_attacks, fly, leftover_processes
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
NAMES, FOLLOWERS = ("leader", "F1", "F2"), ("F1", "F2")
EVERY_TOPIC = {topics.CLOCK, topics.DIAGNOSTICS, *(f(v) for v in NAMES for f in (topics.truth, topics.cmd_accel,
                                                                                 topics.intent)),
               *(f(v) for v in FOLLOWERS for f in (topics.nav, topics.polar))}


def test_every_topic_a_node_reads_is_attacked_with_every_kind() -> None:
    attacks = flight_attacks(NAMES, FOLLOWERS, 20.0, "everything")
    kinds = {a.split(":")[2] for a in attacks}
    assert kinds == {"malformed", "contextual", "plausible", "forged_clock", "future", "flood"}
    floods = {":".join(a.split(":")[:2]) for a in attacks if ":flood:" in a}
    assert floods == {f"{t}:{v}" for t in ("truth", "cmd_accel", "intent") for v in NAMES} | {
        f"{t}:{f}" for t in ("nav", "polar") for f in FOLLOWERS} | {"clock:*"}


def test_a_hostile_flight_keeps_every_invariant(tmp_path: Path) -> None:
    domain, lock = reserve_domain()
    try:
        f = fly(0, PAPER, 20.0, "lockstep", "everything", tmp_path, domain, seed=3)
        left = leftover_processes(domain)
    finally:
        lock.close()
    print({k: f[k] for k in ("sent_total", "refused_total", "commands_unsafe", "max_abs_command", "min_separation_m",
                             "crashes", "hang", "leftover_processes", "launcher_exit", "wall_s", "held", "straight",
                             "flood_rate_hz", "followers")})
    print("refused", f["refusals"])
    assert f["launcher_exit"] == 0 and not f["hang"] and f["crashes"] == 0, (f["tracebacks"], f["traceback_excerpts"])
    assert f["leftover_processes"] == [] and left == []
    assert f["steps"] == 200 and f["commands_applied"] == 600
    assert f["commands_unsafe"] == 0 and f["max_abs_command"] <= f["u_max_mps2"]
    assert f["min_separation_m"] >= f["r_c_m"]
    assert set(f["sent_by_topic"]) == EVERY_TOPIC and all(n > 0 for n in f["sent_by_topic"].values())
    assert f["attacker_errors"] == 0
    # every node that reads an attacked topic refused some of it, and the report says which and why
    assert set(f["refusals"]) == {"simulator", "leader", "sensor_emulator", "F1", "F2"}
    assert set(f["refusals"]["simulator"]["commands"]) == set(NAMES)
    assert set(f["refusals"]["sensor_emulator"]["refused_by_input"]) == {f"truth:{v}" for v in NAMES}
    assert set(f["refusals"]["leader"]["refused_by_input"]) == {"clock"}
    for fo in FOLLOWERS:
        assert {"clock", "nav", "polar"} <= set(f["refusals"][fo]["rejected_by_input"])
