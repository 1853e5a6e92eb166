"""Bounds on the files of a bag, checked before any of them is read: data files and metadata.yaml must be
regular files (a link to /dev/zero or a FIFO would be read without end or block), metadata.yaml at most
``MAX_METADATA_BYTES``. Every message names the file, its size and the bound, never its content."""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["MAX_METADATA_BYTES", "file_problem", "read_metadata_text"]

MAX_METADATA_BYTES = 16 * 2**20
"""Largest metadata.yaml read [bytes]; a bag of 1000 topics writes about 1 MB."""


def file_problem(path: Path, limit: int | None = None) -> str | None:
    """Why ``path`` (following links) may not be read: not a regular file, or more than ``limit`` bytes."""
    try:
        st = os.stat(path)
    except OSError as exc:
        return f"{path.name} cannot be read ({exc.strerror or type(exc).__name__})"
    if not stat.S_ISREG(st.st_mode):
        return f"{path.name} is not a regular file (a device, FIFO or folder is not read)"
    if limit is not None and st.st_size > limit:
        return f"{path.name} is {st.st_size} bytes, more than the {limit} bytes it may have"
    return None


def read_metadata_text(path: Path) -> str:
    """The text of a metadata.yaml, read at most ``MAX_METADATA_BYTES`` + 1 bytes (OSError, ValueError when it
    is not a regular file, larger or not UTF-8)."""
    why = file_problem(path, MAX_METADATA_BYTES)
    if why is not None:
        raise ValueError(why)
    with path.open("rb") as f:
        data = f.read(MAX_METADATA_BYTES + 1)
    if len(data) > MAX_METADATA_BYTES:
        raise ValueError(f"{path.name} grew past {MAX_METADATA_BYTES} bytes while read")
    return data.decode("utf-8")
