"""Physical plausibility of measurements (issue 10, item 1): core ``MeasurementGate`` refuses ranges below a
floor, rates beyond what two vehicles at V_max can do, range and LOS jumps beyond what they can fly in the
elapsed time, and own speeds outside the envelope or changing faster than u_max allows; it refuses nothing a
genuine flight measures (the paper and paper_noisy scenarios, in-process)."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from nmpc_formation.core import simulator
from nmpc_formation.core.measurement_check import NAV_REASONS, REASONS, MeasurementGate, PlausibilityLimits
from nmpc_formation.core.scenario import load_scenario
from support.paths import ROOT

G = 9.81
LIM = PlausibilityLimits(max_speed=200.0, u_max=2 * G, max_range=10000.0, sigma_range=1.0,
                         sigma_los=math.radians(0.5))


def _gate() -> MeasurementGate:
    """A gate whose last step (t = 1.0 s) was flown at 30 m/s heading 0.3 rad, the leader at 100 m, LOS 0.5
    rad, F2 at 300 m, LOS 1.0 rad."""
    g = MeasurementGate(LIM, 2)
    g.commit(1.0, np.array([30.0, 0.3]), np.array([[100.0, 0.5, -1.0, 0.01], [300.0, 1.0, 0.5, 0.001]]),
             np.array([True, True]))
    return g


# --- own state ------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("own", "reason"), [
    ([0.0, 0.3], "speed_below_min"),
    ([-1.0, 0.3], "speed_below_min"),
    ([0.5, 0.3], "speed_below_min"),
    ([200.1, 0.3], "speed_beyond_max"),
    ([1e300, 0.3], "speed_beyond_max"),
    ([30.0 + 2 * G * 0.1 + 0.01, 0.3], "speed_jump"),  # 0.1 s after: abs(dV) <= u_max dt = 1.962 m/s
    ([30.0 - 2.0, 0.3], "speed_jump"),
    ([30.0, 0.3 + 2 * G * 0.1 / 30.0 + 0.001], "heading_jump"),  # abs(dgamma) <= u_max dt / V = 0.0654 rad
    ([30.0, 0.3 - 0.5], "heading_jump"),
    ([30.0, 0.3 + math.pi], "heading_jump"),
])
def test_impossible_own_states_are_refused(own: list[float], reason: str) -> None:
    g = _gate()
    assert g.check_nav(1.1, np.array(own)) == reason
    assert reason in NAV_REASONS
    text = g.describe_nav(1.1, np.array(own), reason)
    assert text.startswith("nav ") and "\n" not in text


def test_possible_own_states_are_accepted_and_the_bound_grows_with_the_elapsed_time() -> None:
    g = _gate()
    assert g.check_nav(1.1, np.array([30.0 + 1.96, 0.3 + 0.065])) == ""  # just inside u_max dt, u_max dt / V
    assert g.check_nav(1.1, np.array([30.0, 0.3 - 0.065])) == ""
    assert g.check_nav(1.1, np.array([38.0, 0.3])) == "speed_jump"
    assert g.check_nav(1.5, np.array([38.0, 0.3])) == ""  # 0.5 s: 9.81 m/s possible (after refusals, dropouts)
    # headings wrap: 3.13 -> -3.13 is a turn of 0.023 rad
    h = MeasurementGate(LIM, 0)
    h.commit(0.0, np.array([30.0, 3.13]), np.zeros((0, 4)), np.zeros(0, dtype=bool))
    assert h.check_nav(0.1, np.array([30.0, -3.13])) == ""
    # checking does not move the reference: many candidates of one step are judged against the same one
    assert g.check_nav(1.1, np.array([31.9, 0.3])) == "" and g.check_nav(1.1, np.array([28.1, 0.3])) == ""


def test_a_first_own_state_has_only_the_envelope() -> None:
    g = MeasurementGate(LIM, 2)
    assert g.check_nav(0.0, np.array([199.0, 3.0])) == ""
    assert g.check_nav(0.0, np.array([0.9, 3.0])) == "speed_below_min"


# --- polar rows -----------------------------------------------------------------------------------------

def _rows(leader: list[float]) -> np.ndarray:
    return np.array([leader, [300.0, 1.0, 0.5, 0.001]])


@pytest.mark.parametrize(("leader", "reason"), [
    ([1e-300, 0.5, 0.0, 0.0], "range_below_floor"),
    ([0.99, 0.5, 0.0, 0.0], "range_below_floor"),
    ([100.0, 0.5, 400.01, 0.0], "rate_beyond_speeds"),  # abs(rho_dot) > V_F + V_m = 2 V_max
    ([100.0, 0.5, -1e308, 0.0], "rate_beyond_speeds"),
    ([100.0, 0.5, 0.0, 4.01], "rate_beyond_speeds"),  # rho abs(lambda_dot) > 400 m/s
    ([100.0, 0.5, np.nan, 1e308], "rate_beyond_speeds"),
    ([100.0 + 48.6, 0.5, 0.0, 0.0], "range_jump"),  # 0.1 s: 40 m + 6 sqrt(2) 1 m = 48.49 m
    ([100.0 - 48.6, 0.5, 0.0, 0.0], "range_jump"),
    ([5000.0, 0.5, 0.0, 0.0], "range_jump"),
    ([100.0, 0.5 + 1.0, 0.0, 0.0], "los_jump"),  # 100 m x 1 rad = 100 m of arc in 0.1 s
    ([100.0, 0.5 - 0.7, 0.0, 0.0], "los_jump"),
])
def test_impossible_rows_are_refused_alone(leader: list[float], reason: str) -> None:
    g = _gate()
    c = g.check_rows(1.1, _rows(leader))
    assert c.valid.tolist() == [False, True]
    assert c.reasons == (reason, "")
    assert reason in REASONS
    text = g.describe(_rows(leader), 0, reason, "leader")
    assert text.startswith("leader") and "\n" not in text


def test_possible_rows_are_used_and_the_jump_bound_grows_with_the_elapsed_time() -> None:
    g = _gate()
    c = g.check_rows(1.1, _rows([100.0 + 48.4, 0.5 + 0.3, 399.0, 2.69]))  # 148.4 m, 100 m x 0.3 rad = 30 m arc
    assert c.valid.tolist() == [True, True] and c.reasons == ("", "")
    assert g.check_rows(1.1, _rows([5000.0, 0.5, 0.0, 0.0])).reasons[0] == "range_jump"
    assert g.check_rows(13.5, _rows([5000.0, 0.5, 0.0, 0.0])).reasons[0] == ""  # 12.5 s later: 4960 m possible
    dropout = _rows([np.nan, np.nan, np.nan, np.nan])
    c = g.check_rows(1.1, dropout)
    assert c.valid.tolist() == [False, True] and c.reasons == ("", "")  # not measured is not refused
    # the stateless rules come first: a LOS beyond pi is that, not a jump
    assert g.check_rows(1.1, _rows([100.0, 4.0, 0.0, 0.0])).reasons[0] == "los_beyond_pi"


def test_commit_moves_the_reference_only_for_the_rows_used() -> None:
    g = _gate()
    p = _rows([140.0, 0.5, 0.0, 0.0])
    g.commit(1.1, np.array([31.0, 0.3]), p, np.array([False, True]))  # the leader's row was not used
    assert g.check_rows(1.2, _rows([180.0, 0.5, 0.0, 0.0])).reasons[0] == ""  # 80 m in 0.2 s since t = 1.0
    assert g.check_rows(1.2, _rows([190.0, 0.5, 0.0, 0.0])).reasons[0] == "range_jump"
    assert g.check_nav(1.2, np.array([31.0 + 1.96, 0.3])) == ""  # own reference moved to t = 1.1, 31 m/s


def test_limits_are_checked() -> None:
    with pytest.raises(ValueError, match="max_speed = 0"):
        PlausibilityLimits(max_speed=0.0)
    with pytest.raises(ValueError, match="min_speed = 300.0: must be below max_speed = 200.0"):
        PlausibilityLimits(min_speed=300.0)
    with pytest.raises(ValueError, match="sigma_range = nan"):
        PlausibilityLimits(sigma_range=math.nan)


# --- the genuine flights ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("scenario", "mode", "seed"), [("paper", "auto", None), ("paper", "nmpcf-m", None),
                                                         ("paper_noisy", "auto", 0), ("paper_noisy", "nmpcf-m", 3)])
def test_genuine_measurements_are_never_refused(monkeypatch: pytest.MonkeyPatch, scenario: str, mode: str,
                                                seed: int | None) -> None:
    """In-process: every measurement of the flight goes through the gate (run_scenario screens them) and
    none is refused; 3000 measurements per run (1500 steps x 2 followers)."""
    seen: Counter[str] = Counter()
    orig = simulator.screen

    def spy(gate, meas, last):  # type: ignore[no-untyped-def]
        out, nav, rows = orig(gate, meas, last)
        seen["calls"] += 1
        seen.update(([f"nav:{nav}"] if nav else []) + [f"row:{r}" for r in rows])
        return out, nav, rows

    monkeypatch.setattr(simulator, "screen", spy)
    sc = load_scenario(ROOT / "config" / "scenarios" / f"{scenario}.yaml")
    simulator.run_scenario(sc, mode, seed=seed)
    assert seen == Counter({"calls": 3000})


def test_in_process_screen_refuses_what_the_node_refuses() -> None:
    """``screen``: an impossible row becomes unmeasured, an impossible own state is replaced by nothing at the
    first step (there is no prediction yet) and is not committed."""
    g = MeasurementGate(LIM, 2)
    from nmpc_formation.core.follower import Measurement
    m = Measurement(t=0.0, own=np.array([-1.0, 0.3]), polar=_rows([0.5, 0.5, 0.0, 0.0]), valid=np.array([True, True]))
    out, nav, rows = simulator.screen(g, m, None)
    assert nav == "speed_below_min" and rows == ["range_below_floor"]
    assert out.valid.tolist() == [False, True] and np.isnan(out.polar[0]).all()
    np.testing.assert_array_equal(out.polar[1], m.polar[1])
    assert g._own is None  # noqa: SLF001 - the refused own state is no reference
