"""WIP (not collected: outside test/): NMPCF-M (no radio) with the noisy sensors of paper_noisy.yaml.

Fails today: the Eq. 29-31 estimate is a random walk driven by differentiated noise (each step adds the
prediction error / dt to the previous estimate) and sits at the 3 g clamp; over seeds 0-4 the team comes
to 27.2-36.3 m (seeds 0 and 3 below R_c = 30 m), terminal range errors up to 247 m (RELIABILITY.md,
item 1). Blending the update (estimate += 0.2 * (Eq. 30 - estimate)) gave 48.5-57.7 m and <= 7.9 m.
Run: .venv/bin/python -m pytest -q -p no:cacheprovider wip/test_noisy_nmpcf_m_WIP.py
"""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario

NOISY = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_noisy.yaml"


@pytest.mark.parametrize("seed", range(5))
def test_nmpcf_m_noisy_keeps_separation(seed: int) -> None:
    sc = load_scenario(NOISY)
    s = run_scenario(sc, "nmpcf-m", seed=seed)
    mm = mission_metrics(sc, s.states, s.commands)
    assert min(m["team_min_distance_m"] for m in mm) > sc.controller.collision_radius
    assert max(f["terminal_range_error_m"] for m in mm for f in m["followers"].values()) < 10.0
