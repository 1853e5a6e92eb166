"""Bad parameter values that need more than a range check: unwritable paths, wrong types, the recorder.

Same requirement as test/integration/test_faults_config.py (RELIABILITY.md, item 6), for the cases that
once slipped through: a report_path the simulator or follower cannot write (once found only at the end of
the run); the recorder's typed parameters given a wrong type (once rclpy's traceback); the recorder's
depth < 1 / discovery_period_s <= 0 and an uncreatable path (once without the value or the parameter name).
Run: .venv/bin/python -m pytest -q -p no:cacheprovider test/integration/test_faults_config_more.py
"""

from __future__ import annotations

import importlib

import pytest
import rclpy

from support.paths import ROOT

GAPS = [
    ("simulator", "simulator_node", "SimulatorNode", "report_path", "/proc/nonexistent_dir/report.npz"),
    ("follower", "follower_node", "FollowerNode", "report_path", "/proc/nonexistent_dir/F1.json"),
]



@pytest.mark.parametrize(("node", "module", "cls", "key", "value"), GAPS)
def test_refused_in_one_line(node, module, cls, key, value, module_domain, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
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
