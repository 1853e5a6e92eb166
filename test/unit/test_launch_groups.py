"""run_formation.sh --followers-per-process N: the follower groups' command lines and the option's checks (no ROS)."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.launch import node_commands
from nmpc_formation.launch.args import parse_args
from nmpc_formation.launch.commands import publish_order
from nmpc_formation.ros.follower_group import parse_group
from support.paths import ROOT

SIXTEEN = ROOT / "config" / "scenarios" / "sixteen_followers.yaml"


def _own_args(argv: list[str]) -> list[str]:
    """What a command line gives its program before --ros-args (after ``-m module``)."""
    return argv[argv.index("-m") + 2:argv.index("--ros-args")]


def test_sixteen_followers_five_to_a_process_are_four_groups_in_scenario_order(tmp_path: Path) -> None:
    sc = load_scenario(SIXTEEN)
    nodes = node_commands(str(SIXTEEN), sc, "auto", False, False, None, tmp_path, team="/blue",
                          followers_per_process=5)
    groups = [(label, argv) for label, argv in nodes if label.startswith("followers ")]
    names = [f.name for f in sc.followers]
    assert [label for label, _ in groups] == [f"followers {','.join(names[i:i + 5])}" for i in (0, 5, 10, 15)]
    assert not any(label.startswith("follower ") for label, _ in nodes)  # no follower of its own process left
    for (_, argv), i in zip(groups, (0, 5, 10, 15)):
        assert argv[argv.index("-m") + 1] == "nmpc_formation.ros.follower_group"
        assert _own_args(argv) == [*names[i:i + 5], "--team", "/blue", "--report-dir", str(tmp_path)]
        assert not any(a.startswith("__ns:=") for a in argv)  # each member's namespace is its own, not the process's
        assert "mode:=auto" in argv and argv[argv.index("--params-file") + 1].endswith("config/ros/follower.yaml")
    assert nodes[-1][0] == "simulator"


@pytest.mark.parametrize(("per_process", "order"), [
    (8, ["F1", "F9", "F2", "F10", "F3", "F11", "F4", "F12", "F5", "F13", "F6", "F14", "F7", "F15", "F8", "F16"]),
    (5, ["F1", "F6", "F11", "F16", "F2", "F7", "F12", "F3", "F8", "F13", "F4", "F9", "F14", "F5", "F10", "F15"]),
])
def test_the_emulator_deals_its_sensors_from_the_groups_in_turn(tmp_path: Path, per_process: int,
                                                                order: list[str]) -> None:
    """Every group's first member gets its sensors first, not the last group only after all the others'."""
    sc = load_scenario(SIXTEEN)
    nodes = dict(node_commands(str(SIXTEEN), sc, "auto", True, False, None, tmp_path,
                               followers_per_process=per_process))
    argv = nodes["sensor_emulator"]
    assert "publish_order:=[" + ",".join(f"'{n}'" for n in order) + "]" in argv, argv
    assert publish_order([["F1", "F2"], ["F3"]]) == ["F1", "F3", "F2"]


def test_one_process_each_or_one_group_leaves_the_scenario_order(tmp_path: Path) -> None:
    sc = load_scenario(SIXTEEN)
    for per_process in (1, 16):
        argv = dict(node_commands(str(SIXTEEN), sc, "auto", True, False, None, tmp_path,
                                  followers_per_process=per_process))["sensor_emulator"]
        assert not any(a.startswith("publish_order") for a in argv)


def test_one_follower_per_process_is_the_default_command_line(tmp_path: Path) -> None:
    sc = load_scenario(SIXTEEN)
    one = node_commands(str(SIXTEEN), sc, "auto", False, False, None, tmp_path)
    assert one == node_commands(str(SIXTEEN), sc, "auto", False, False, None, tmp_path, followers_per_process=1)
    assert sum(label.startswith("follower ") for label, _ in one) == 16


def test_a_group_parses_its_followers_and_refuses_a_name_twice(capsys: pytest.CaptureFixture[str]) -> None:
    a = parse_group(["F1", "F2", "--team", "/t", "--report-dir", "/tmp/x"])
    assert a.followers == ["F1", "F2"] and a.team == "/t" and a.report_dir == "/tmp/x"
    with pytest.raises(SystemExit) as exc:
        parse_group(["F1", "F1"])
    assert exc.value.code == 2
    assert "followers ['F1', 'F1']: each name once" in capsys.readouterr().err


@pytest.mark.parametrize("argv,message", [
    (["--followers-per-process", "0"], "--followers-per-process 0: must be in 1..64"),
    (["--followers-per-process", "2", "--kill", "F1@3"],
     "--followers-per-process 2: not with --kill, --keep-going or --restart-after"),
    (["--followers-per-process", "2", "--restart-after", "1"],
     "--followers-per-process 2: not with --kill, --keep-going or --restart-after"),
])
def test_followers_per_process_refused_with_what_is_allowed(argv: list[str], message: str,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        parse_args(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
