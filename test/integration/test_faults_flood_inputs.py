"""A 1 kHz flood on every follower input for 10 s (issue 10, item 4, its last sentences).

Four ``faults.hostile`` processes send, for 8 s of simulated time, 1000 messages per second asked on each input
of each follower: /clock, both followers' nav and polar, the leader's and both followers'
intents (the mix of malformed, contextual, plausible garbage and future stamps; the /clock claims of later
steps capped, see faults/hostile.py; the four reach 800-1100 messages a second per topic here). The issue
measured at ea36c66: realtime followers flew straight for 9 s; in lockstep both were marked silent and never
came back. Measured on this branch before its fixes, the same: a flood writer out-counts the simulator's
/clock within a second, its next-step stamp was believed, and the leader and the followers refused the true
/clock for the rest of the run (lockstep: both followers straight from step 59 to the end, terminal slot errors
97 m and 271 m against 4.8 m and 3.1 m). Required: the system keeps flying its real inputs, the excess is
dropped and counted (sent plus the emulator's minus received_by_input: what DDS dropped, none when a follower
keeps up; the rest refused, per reason).
Lockstep, asserted: every vehicle commanding at the end, each follower's terminal slot error within 80 m
(measured 3-65 m and 2 of 4 runs failing while a silent follower was never waited for again: it answered every
step late, refused as past_step; with the simulator's silent_wait_s for a vehicle that shows signs of life,
5 of 5 runs passed at load 5-8, terminal 2.2-11.6 m against 4.6 m and 3.1 m fault-free). Realtime, where the
followers (~300 messages a second each on this loaded 2-core machine) cannot read 4000 a second, asserted: no
unsafe command, no separation below R_c, and every vehicle
commanding again after the flood (before: never). Figures: RELIABILITY.md section 11.

    scripts/test.sh test/integration/test_faults_flood_inputs.py -s
"""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.launch import reserve_domain
from support.faults.soak import fly
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
FOLLOWERS = ("F1", "F2")
def _flood(start: float, end: float) -> list[str]:
    return [f"{t}:{f}:flood:1000:{start}:{end}" for f in FOLLOWERS for t in ("nav", "polar")] + [
        f"intent:{v}:flood:1000:{start}:{end}" for v in ("leader", *FOLLOWERS)] + [f"clock:*:flood:1000:{start}:{end}"]


FLOOD = _flood(5.0, 15.0)
"""The measurement of RELIABILITY.md section 11: a 20 s flight, the flood from 5 s to 15 s."""


def _fly(tmp_path: Path, timing: str, duration: float, attacks: list[str]) -> dict:
    domain, lock = reserve_domain()
    try:
        f = fly(0, PAPER, duration, timing, "1kHz", tmp_path, domain, seed=5, attacks=attacks, hostiles=4)
    finally:
        lock.close()
    print(timing, {k: f.get(k) for k in ("sent_by_topic", "sent_total", "refused_total", "commands_unsafe",
                                        "max_abs_command", "min_separation_m", "fresh_by_vehicle", "held",
                                        "straight", "terminal_slot_error_m", "terminal_slot_error_fault_free_m",
                                        "wall_s", "followers")})
    assert f["launcher_exit"] == 0 and not f["hang"] and f["crashes"] == 0, (f["tracebacks"], f["traceback_excerpts"])
    assert f["leftover_processes"] == [] and f["attacker_errors"] == 0
    assert f["commands_unsafe"] == 0 and f["min_separation_m"] >= f["r_c_m"]
    assert len(f["sent_by_topic"]) == 8  # a flood on every input
    if min(f["sent_by_topic"].values()) < 1000:
        # The window is simulated time. Unpaced, a quiet machine flies lockstep's 7 s window in about a second of
        # wall time, and four Python attackers then deliver 155-180 messages a topic (clean-clone CI run, 22:55
        # UTC), not a 1 kHz flood: hence --pace 1. Should a flight still be that short, the run above was checked
        # for safety, but what it says of recovery is nothing.
        pytest.skip(f"inconclusive: the attackers sent only {min(f['sent_by_topic'].values())} messages on one "
                    f"topic in the flood window ({timing}, {f['wall_s']} s of wall time): not a 1 kHz flood")
    from nmpc_formation.core.scenario import load_scenario

    genuine = int(round(duration / load_scenario(PAPER).controller.dt)) + 1  # the emulator's nav messages, at most
    for fo in FOLLOWERS:  # what was refused is counted, per input; the rest DDS dropped (sent + genuine - received)
        got = f["followers"][fo]["received_by_input"]
        # every message counted once: no more received than the attackers and the emulator sent (a follower that
        # keeps up with the flood receives all of it: 3438 of 3294 + 201 in a clean-clone run, 2026-12-23)
        assert got["nav"] <= f["sent_by_topic"][f"/{fo}/sensors/nav"] + genuine
        assert f["refusals"][fo]["rejected_by_input"]["nav"] >= 0.5 * got["nav"]
    return f


def test_lockstep_flies_on_through_a_1khz_flood_on_every_follower_input(tmp_path: Path) -> None:
    import numpy as np

    # paced at real time (--pace 1): the flood's 7 s of simulated time last 7 s of wall time, as in the issue
    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.core.simulator import run_scenario

    f = _fly(tmp_path, "lockstep", 15.0, _flood(4.0, 11.0))  # (faults.soak.fly paces lockstep: --pace 1)
    rep = np.load(tmp_path / "run" / "simulator.npz")
    src = rep["command_source"]
    assert (src[-20:] == 0).all()  # every vehicle commands again (before: both followers straight to the end)
    for fo in FOLLOWERS:  # before: 97 m and 271 m (fault-free 4.8 m, 3.1 m); measured now 3-65 m
        assert f["terminal_slot_error_m"][fo] <= 80.0
    # Issue 25: "1 held command and 64.74 m where the flight is documented to be unchanged". The leader's and the
    # followers' /clock readers were 10 deep, shared with the flood's writers: a 1 kHz flood pushed the
    # simulator's /clock of a step out before it was read (measured at ab89104: the leader never flew step 47,
    # held; F1 answered step 48 after the 5 s timeout, past_step, held). Now 500 deep (qos.CLOCK_READER).
    held = {str(n): [int(k) for k in np.nonzero(src[:, i])[0]] for i, n in enumerate(rep["names"])}
    assert f["held"] == 0 and f["straight"] == 0 and (src == 0).all(), held
    sc = load_scenario(tmp_path / "scenario.yaml")
    genuine = {"nav": sc.steps + 1, "polar": sc.steps + 1, "intent": sc.steps}  # what the true writers sent
    lost = {}
    for fo in FOLLOWERS:  # no flood message taken for a true one: a follower uses at most what the true writers sent
        rep_f = f["followers"][fo]
        used = {k: n - f["refusals"][fo]["rejected_by_input"].get(k, 0) for k, n in rep_f["received_by_input"].items()}
        for k, n in used.items():
            assert n <= genuine[k.split(":")[0]], (fo, used)
        lost[fo] = {k: genuine[k.split(":")[0]] - n for k, n in used.items() if n < genuine[k.split(":")[0]]}
    print("true messages not used (DDS dropped them from a full reader queue)", lost)
    if not any(lost.values()):  # every true message read and used: the flight is the in-process one, bit for bit
        ref = run_scenario(sc, "auto")
        np.testing.assert_array_equal(rep["commands"], ref.commands)
        np.testing.assert_array_equal(rep["states"], ref.states)
    else:  # a follower that reads less than the flood brings (CPU) loses true samples with the false ones, never a
        # held command (asserted above): a lost nav or polar is a sensor dropout (docs/security.md); a lost intent is
        # a step flown without it, its link logged lost and back (CI, 2026-12-24: F1 lost 3 of the leader's intents
        # and 3 of F2's from its 500-deep intent reader, F2 3 and 2)
        for fo in FOLLOWERS:
            for k, n in lost[fo].items():
                if not k.startswith("intent:"):
                    continue
                sender = k.split(":", 1)[1]
                without = _steps_without(f["followers"][fo]["switches"], sender, sc.steps)
                # each lost intent is a step flown without one (a follower's last intent is never wanted: one less)
                assert without >= n - (0 if sender == "leader" else 1), (fo, sender, n, without)
                assert [e["state"] for e in f["followers"][fo]["switches"] if e.get("link") == sender][-1:] in (
                    [], ["up"]), (fo, sender)  # and the link came back


def _steps_without(switches: list[dict], sender: str, steps: int) -> int:
    """Steps flown without ``sender``'s intent, from a follower's link switches (lost at step a, back at b)."""
    n, since = 0, None
    for e in switches:
        if e.get("link") == sender:
            if e["state"] == "lost" and since is None:
                since = e["step"]
            elif e["state"] == "up" and since is not None:
                n, since = n + e["step"] - since, None
    return n + (steps - since if since is not None else 0)


def test_realtime_commands_again_after_a_1khz_flood_on_every_follower_input(tmp_path: Path) -> None:
    import numpy as np

    _fly(tmp_path, "realtime", 20.0, _flood(4.0, 12.0))
    src = np.load(tmp_path / "run" / "simulator.npz")["command_source"]
    fresh_last_2s = (src[-20:] == 0).sum(axis=0)
    print("fresh commands in the last 2 s per vehicle", fresh_last_2s)
    assert (fresh_last_2s >= 10).all()  # before: the followers never commanded again (0 of 20)
