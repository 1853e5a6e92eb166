"""numba's on-disk cache keyed by the core's compiled sources (core/jit_cache.py): an edit of a module that a
cached function calls into must not be answered from the old cache, as numba's own check (the caller's file
timestamp) answers it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import nmpc_formation.core as core
from nmpc_formation.core.jit_cache import JIT_MODULES, cache_dir_for, source_digest

CALLER = "from numba import njit\nfrom callee import f\n\n\n@njit(cache=True)\ndef g(x):\n    return f(x) + 1.0\n"
RUN = ("import os, sys; sys.path.insert(0, {d!r})\n"
       "from nmpc_formation.core.jit_cache import cache_dir_for\n"
       "from pathlib import Path\n"
       "src = [Path({d!r}) / 'caller.py', Path({d!r}) / 'callee.py']\n"
       "if {keyed}: os.environ['NUMBA_CACHE_DIR'] = str(cache_dir_for(src, Path({d!r}) / 'c'))\n"
       "import caller; print(caller.g(1.0))\n")


def _callee(d: Path, k: float) -> None:
    p = d / "callee.py"
    p.write_text(f"from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return {k!r} * x\n", encoding="utf-8")
    st = p.stat()
    os.utime(p, (st.st_atime + 10.0, st.st_mtime + 10.0))  # a later edit, whatever the clock's resolution


def _run(d: Path, keyed: bool) -> float:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CACHE_DIR", "NMPC_FORMATION_USER"))}
    out = subprocess.run([sys.executable, "-c", RUN.format(d=str(d), keyed=keyed)], env=env, capture_output=True,
                         text=True, timeout=120, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def test_an_edit_of_a_callee_is_answered_from_a_fresh_cache_not_the_callers_old_one(tmp_path: Path) -> None:
    """(numba 0.6x alone, the caller's timestamp unchanged, answers 3.0 again: the old callee from the cache.)"""
    (tmp_path / "caller.py").write_text(CALLER, encoding="utf-8")
    _callee(tmp_path, 2.0)
    assert _run(tmp_path, keyed=True) == 3.0  # compiled and cached
    assert _run(tmp_path, keyed=True) == 3.0  # from the cache
    _callee(tmp_path, 4.0)  # the callee's file changes, the caller's does not
    assert _run(tmp_path, keyed=True) == 5.0
    assert len(list((tmp_path / "c").iterdir())) == 2  # one cache directory per state of the sources


def test_the_core_sets_numbas_cache_to_the_digest_of_every_module_that_compiles() -> None:
    root = Path(core.__file__).parent
    compiled = sorted(p.stem for p in root.glob("*.py") if re.search(r"@njit\([^)]*cache=", p.read_text("utf-8")))
    assert compiled == sorted(JIT_MODULES)  # a new compiled module joins the digest
    files = [root / f"{m}.py" for m in JIT_MODULES]
    from numba.core import config

    assert Path(config.CACHE_DIR).name == f"numba-{source_digest(files)}"
    assert Path(config.CACHE_DIR) == cache_dir_for(files, Path(config.CACHE_DIR).parent)
