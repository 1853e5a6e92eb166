"""WIP (not collected: outside test/): bad parameter values no node refuses in one line yet.

Same requirement as test/integration/test_faults_config.py. Fails today (RELIABILITY.md, item 6):
* simulator and follower accept a report_path they cannot write (they fail at the end of the run);
* the recorder's typed parameters (topics, exclude, overwrite, depth, discovery_period_s, announce_ready,
  storage) raise rclpy's InvalidParameterTypeException on a wrong type: a traceback, not one line;
* the recorder's depth < 1 / discovery_period_s <= 0 line does not show the value; a path it cannot create does not
  name the parameter.
Run: .venv/bin/python -m pytest -q -p no:cacheprovider wip/test_faults_config_WIP.py
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest
import rclpy

from nmpc_formation.faults.system import Domain

ROOT = Path(__file__).resolve().parents[1]
GAPS = [
    ("simulator", "simulator_node", "SimulatorNode", "report_path", "/proc/nonexistent_dir/report.npz"),
    ("follower", "follower_node", "FollowerNode", "report_path", "/proc/nonexistent_dir/F1.json"),
]


@pytest.fixture(scope="module")
def domain():
    d = Domain()
    d.apply()
    yield d
    d.close()


@pytest.mark.parametrize(("node", "module", "cls", "key", "value"), GAPS)
def test_refused_in_one_line(node, module, cls, key, value, domain, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from nmpc_formation.bag.errors import BagError
    from nmpc_formation.core.errors import FormationError
    monkeypatch.chdir(ROOT)
    args = ["node", "--ros-args", "--params-file", str(ROOT / "config" / "ros" / f"{node}.yaml")]
    if node == "follower":
        args += ["-p", "name:=F1"]
    if node == "recorder" and key != "path":
        args += ["-p", f"path:={tmp_path / 'bag'}"]
    args += ["-p", f"{key}:={value}"]
    rclpy.init(args=args)
    built, err = None, None
    try:
        built = getattr(importlib.import_module(f"nmpc_formation.ros.{module}"), cls)()
    except Exception as exc:  # noqa: BLE001
        err = exc
    finally:
        if built is not None:
            built.destroy_node()
        rclpy.try_shutdown()
    assert err is not None, f"{node}: '{key}' = {value} accepted"
    assert isinstance(err, (FormationError, BagError)), f"{type(err).__name__}: {err}"
    assert f"'{key}'" in str(err) and value.strip("'") in str(err), str(err)
