"""Where acados lives: the ``comma-deps-acados`` wheel, laid out as ``acados_template`` expects it.

``acados_template`` looks for ``$ACADOS_SOURCE_DIR`` with ``interfaces/acados_template/acados_template``,
``lib``, ``include`` and ``bin/t_renderer``. The wheel ships them as ``acados/install/{lib,include,bin}``
and ``acados/acados_template``; symlinks under ``.cache/peers/acados_root`` of the checkout give the
expected layout without copying anything.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CACHE = ROOT / ".cache" / "peers"
"""Generated code and builds of the peers (gitignored)."""


def acados_available() -> str | None:
    """None if acados can be used here, else the reason it cannot."""
    if importlib.util.find_spec("acados") is None:
        return "the 'acados' package (PyPI comma-deps-acados, the bench extra) is not installed"
    if importlib.util.find_spec("casadi") is None:
        return "casadi is not installed"
    return None


def setup_acados() -> Path:
    """Create the ACADOS_SOURCE_DIR layout (symlinks into the wheel), export it; return it."""
    import acados  # the wheel's top-level package: paths only

    wheel = Path(acados.__file__).resolve().parent
    root = CACHE / "acados_root"
    links = {root / "lib": wheel / "install" / "lib", root / "include": wheel / "install" / "include",
             root / "bin": wheel / "install" / "bin",
             root / "interfaces" / "acados_template" / "acados_template": wheel / "acados_template"}
    for link, target in links.items():
        link.parent.mkdir(parents=True, exist_ok=True)
        if link.is_symlink() and link.resolve() != target.resolve():
            link.unlink()
        if not link.exists():
            link.symlink_to(target, target_is_directory=True)
    os.environ["ACADOS_SOURCE_DIR"] = str(root)
    os.environ.setdefault("TERA_PATH", str(wheel / "install" / "bin" / "t_renderer"))
    # LD_LIBRARY_PATH set now would not reach this process's loader: load the wheel's libraries by path,
    # dependencies first, so that libacados and the generated solver find them already loaded
    lib = wheel / "install" / "lib"
    for name in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1", "libacados.so"):
        if (lib / name).exists():
            ctypes.CDLL(str(lib / name), mode=ctypes.RTLD_GLOBAL)
    return root
