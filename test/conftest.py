"""Shared fixtures: the repository root and the paper scenario (paths: ``support.paths``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from nmpc_formation.core.scenario import Scenario, load_scenario
from support.margins import Margins
from support.paths import PAPER, ROOT

# The fault tools (support.faults: rogue, forge, relay, hostile, ...) run as `python -m support.faults.X` in
# processes the tests start; they are test support, not in the installed package, so test/ goes on their path.
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT / "test"), os.environ.get("PYTHONPATH")) if p)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper() -> Scenario:
    return load_scenario(PAPER)


@pytest.fixture()
def margins(request: pytest.FixtureRequest) -> Margins:
    """Closed-loop checks that record their value against their bound (``support.margins``)."""
    return Margins(request.node.nodeid)
