"""A radio that delays and loses across processes (issue 28): the follower nodes draw the scenario's radio at the
receiver, so lockstep flies the in-process run (values asserted, not timing)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.yaml_io import read_yaml
from nmpc_formation.core.simulator import run_scenario
from support.paths import ROOT

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")


def _run(args: list[str], dom: int, run_dir: Path, timeout: float = 240.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(dom), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run([RUN, "--domain-id", str(dom), "--log-dir", str(run_dir), *args], env=env,
                          capture_output=True, text=True, timeout=timeout, cwd=str(ROOT))


def test_lockstep_with_a_late_bursty_radio_equals_in_process(domain_id: int, tmp_path: Path) -> None:
    doc = read_yaml(str(ROOT / "config" / "scenarios" / "paper.yaml"))
    doc["communication"] = {"failure_at_s": None, "latency_s": 0.3, "loss_probability": 0.1,
                            "intent_max_age_s": 0.6, "intent_fade_s": 0.3,
                            "burst": {"p_good_to_bad": 0.05, "p_bad_to_good": 0.2, "loss_bad": 1.0}}
    src = tmp_path / "radio.yaml"
    src.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    run_dir = tmp_path / "run"
    res = _run(["--scenario", str(src), "--duration", "30", "--mode", "auto"], domain_id, run_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(run_dir / "scenario.yaml")
    assert sc.radio.latency_s == 0.3 and sc.radio.burst is not None
    ref = run_scenario(sc, "auto")
    assert 0.2 < ref.intent_used.mean() < 0.95  # the radio did drop the leader's intent past the age bound
    rep = np.load(run_dir / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert np.abs(rep["commands"] - ref.commands).max() <= 1e-9
