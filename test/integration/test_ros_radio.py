"""A radio that delays and loses across processes (issue 28): the follower nodes draw the scenario's radio at the
receiver, so lockstep flies the in-process run (values asserted, not timing)."""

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


def test_realtime_flies_the_radio_on_top_of_dds(domain_id: int, tmp_path: Path) -> None:
    """Realtime: each follower judges every intent that came over DDS by the scenario's channel once its latency is
    over on simulated time: the leader's intent it flies is never younger than the latency, and it lost what the
    link model loses (core.radio.Link, the same draws as lockstep and in-process)."""
    from nmpc_formation.core.radio import Link

    doc = read_yaml(str(ROOT / "config" / "scenarios" / "paper.yaml"))
    doc["communication"] = {"failure_at_s": None, "latency_s": 0.5, "loss_probability": 0.3, "intent_max_age_s": 2.0}
    src = tmp_path / "radio.yaml"
    src.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    run_dir = tmp_path / "run"
    res = _run(["--scenario", str(src), "--duration", "10", "--mode", "nmpcf", "--realtime"], domain_id, run_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "lockstep only" not in res.stdout + res.stderr
    sc = load_scenario(run_dir / "scenario.yaml")
    for name in ("F1", "F2"):
        rep = json.loads((run_dir / f"follower_{name}.json").read_text())
        ages = rep["radio_leader_intent_age_s"]
        assert ages["steps"] >= 80 and ages["min"] >= 0.5 - 1e-9 and ages["median"] < 1.0, ages
        link = Link(sc.radio, sc.seed, "leader", name)
        judged = rep["steps_solved"] + rep["skipped_steps"] - 5  # steps 0 .. last - 5 were judged
        expected = sum(link.lost(j) for j in range(judged))
        assert expected >= 15 and abs(rep["radio_intents_lost"]["leader"] - expected) <= 2, (rep, expected)
        assert rep["radio_buffer_overflow"] == 0
