"""Errors of the bag package: one line naming the bag (and the file or topic) and what is wrong."""

from __future__ import annotations

__all__ = ["BagError", "BagContentError"]


class BagError(Exception):
    """A bag is missing, truncated, foreign or cannot be written; the message names the path."""


class BagContentError(BagError, ValueError):
    """A bag opens but lacks what an analysis needs (a topic, the scenario); the message names it."""
