"""run_formation.sh --viz / --foxglove: the viz node's command line, and the options' checks (no ROS)."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch import node_commands
from nmpc_formation.launch.args import parse_args
from support.paths import ROOT

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"


def _viz(tmp_path: Path, **kw: object) -> list[str] | None:
    nodes = node_commands(str(PAPER), load_scenario(PAPER), "auto", False, False, None, tmp_path, **kw)  # type: ignore[arg-type]
    assert nodes[-1][0] == "simulator"  # still last: it waits for the others
    return next((argv for name, argv in nodes if name == "viz"), None)


def test_viz_node_only_when_asked_with_its_params_file_and_the_foxglove_switch(tmp_path: Path) -> None:
    assert _viz(tmp_path) is None
    argv = _viz(tmp_path, viz=True)
    assert argv is not None and argv[argv.index("-m") + 1] == "nmpc_formation.ros.viz_node"
    assert argv[argv.index("--params-file") + 1].endswith("config/ros/viz.yaml")
    assert f"scenario:={PAPER}" in argv and not any("foxglove" in a for a in argv)
    fox = _viz(tmp_path, foxglove=True, foxglove_port=0)
    assert fox is not None and "foxglove:=true" in fox and "foxglove_port:=0" in fox


def test_the_simulator_waits_for_the_viz_node_when_there_is_one(tmp_path: Path) -> None:
    """A lockstep flight is over in seconds: a live view matched late would miss it (docs/ros.md, Observers)."""
    def wait_for(**kw: object) -> str | None:
        sim = node_commands(str(PAPER), load_scenario(PAPER), "auto", False, False, None, tmp_path, **kw)[-1][1]  # type: ignore[arg-type]
        return next((a for a in sim if a.startswith("wait_for:=")), None)

    assert wait_for() is None  # the simulator's default wait set
    assert wait_for(viz=True) == "wait_for:=['/leader','/sensor_emulator','/F1/follower','/F2/follower','/viz']"
    assert wait_for(foxglove=True, team="/team2", also_wait_for=("/team2/run_formation",)) == (
        "wait_for:=['/team2/leader','/team2/sensor_emulator','/team2/F1/follower','/team2/F2/follower',"
        "'/team2/run_formation','/team2/viz']")


def test_foxglove_implies_viz_and_its_port_needs_foxglove(capsys: pytest.CaptureFixture[str]) -> None:
    args = parse_args(["--foxglove"])
    assert args.viz and args.foxglove and args.foxglove_port is None
    with pytest.raises(SystemExit) as exc:
        parse_args(["--viz", "--foxglove-port", "9000"])
    assert exc.value.code == 2
    assert "--foxglove-port 9000: must be a port in 0..65535, with --foxglove" in capsys.readouterr().err
