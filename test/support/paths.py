"""The checkout under test and the files tests read from it: computed once, here."""

from __future__ import annotations

from pathlib import Path

__all__ = ["ROOT", "CONFIG", "SCENARIOS", "PAPER", "SCRIPTS"]

ROOT = Path(__file__).resolve().parents[2]
"""The repository root (the checkout whose src/ is installed into .venv)."""
CONFIG = ROOT / "config"
SCENARIOS = CONFIG / "scenarios"
PAPER = SCENARIOS / "paper.yaml"
"""The paper's scenario (Tables 1-3)."""
SCRIPTS = ROOT / "scripts"
