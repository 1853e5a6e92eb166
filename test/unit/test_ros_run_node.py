"""``ros.run.run_node``, the one main() of the nodes, in this process with stand-in nodes (no DDS traffic):
what ends quietly, what is one line and exit 2, what stays a traceback, and that the report is always written."""

from __future__ import annotations

from typing import Any

import pytest
import rclpy

from nmpc_formation.core.errors import FormationError
from nmpc_formation.ros.run import run_node


@pytest.fixture(autouse=True)
def _local_domain(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", "173")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


class _Stub:
    def __init__(self) -> None:
        self.log: list[str] = []

    def destroy_node(self) -> None:
        self.log.append("destroyed")

    def write_report(self) -> None:
        self.log.append("report")


def _run(spin: Any, made: list[_Stub]) -> None:
    def make() -> _Stub:
        made.append(_Stub())
        return made[-1]

    run_node("stub", make, [], spin=spin, at_exit=_Stub.write_report)


def test_a_clean_spin_writes_the_report_destroys_the_node_and_shuts_down() -> None:
    made: list[_Stub] = []
    _run(lambda node: 0, made)
    assert made[0].log == ["report", "destroyed"]
    assert not rclpy.ok()


def test_a_non_zero_spin_result_is_the_exit_status() -> None:
    made: list[_Stub] = []
    with pytest.raises(SystemExit) as exc:
        _run(lambda node: 3, made)
    assert exc.value.code == 3 and made[0].log == ["report", "destroyed"]


def test_a_formation_error_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    def bad() -> _Stub:
        raise FormationError("scenario x.yaml: no such file")

    with pytest.raises(SystemExit) as exc:
        run_node("stub", bad, [])
    assert exc.value.code == 2
    assert capsys.readouterr().err == "stub: scenario x.yaml: no such file\n"
    assert not rclpy.ok()


@pytest.mark.parametrize("stop", [KeyboardInterrupt, "shutdown"])
def test_ctrl_c_and_a_runtime_error_during_shutdown_end_quietly_with_the_report(stop: Any) -> None:
    def spin(node: _Stub) -> int:
        if stop == "shutdown":  # rclpy's take on a subscription while SIGINT shuts the context down
            rclpy.shutdown()
            raise RuntimeError("Unable to convert call argument to Python object")
        raise stop()

    made: list[_Stub] = []
    _run(spin, made)
    assert made[0].log == ["report", "destroyed"]


def test_a_runtime_error_while_rclpy_runs_is_not_swallowed() -> None:
    def spin(node: _Stub) -> int:
        raise RuntimeError("a real bug")

    made: list[_Stub] = []
    with pytest.raises(RuntimeError, match="a real bug"):
        _run(spin, made)
    assert made[0].log == ["report", "destroyed"] and not rclpy.ok()
