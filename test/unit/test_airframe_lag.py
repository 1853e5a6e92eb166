"""The airframe lag in the prediction (controller.airframe_lag_t_s / airframe_lag_n_s; docs/offset_free.md): the
kernels fly the commands through a first-order lag, the gradient goes back through it, the follower keeps the lag's
state from the commands it flew, and the noisy J3Cub flights that came below R_c without it keep R_c with it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nmpc_formation.core import kernels as K
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario, parse_scenario
from nmpc_formation.core.scenario.yaml_io import read_yaml
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import NmpcSolver, Problem, SolverSettings
from support.paths import PAPER

CUBS = PAPER.parent / "paper_jsbsim.yaml"
_OTHERS = np.array([[70.0, 0.3, -1.0, 0.01, 30.0, 0.2], [40.0, -1.0, -3.0, 0.02, 31.0, 0.1]])


def _problem(n: int, flown: tuple[float, float] = (0.3, -2.0)) -> Problem:
    acc = np.random.default_rng(0).normal(size=(n, 2, 2))
    return Problem(own=np.array([30.0, 0.15]), others=_OTHERS, accel=acc, rho_d=70.0, theta_d=0.5,
                   flown=np.array(flown))


def test_the_rollout_flies_the_lagged_commands() -> None:
    s = SolverSettings(airframe_lag_t=0.5, airframe_lag_n=0.7)
    pr = _problem(s.horizon)
    p = NmpcSolver(s).params_for(pr)
    u = np.tile([1.0, 5.0], (s.horizon, 1))
    ue = np.empty_like(u)
    K.flown_inputs(u, p, ue)
    a_t, a_n = math.exp(-0.1 / 0.5), math.exp(-0.1 / 0.7)
    i = np.arange(s.horizon)
    np.testing.assert_allclose(ue[:, 0], 1.0 + (0.3 - 1.0) * a_t ** (i + 1), rtol=1e-12)
    np.testing.assert_allclose(ue[:, 1], 5.0 + (-2.0 - 5.0) * a_n ** (i + 1), rtol=1e-12)
    own_tr, oth_tr = np.empty((s.horizon + 1, 2)), np.empty((s.horizon + 1, 2, 6))
    K.rollout(pr.own, _OTHERS, pr.accel, u, p, own_tr, oth_tr)
    assert own_tr[1, 0] == pytest.approx(30.0 + 0.1 * ue[0, 0], rel=1e-14)  # V flies ue, not u


@pytest.mark.parametrize("flown", [(0.3, -2.0), (0.0, 0.0)])
def test_the_gradient_through_the_lag_matches_finite_differences(flown: tuple[float, float]) -> None:
    s = SolverSettings(airframe_lag_t=0.4, airframe_lag_n=0.7)
    pr = _problem(s.horizon, flown)
    p = NmpcSolver(s).params_for(pr)
    rc = np.array([45.0, 45.0])  # the second vehicle inside: the collision term acts too
    u = np.random.default_rng(1).normal(size=(s.horizon, 2)) * 2.0
    g = np.empty_like(u)
    K.cost_and_gradient(pr.own, _OTHERS, pr.accel, u, p, g, rc=rc)
    fd = np.empty_like(u)
    h, work = 1e-6, np.empty_like(u)
    for i in range(s.horizon):
        for c in range(2):
            up, um = u.copy(), u.copy()
            up[i, c] += h
            um[i, c] -= h
            fd[i, c] = (K.cost_and_gradient(pr.own, _OTHERS, pr.accel, up, p, work, rc=rc)
                        - K.cost_and_gradient(pr.own, _OTHERS, pr.accel, um, p, work, rc=rc)) / (2 * h)
    assert np.abs(fd - g).max() <= 1e-6 * np.abs(g).max()


def test_without_the_keys_nothing_changes() -> None:
    s = SolverSettings()
    assert not s.lagged and NmpcSolver(s).params_for(_problem(s.horizon)).shape == (K.N_PARAMS,)
    sc = load_scenario(PAPER)
    assert sc.controller.airframe_lag_t == 0.0 and sc.controller.airframe_lag_n == 0.0


def test_the_follower_keeps_the_lag_state_of_what_it_flew(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each step's problem starts from the lag of every command the follower flew before (its own model of the
    inner loop), and the tracker is given that flown acceleration, not the command."""
    from nmpc_formation.core.follower import FollowerController

    seen: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (flown before, command, tracker's u0 after)
    step = FollowerController.step

    def spy(self, meas, rho_d, theta_d, intents=None):  # type: ignore[no-untyped-def]
        before = None if self._flown is None else self._flown.copy()
        out = step(self, meas, rho_d, theta_d, intents)
        if self.config.name == "F1":
            seen.append((before, out.command.copy(), self._prev[3].copy()))
        return out

    monkeypatch.setattr(FollowerController, "step", spy)
    doc = read_yaml(str(CUBS))
    doc["duration_s"] = 4.0
    doc["missions"] = [dict(doc["missions"][0], end_s=4.0)]
    doc["controller"].update(airframe_lag_t_s=0.6, airframe_lag_n_s=0.7)
    run_scenario(parse_scenario(doc, "cubs.yaml"), "nmpcf-m")
    a = np.array([math.exp(-0.1 / 0.6), math.exp(-0.1 / 0.7)])
    e = np.zeros(2)
    for before, cmd, tracked in seen:
        np.testing.assert_array_equal(before, e)
        e = a * e + (1.0 - a) * cmd
        np.testing.assert_allclose(tracked, e, rtol=1e-15, atol=0)
    assert len(seen) == 40 and max(abs(c[1][1]) for c in seen) > 1.0  # it did turn


def test_a_lag_and_a_command_delay_are_not_both_flown() -> None:
    doc = read_yaml(str(PAPER))
    doc["controller"].update(airframe_lag_n_s=0.7, command_delay_s=0.3)
    with pytest.raises(ScenarioError, match="command_delay") as err:
        parse_scenario(doc, "p.yaml")
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(("key", "value", "text"), [
    ("airframe_lag_n_s", -0.1, "controller.airframe_lag_n_s' = -0.1"),
    ("airframe_lag_t_s", 11.0, "controller.airframe_lag_t_s' = 11.0"),
    ("airframe_lag_n_s", "fast", "controller.airframe_lag_n_s' = 'fast'"),
])
def test_bad_lag_keys_are_one_line(key: str, value: object, text: str) -> None:
    doc = read_yaml(str(PAPER))
    doc["controller"][key] = value
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "p.yaml")
    assert text in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("seed", [96, 46])
def test_noisy_cubs_that_came_below_r_c_keep_it_with_the_lag(seed: int, margins) -> None:
    """The 1x-noise NMPCF-M flights of config/campaigns/jsbsim.yaml that came closest without the lag (seed 96: F2 and
    the leader 6.7 m apart at t = 11.9 s, the commanded a_N switching between -1 g and +1 g every few steps while the
    airframe took a second to roll; seed 46: 8.0 m): with the Cub's lag in the prediction and the 15 m buffer
    (paper_jsbsim.yaml now) both keep R_c."""
    doc = read_yaml(str(CUBS))
    doc["sensors"].update(range_noise_m=1.0, los_noise_deg=0.5, dropout_probability=0.1, rates="estimated")
    assert doc["controller"]["airframe_lag_n_s"] == 0.7 and doc["controller"]["collision_buffer_m"] == 15.0
    sc = parse_scenario(doc, "cubs.yaml")
    s = run_scenario(sc, "nmpcf-m", seed=seed)
    mm = mission_metrics(sc, s.states, s.commands)
    margins.above(f"lag cubs seed {seed}: smallest separation (m)", min(m["team_min_distance_m"] for m in mm), 30.0)
