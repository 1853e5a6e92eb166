"""setup.py for colcon's ament_python build; names, version and entry points are read from pyproject.toml.

pip (scripts/setup_env.sh, docker/Dockerfile) still builds through pyproject.toml and gets the same
arguments from here, plus the share/ files below. colcon runs this file directly with the system
setuptools (68.1 on Ubuntu 24.04), and with --symlink-install from a symlink in build/ where
pyproject.toml is not beside it: hence resolve() and the explicit packages and entry points.
"""

from __future__ import annotations

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import setuptools
from setuptools import find_packages, setup

ROOT = Path(__file__).resolve().parent
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
NAME = PROJECT["name"]
PYTHON_REQUIRES = ">=3.11"  # dynamic in pyproject.toml: colcon (colcon-python-setup-py) cannot parse a SpecifierSet


def console_scripts(project: dict) -> list[str]:
    """The [project.scripts] table of pyproject.toml as setuptools console_scripts lines."""
    return [f"{name} = {target}" for name, target in project["scripts"].items()]


def data_files(root: Path) -> list[tuple[str, list[str]]]:
    """Files for share/: the ament index marker, package.xml, launch/*.launch.py, config/**/*.yaml, the Foxglove
    layouts (*.json) and RViz configs (*.rviz) (paths relative to root)."""
    files = [
        ("share/ament_index/resource_index/packages", [f"resource/{NAME}"]),
        (f"share/{NAME}", ["package.xml"]),
        (f"share/{NAME}/launch", [p.relative_to(root).as_posix() for p in sorted((root / "launch").glob("*.launch.py"))]),
    ]
    folders: dict[str, list[str]] = {}
    for path in sorted(p for ext in ("yaml", "json", "rviz") for p in (root / "config").rglob(f"*.{ext}")):
        rel = path.relative_to(root)
        folders.setdefault(f"share/{NAME}/{rel.parent.as_posix()}", []).append(rel.as_posix())
    files.extend(folders.items())
    return files


def license_argument(root: Path) -> dict[str, str]:
    """The SPDX license of package.xml (pyproject.toml lists license as dynamic).

    setuptools < 77 (colcon on Jazzy) rejects a PEP 639 license string in pyproject.toml, so the
    license comes from here: as License-Expression where setuptools knows it, else as License.
    """
    spdx = ET.parse(root / "package.xml").getroot().findtext("license", "").strip()
    major = int(setuptools.__version__.split(".")[0])
    return {"license_expression": spdx} if major >= 77 else {"license": spdx}


setup(
    name=NAME,
    version=PROJECT["version"],
    package_dir={"": "src"},
    packages=find_packages(where=str(ROOT / "src")),
    package_data={NAME: ["py.typed"]},
    data_files=data_files(ROOT),
    python_requires=PYTHON_REQUIRES,
    zip_safe=False,
    entry_points={"console_scripts": console_scripts(PROJECT)},
    **license_argument(ROOT),
)
