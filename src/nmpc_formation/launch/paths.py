"""Where the launcher finds the package's config/ (params files, scenarios): an explicit folder, a checkout, or
the installed ``share/nmpc_formation/config`` (pip install . and colcon put it there, setup.py ``data_files``)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

__all__ = ["CONFIG_ENV", "ConfigNotFoundError", "config_dir", "find_config", "params_file", "default_scenario"]

CONFIG_ENV = "NMPC_FORMATION_CONFIG"
"""Environment variable naming the config folder (the one with ros/ and scenarios/) explicitly."""
_SHARE = Path("share") / "nmpc_formation" / "config"


class ConfigNotFoundError(FileNotFoundError):
    """No config folder with ros/*.yaml where the launcher looks."""


def _is_config(d: Path) -> bool:
    return (d / "ros" / "follower.yaml").is_file()


def find_config(module_file: Path, environ: Mapping[str, str], explicit: Path | None = None) -> Path:
    """The config folder for a package module at ``module_file`` (any module one level below the package).

    In order: ``explicit``; ``$NMPC_FORMATION_CONFIG``; the checkout the module lives in (``src/nmpc_formation/x``
    -> ``config/`` beside ``src``); the install prefix of the module (``<prefix>/lib/pythonX.Y/site-packages/
    nmpc_formation/x`` -> ``<prefix>/share/nmpc_formation/config``, as pip and colcon install it). An explicit or
    environment folder that is not a config folder is an error, not skipped.
    """
    for given, what in ((explicit, "--config-dir"), (environ.get(CONFIG_ENV) or None, CONFIG_ENV)):
        if given is not None:
            d = Path(given).expanduser().resolve()
            if not _is_config(d):
                msg = f"{what} {given}: is not a config folder (needs ros/follower.yaml in it)"
                raise ConfigNotFoundError(msg)
            return d
    here = module_file.resolve()
    candidates = [here.parents[3] / "config"] if len(here.parents) > 3 else []
    candidates += [here.parents[5] / _SHARE] if len(here.parents) > 5 else []
    for d in candidates:
        if _is_config(d):
            return d
    msg = (f"no config folder found for {here.parents[1]} (looked in {', '.join(map(str, candidates))}): "
           f"install the package with 'pip install .' or colcon, or set {CONFIG_ENV}")
    raise ConfigNotFoundError(msg)


def config_dir(explicit: Path | None = None) -> Path:
    """The config folder of this installation (``find_config`` for this module and ``os.environ``)."""
    return find_config(Path(__file__), os.environ, explicit)


def params_file(node_file: str, config: Path | None = None) -> Path:
    """``config/ros/<node_file>`` (e.g. ``follower.yaml``) of ``config`` (default: ``config_dir()``)."""
    return (config or config_dir()) / "ros" / node_file


def default_scenario(config: Path | None = None) -> Path:
    """The paper scenario: ``config/scenarios/paper.yaml`` under the working directory when there is one (a
    checkout), else the installed one."""
    local = Path("config") / "scenarios" / "paper.yaml"
    if local.is_file():
        return local
    return (config or config_dir()) / "scenarios" / "paper.yaml"
