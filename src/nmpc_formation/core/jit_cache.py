"""numba's on-disk cache, keyed by the source of every compiled module of the core.

numba (0.6x) checks a cached function against its own file's timestamp only. A compiled function that calls
functions of another module (``lbfgs.solve_lbfgs`` calls ``kernels``, ``kernels`` calls ``dynamics``) embeds their
code when it is compiled, so after an edit of ``kernels.py`` alone the solver kept loading the old kernels from
``__pycache__`` (measured on 2026-12-24: a J3Cub flight with the airframe lag ended mission I 8.92 m off with the
stale cache and 11.40 m off with a fresh one, for three hours of runs). ``configure()`` points numba at a cache
directory named by a digest of every module that numba compiles here, so that any edit of any of them starts a
fresh cache, and an unchanged tree reuses its cache across processes as before.

It runs when ``nmpc_formation.core`` is imported, before any of its modules defines a compiled function (numba
picks a function's cache directory at decoration time).
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["JIT_MODULES", "source_digest", "cache_dir_for", "configure"]

_CORE = Path(__file__).resolve().parent
JIT_MODULES = ("dynamics", "kernels", "lbfgs", "offset_free", "reach", "safety_filter", "track_kernels")
"""The core's modules with numba-compiled functions (``cache=True``); a test checks the list against the files."""


def source_digest(files: Sequence[Path]) -> str:
    """16 hex digits of SHA-256 over the files' names and bytes, in the order given."""
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_dir_for(files: Sequence[Path], base: Path) -> Path:
    """The cache directory of these sources under ``base``: ``base/numba-<digest>``."""
    return base / f"numba-{source_digest(files)}"


def _writable(d: Path) -> bool:
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(d, os.W_OK)


def configure() -> Path | None:
    """Set numba's cache directory for this process (once; returns it, None if no directory is writable).

    Base: ``$NUMBA_CACHE_DIR`` if the user set one, else the core's ``__pycache__``, else
    ``$XDG_CACHE_HOME/nmpc_formation`` (``~/.cache``) for a read-only install."""
    user = os.environ.get("NMPC_FORMATION_USER_NUMBA_CACHE_DIR", os.environ.get("NUMBA_CACHE_DIR", ""))
    os.environ["NMPC_FORMATION_USER_NUMBA_CACHE_DIR"] = user  # what the user set, for child processes
    files = [_CORE / f"{m}.py" for m in JIT_MODULES]
    xdg = Path(os.environ.get("XDG_CACHE_HOME", str(Path.home() / ".cache"))) / "nmpc_formation"
    bases = [Path(user)] if user else [_CORE / "__pycache__", xdg]
    for base in bases:
        d = cache_dir_for(files, base)
        if _writable(d):
            os.environ["NUMBA_CACHE_DIR"] = str(d)  # read when numba is imported (and by child processes)
            if "numba" in sys.modules:  # imported already: its config has read the environment
                from numba.core import config

                config.CACHE_DIR = str(d)  # type: ignore[attr-defined]
            return d
    return None
