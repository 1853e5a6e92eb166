"""Where the launcher finds config/ (``launch.paths``): a checkout, an installed prefix, an explicit folder; and
that the launcher's command lines name the folder it found, not a source checkout."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch import CONFIG_ENV, ConfigNotFoundError, config_dir, find_config, node_commands
from support.paths import ROOT


def _config(at: Path) -> Path:
    (at / "ros").mkdir(parents=True)
    (at / "ros" / "follower.yaml").write_text("follower:\n  ros__parameters: {}\n", encoding="utf-8")
    return at


def test_a_checkout_finds_its_own_config() -> None:
    assert config_dir() == ROOT / "config"
    assert find_config(ROOT / "src" / "nmpc_formation" / "launch" / "paths.py", {}) == ROOT / "config"


def test_an_installed_package_finds_share_beside_site_packages(tmp_path: Path) -> None:
    """pip install . and colcon: <prefix>/lib/pythonX.Y/site-packages/nmpc_formation, <prefix>/share/nmpc_formation."""
    module = tmp_path / "lib" / "python3.11" / "site-packages" / "nmpc_formation" / "launch" / "paths.py"
    module.parent.mkdir(parents=True)
    with pytest.raises(ConfigNotFoundError, match=CONFIG_ENV):
        find_config(module, {})
    share = _config(tmp_path / "share" / "nmpc_formation" / "config")
    assert find_config(module, {}) == share


def test_an_explicit_folder_wins_and_a_wrong_one_is_refused(tmp_path: Path) -> None:
    mine = _config(tmp_path / "mine")
    module = ROOT / "src" / "nmpc_formation" / "launch" / "paths.py"
    assert find_config(module, {CONFIG_ENV: str(mine)}) == mine
    other = _config(tmp_path / "other")
    assert find_config(module, {CONFIG_ENV: str(mine)}, explicit=other) == other
    with pytest.raises(ConfigNotFoundError, match="is not a config folder"):
        find_config(module, {CONFIG_ENV: str(tmp_path)})  # not skipped for the checkout's


def test_node_commands_use_the_given_config_folder(tmp_path: Path) -> None:
    mine = _config(tmp_path / "cfg")
    sc_path = str(ROOT / "config" / "scenarios" / "paper.yaml")
    cmds = node_commands(sc_path, load_scenario(sc_path), "auto", False, False, None, tmp_path, config=mine)
    files = [argv[argv.index("--params-file") + 1] for _, argv in cmds]
    assert files == [str(mine / "ros" / f) for f in ("sensor_emulator.yaml", "leader.yaml", "follower.yaml",
                                                      "follower.yaml", "simulator.yaml")]


def test_importing_the_launch_package_starts_no_rclpy() -> None:
    code = "import sys, nmpc_formation.launch; sys.exit('rclpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT, timeout=60).returncode == 0
