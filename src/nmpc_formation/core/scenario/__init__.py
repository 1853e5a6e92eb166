"""Scenario files (YAML): vehicles, leader profile, missions, controller and sensor settings, validated.

Every invalid entry is refused with one ``ScenarioError`` naming the file, the key path, the value
and what is allowed. Each key, its bounds and its default are written once, in ``schema.py``; the
schema is documented in ``config/scenarios/README.md`` (a unit test keeps the two equal).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .model import EstimatorModel, G, Intruder, Mission, Pursuit, Scenario, SensorModel, Vehicle
from .parse import parse_scenario
from .schema import (
    MAX_ACCEL,
    MAX_COLLISION_RADIUS_M,
    MAX_DURATION_S,
    MAX_FOLLOWER_STEPS,
    MAX_FOLLOWERS,
    MAX_LIST,
    MAX_POSITION_M,
    MAX_RANGE_M,
    MAX_REFERENCE,
    MAX_SPEED_MPS,
    MAX_STEPS,
    MAX_WEIGHT,
)
from .yaml_io import MAX_FILE_BYTES, read_yaml

__all__ = ["Scenario", "Vehicle", "Intruder", "Pursuit", "Mission", "SensorModel", "EstimatorModel", "load_scenario",
           "parse_scenario", "truncate_document",
           "read_yaml", "G", "MAX_ACCEL", "MAX_COLLISION_RADIUS_M", "MAX_DURATION_S", "MAX_FOLLOWER_STEPS",
           "MAX_FOLLOWERS", "MAX_LIST", "MAX_POSITION_M", "MAX_RANGE_M", "MAX_REFERENCE", "MAX_SPEED_MPS",
           "MAX_STEPS", "MAX_WEIGHT", "MAX_FILE_BYTES"]


def truncate_document(data: dict[str, Any], duration: float) -> None:
    """Cut a scenario document (as read from YAML) to its first ``duration`` seconds, in place: missions that
    start later dropped, the last one ended there, the published reference kept for the missions left."""
    data["duration_s"] = float(duration)
    missions = [m for m in data.get("missions", []) if float(m.get("start_s", 0.0)) < duration]
    if missions:
        missions[-1]["end_s"] = float(duration)
    data["missions"] = missions
    kept = {str(m.get("name")) for m in missions}
    if isinstance(data.get("reference"), dict):
        data["reference"] = {mode: {k: v for k, v in per.items() if str(k) in kept}
                             for mode, per in data["reference"].items() if isinstance(per, dict)}


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file; raises ScenarioError with a one-line message."""
    return parse_scenario(read_yaml(path), str(Path(path)))
