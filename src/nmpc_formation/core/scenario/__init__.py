"""Scenario files (YAML): vehicles, leader profile, missions, controller and sensor settings, validated.

Every invalid entry is refused with one ``ScenarioError`` naming the file, the key path, the value
and what is allowed. Each key, its bounds and its default are written once, in ``schema.py``; the
schema is documented in ``config/scenarios/README.md`` (a unit test keeps the two equal).
"""

from __future__ import annotations

from pathlib import Path

from .model import EstimatorModel, G, Mission, Scenario, SensorModel, Vehicle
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

__all__ = ["Scenario", "Vehicle", "Mission", "SensorModel", "EstimatorModel", "load_scenario", "parse_scenario",
           "read_yaml", "G", "MAX_ACCEL", "MAX_COLLISION_RADIUS_M", "MAX_DURATION_S", "MAX_FOLLOWER_STEPS",
           "MAX_FOLLOWERS", "MAX_LIST", "MAX_POSITION_M", "MAX_RANGE_M", "MAX_REFERENCE", "MAX_SPEED_MPS",
           "MAX_STEPS", "MAX_WEIGHT", "MAX_FILE_BYTES"]


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file; raises ScenarioError with a one-line message."""
    return parse_scenario(read_yaml(path), str(Path(path)))
