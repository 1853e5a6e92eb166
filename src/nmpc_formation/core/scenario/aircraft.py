"""Where a JSBSim aircraft of ``truth.aircraft`` is: one the jsbsim wheel ships, or a directory of the user's own.

Found without importing jsbsim (a scenario is read also where no FDM flies): the wheel's data lies beside its
package, ``<site-packages>/jsbsim/{aircraft,engine,systems}`` (what ``jsbsim.get_default_root_dir()`` returns).
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path

__all__ = ["AircraftFiles", "find_aircraft", "jsbsim_root", "shipped_aircraft"]


@dataclass(frozen=True)
class AircraftFiles:
    """An aircraft JSBSim can load: ``<aircraft_path>/<model>/<model>.xml``; engines and systems are looked up in
    the aircraft's own Engines/ and Systems/ first, then in the wheel's ``engine_path``, ``systems_path``."""

    model: str
    aircraft_path: Path
    engine_path: Path
    systems_path: Path


def jsbsim_root() -> Path | None:
    """The jsbsim wheel's data directory, None when jsbsim is not installed."""
    spec = importlib.util.find_spec("jsbsim")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


def shipped_aircraft() -> tuple[str, ...]:
    """The aircraft models the wheel ships (each a folder <name>/<name>.xml), sorted; () without jsbsim."""
    root = jsbsim_root()
    if root is None:
        return ()
    return tuple(sorted(p.parent.name for p in (root / "aircraft").glob("*/*.xml") if p.stem == p.parent.name))


def find_aircraft(spec: str, base: Path | None = None) -> AircraftFiles | None:
    """The files of ``spec``: a model name the wheel ships (J3Cub, c172p, ...) or a path (it has a '/' or starts
    with '.' or '~'; relative to ``base``, the scenario file's folder) to a directory <name> holding <name>.xml.
    None when there is no such aircraft (or no jsbsim)."""
    root = jsbsim_root()
    if root is None:
        return None
    if "/" in spec or spec.startswith((".", "~")):
        folder = Path(spec).expanduser()
        if not folder.is_absolute() and base is not None:
            folder = base / folder
        folder = folder.resolve()
        model, aircraft_path = folder.name, folder.parent
    else:
        model, aircraft_path = spec, root / "aircraft"
    if not model or not (aircraft_path / model / f"{model}.xml").is_file():
        return None
    return AircraftFiles(model, aircraft_path, root / "engine", root / "systems")
