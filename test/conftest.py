"""Shared fixtures: the repository root and the paper scenario."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper() -> Scenario:
    return load_scenario(ROOT / "config" / "scenarios" / "paper.yaml")
