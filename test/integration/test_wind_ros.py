"""Wind across processes: not flown yet (docs/wind.md, "Not done"), so the simulator node refuses a scenario with
``wind`` in one line, exit 2, before it flies: its sensor emulator would give the followers the ground track as
their own state while the airframes fly relative to the air."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from support.faults.system import Domain

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


def test_the_simulator_node_refuses_a_scenario_with_wind_in_one_line(tmp_path: Path, module_domain: Domain) -> None:
    doc = yaml.safe_load((ROOT / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    doc["wind"] = {"north_mps": -5.0, "turbulence": "light"}
    f = tmp_path / "windy.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    argv = [sys.executable, "-m", "nmpc_formation.ros.simulator_node", "--ros-args", "--params-file",
            str(ROOT / "config" / "ros" / "simulator.yaml"), "-p", f"scenario:={f}"]
    res = subprocess.run(argv, env=module_domain.env, capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert len(lines) == 1 and "without 'wind'" in lines[0] and "in-process only" in lines[0], lines
