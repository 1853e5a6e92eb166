"""Sensing as it is across processes (issue 28, item 2): the sensor emulator node stamps each polar message with its
capture time and delays it by ``sensors.latency_s``, at ``sensors.rate_hz``; the follower nodes key it to the step it
is delivered at and compensate, so lockstep flies the in-process run (values asserted, not timing)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.yaml_io import read_yaml
from nmpc_formation.core.simulator import run_scenario
from support.paths import ROOT
from support.procs import run_formation

pytestmark = pytest.mark.ros



_run = run_formation


def test_lockstep_with_late_slow_range_dependent_sensing_equals_in_process(domain_id: int, tmp_path: Path) -> None:
    doc = read_yaml(str(ROOT / "config" / "scenarios" / "paper_noisy.yaml"))
    doc["sensors"].update({"latency_s": 0.3, "rate_hz": 5.0, "range_noise_ref_m": 70.0})
    src = tmp_path / "sensing.yaml"
    src.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    run_dir = tmp_path / "run"
    res = _run(["--scenario", str(src), "--duration", "30", "--mode", "nmpcf-m"], domain_id, run_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    sc = load_scenario(run_dir / "scenario.yaml")
    assert (sc.sensors.latency_s, sc.sensors.rate_hz, sc.sensors.range_noise_ref) == (0.3, 5.0, 70.0)
    ref = run_scenario(sc, "nmpcf-m")
    rep = np.load(run_dir / "simulator.npz")
    assert np.abs(rep["states"] - ref.states).max() <= 1e-6
    assert np.abs(rep["commands"] - ref.commands).max() <= 1e-9
    off = run_scenario(sc, "nmpcf-m", latency_compensation=False)  # the compensation changed the flight
    assert np.abs(off.commands - ref.commands).max() > 1e-3
    reports = [json.loads(p.read_text()) for p in sorted(run_dir.glob("*.json"))
               if "stale_measurements" in p.read_text()]
    assert len(reports) == 2 and all(r["stale_measurements"] == 0 for r in reports)  # lockstep: every stamp in order
