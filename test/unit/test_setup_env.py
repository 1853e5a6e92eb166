"""scripts/setup_env.sh installs once per state of its inputs and is silent and pip-free afterwards.

The script runs on a copy of itself with a fake interpreter (PYTHON=...) that only logs its
arguments, so no venv, network or pip is involved: what is asserted is which commands ran.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from support.paths import ROOT

FAKE_PYTHON = """#!/usr/bin/env bash
echo "$*" >> "$FAKE_LOG"
if [[ "$1" == "-m" && "$2" == "venv" ]]; then mkdir -p "$3/bin" && cp "$0" "$3/bin/python"; fi
exit 0
"""
INPUTS = ("requirements.txt", "pyproject.toml", "setup.py", "setup.cfg", "requirements-bench.txt")


class Tree:
    """A fake project root holding a copy of setup_env.sh and small stand-ins for its inputs."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.log = root / "python.log"
        (root / "scripts").mkdir()
        shutil.copy2(ROOT / "scripts" / "setup_env.sh", root / "scripts" / "setup_env.sh")
        for name in INPUTS:
            (root / name).write_text(f"# {name}\n")
        fake = root / "fake-python"
        fake.write_text(FAKE_PYTHON)
        fake.chmod(0o755)
        self.log.write_text("")

    def run(self, *args: str) -> tuple[str, str, list[str]]:
        """Run setup_env.sh; return its stdout, stderr and the interpreter calls it made."""
        before = self.log.read_text().splitlines()
        env = {"PATH": os.environ["PATH"], "PYTHON": str(self.root / "fake-python"), "FAKE_LOG": str(self.log)}
        done = subprocess.run(["bash", str(self.root / "scripts" / "setup_env.sh"), *args],
                              env=env, capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stderr
        return done.stdout, done.stderr, self.log.read_text().splitlines()[len(before):]


@pytest.fixture
def tree(tmp_path: Path) -> Tree:
    return Tree(tmp_path)


def test_first_run_installs_requirements_project_and_kernels(tree: Tree) -> None:
    out, err, calls = tree.run()
    venv = tree.root / ".venv"
    assert out == ""
    assert f"setup_env: installing into {venv}" in err
    assert f"-m venv {venv}" in calls
    assert f"-m pip install -q -r {tree.root}/requirements.txt" in calls
    assert f"-m pip install -q --no-deps -e {tree.root}" in calls
    assert calls[-1] == "-m nmpc_formation.core.warmup"
    assert not any("requirements-bench.txt" in c for c in calls)


def test_second_run_prints_nothing_and_calls_no_python(tree: Tree) -> None:
    tree.run()
    assert tree.run() == ("", "", [])


@pytest.mark.parametrize("name", ["requirements.txt", "pyproject.toml", "setup.py", "setup.cfg"])
def test_a_changed_input_reinstalls_and_going_back_reinstalls_again(tree: Tree, name: str) -> None:
    tree.run()
    path = tree.root / name
    old = path.read_text()
    path.write_text(old + "# changed\n")
    assert f"-m pip install -q --no-deps -e {tree.root}" in tree.run()[2]
    path.write_text(old)  # e.g. checking out an older commit: its pins must be installed again
    assert f"-m pip install -q --no-deps -e {tree.root}" in tree.run()[2]
    assert tree.run() == ("", "", [])


def test_bench_install_serves_plain_runs_but_not_new_bench_pins(tree: Tree) -> None:
    tree.run()
    calls = tree.run("--bench")[2]
    assert f"-m pip install -q -r {tree.root}/requirements-bench.txt" in calls
    assert tree.run() == ("", "", [])
    assert tree.run("--bench") == ("", "", [])
    (tree.root / "requirements-bench.txt").write_text("casadi==0\n")
    assert f"-m pip install -q -r {tree.root}/requirements-bench.txt" in tree.run("--bench")[2]
