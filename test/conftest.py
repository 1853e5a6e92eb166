"""Shared fixtures: the repository root and the paper scenario (paths: ``support.paths``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.scenario import Scenario, load_scenario
from support.paths import PAPER, ROOT


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper() -> Scenario:
    return load_scenario(PAPER)
