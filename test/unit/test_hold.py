"""core.hold: a held command expires to straight flight after its limit, whatever its stamp (issue 10 item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from nmpc_formation.core.hold import FRESH, HELD, STRAIGHT, CommandHold


def test_held_for_exactly_the_limit_then_straight() -> None:
    h = CommandHold(0.1, 0.5)
    cmd = np.array([19.62, 19.62])  # 2 g on both axes, the command of the attack
    assert h.fresh(100, cmd)[1] == FRESH
    sources = [h.without(k)[1] for k in range(101, 110)]
    assert sources == [HELD] * 5 + [STRAIGHT] * 4
    np.testing.assert_array_equal(h.without(105)[0], cmd)
    np.testing.assert_array_equal(h.without(106)[0], [0.0, 0.0])


def test_the_stamp_does_not_extend_the_hold() -> None:
    """A command stamped at step 1499 but applied at step 100 (a follower misled by a forged /clock) used to be
    held until step 1504, 31.7 s of the attack's run; it is held 0.5 s from step 100."""
    h = CommandHold(0.1, 0.5)
    h.fresh(100, np.array([19.62, -19.62]))
    held = [k for k in range(101, 1600) if h.without(k)[1] == HELD]
    assert held == [101, 102, 103, 104, 105]


def test_nothing_to_hold_before_the_first_command() -> None:
    h = CommandHold(0.1, 0.5)
    cmd, src = h.without(0)
    assert src == STRAIGHT
    np.testing.assert_array_equal(cmd, [0.0, 0.0])


def test_bad_settings_are_one_sentence() -> None:
    with pytest.raises(ValueError, match=r"dt = 0 s must be > 0 and hold_s = -1 s >= 0"):
        CommandHold(0, -1)
