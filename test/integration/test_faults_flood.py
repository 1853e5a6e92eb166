"""A flood of invalid intents must not push out the true ones.

A rogue process sends 4000 wild intents on /leader/intent as fast as it can (asked for 2000/s). Every intent
reader keeps the last 10 samples of the topic, whoever wrote them (KEEP_LAST 10, keyless topic), so the flood
could evict the leader's own intents before the follower took them. Measured before the fix
(RELIABILITY.md, item 5): only 895 of the 4000 reached the follower's callback (and were refused), the
leader's intent of steps 1-4 was lost, the follower switched to NMPCF-M for them and its commands were
off by up to 2.85 m/s^2. Required: the flight of the fault-free run. Run:
    .venv/bin/python -m pytest -q -s -p no:cacheprovider test/integration/test_faults_flood.py
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.harness import FollowerHarness
from support.faults.system import Domain, python_module
from support.paths import ROOT


def test_flood_of_wild_intents_does_not_change_the_flight(tmp_path: Path) -> None:
    d = Domain()
    d.apply()
    try:
        sc_path = truncate_scenario(str(ROOT / "config" / "scenarios" / "paper.yaml"), 12.0, tmp_path / "s.yaml")
        sc = load_scenario(sc_path)
        # The flood costs wall time, not the rule under test: on a loaded CI machine (four attacker processes
        # beside it) the follower's 1 s intent grace fired once at step 77. An evicted intent never comes, so a
        # 5 s grace still loses the link and fails the comparison; it only stops the machine's load doing it.
        with FollowerHarness(sc_path, "F1", tmp_path, d.env, params={"intent_grace_s": "5.0"}) as h:
            rogue = subprocess.Popen(python_module("support.faults.rogue", "--scenario", sc_path, "--mode",
                                                   "wild", "--count", "4000", "--rate", "2000"),
                                     env=d.env, stdout=subprocess.PIPE, text=True)
            res = h.run()
            sent = json.loads(rogue.communicate(timeout=120)[0].strip().splitlines()[-1])["sent"]
    finally:
        d.close()
    print("sent", sent, "refused", res.report["rejected_by_input"], "switches", res.report["switches"][:4])
    np.testing.assert_array_equal(res.commands, run_scenario(sc, "auto").commands)
