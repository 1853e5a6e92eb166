"""Errors of the bag package: one line naming the bag (and the file or topic) and what is wrong."""

from __future__ import annotations

__all__ = ["BagError", "BagContentError", "short"]


class BagError(Exception):
    """A bag is missing, truncated, foreign or cannot be written; the message names the path."""


class BagContentError(BagError, ValueError):
    """A bag opens but lacks what an analysis needs (a topic, the scenario); the message names it."""


_NAME_CHARS = 64


def short(text: object, limit: int = _NAME_CHARS) -> str:
    """A name from the bag for one line of output: printable, at most ``limit`` characters."""
    s = "".join(ch if ch.isprintable() else "?" for ch in str(text)[: limit + 1])
    return s if len(s) <= limit else s[: limit - 3] + "..."
