"""Errors of the core library: one class per concern, each message names what and where."""

from __future__ import annotations

__all__ = ["FormationError", "ScenarioError", "MeasurementError", "TruthError", "FLIGHT_FAILED"]

FLIGHT_FAILED = "the flight failed: "
"""How the simulator node's log line of a TruthError starts (the launcher repeats that line on its stdout)."""


class FormationError(Exception):
    """Base class of every error the core raises on purpose."""


class ScenarioError(FormationError, ValueError):
    """A scenario or parameter file is invalid; the message names the key, the value and what is allowed."""


class MeasurementError(FormationError, ValueError):
    """A measurement or intent is unusable (NaN, out of range, wrong shape); the message says which field."""


class TruthError(FormationError):
    """The truth cannot go on: an FDM that does not load or trim, diverges, stalls or hits the ground; the message
    names the vehicle, the time and what happened, in one line. Not a ValueError: the flight itself failed."""
