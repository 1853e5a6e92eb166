"""The followers' /diagnostics rate: a status every period, at once on a change, and always the last step's."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from nmpc_formation.ros.common import StatusRate  # noqa: E402


def test_every_period_at_once_on_a_change_and_the_last_step() -> None:
    rate = StatusRate(10, last_step=99)
    said = ("OK", "nmpcf")
    sent = [k for k in range(100) if rate.due(k, said if k < 37 or k > 41 else ("WARN", "nmpcf-m"))]
    # 0, 10, 20, 30; the change at 37 and back at 42; then every 10 from 42; and the last step
    assert sent == [0, 10, 20, 30, 37, 42, 52, 62, 72, 82, 92, 99]


def test_period_zero_or_one_is_every_step() -> None:
    for period in (0, 1):
        rate = StatusRate(period, last_step=9)
        assert [k for k in range(10) if rate.due(k, ("OK",))] == list(range(10))
