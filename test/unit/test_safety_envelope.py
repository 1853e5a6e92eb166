"""The safety filter on an airframe's envelope and lag (issue 27; docs/safety_filter.md, "On the airframe's envelope"):
its candidates, backups and output stay in the envelope's box, its backups fly the airframe's lag, and in closed loop
on the J3Cub's envelope it keeps R_c where its assumptions hold (point-mass truth: the filter's own model) and on
JSBSim truth (its lag an identified model of the autopilot's response)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bench.safety_envelope import INTRUDERS, cub_doc

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.safety_filter import SafetyFilter, SafetySettings
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

G = 9.81
R_C = 30.0
LO_T, HI_T, N_MAX = -0.5, 0.7, 9.81
"""The J3Cub's envelope (config/scenarios/paper_jsbsim.yaml)."""
CUB_ACCEL = 9.84
"""hypot(0.7, 9.81) [m/s^2]: the most a Cub accelerates, the bound on the others in a team of Cubs."""


def _cub_filter(**kw: Any) -> SafetyFilter:
    base = {"collision_radius": R_C, "u_max": 2 * G, "speed_min": 15.0, "speed_max": 60.0, "dt": 0.1,
            "a_t_min": LO_T, "a_t_max": HI_T, "a_n_max": N_MAX, "lag_t": 0.6, "lag_n": 0.7}
    return SafetyFilter(SafetySettings(**{**base, **kw}))


def _in_cub_box(out: np.ndarray, v: float, dt: float = 0.1) -> bool:
    """Finite, in the Cub's box, and a_T not taking the speed out of [15, 60] m/s in one step (nor further out)."""
    v1 = v + out[0] * dt
    return bool(np.all(np.isfinite(out)) and LO_T <= out[0] <= HI_T and abs(out[1]) <= N_MAX
                and (v1 >= min(15.0, v) - 1e-9) and (v1 <= max(60.0, v) + 1e-9))


# --- open loop ------------------------------------------------------------------------------------------------------

def test_candidates_and_backups_are_the_envelopes_and_without_one_the_u_max_box() -> None:
    cub = _cub_filter()
    assert sorted(set(cub._backups[:, 0].tolist())) == [LO_T, 0.0, HI_T]
    assert sorted(set(cub._backups[:, 1].tolist())) == [-N_MAX, 0.0, N_MAX]
    assert cub._grid[:, 0].min() == LO_T and cub._grid[:, 0].max() == HI_T
    assert np.abs(cub._grid[:, 1]).max() == N_MAX
    plain = _cub_filter(a_t_min=None, a_t_max=None, a_n_max=None, lag_t=0.0, lag_n=0.0)
    u = 2 * G
    assert plain.settings.box == (-u, u, u)
    assert sorted(set(plain._backups.reshape(-1).tolist())) == [-u, 0.0, u]
    with pytest.raises(ValueError, match="safety setting 'a_t_min'"):
        _cub_filter(a_t_min=0.2)
    with pytest.raises(ValueError, match="safety setting 'lag_n'"):
        _cub_filter(lag_n=-1.0)


def test_the_output_is_finite_and_in_the_envelope_box_for_random_and_adversarial_inputs() -> None:
    """Random and poisoned commands, tracks, covariances, own states and lag states (NaN, inf, 1e300): never raises,
    the command is always finite, in [-0.5, 0.7] x [-9.81, 9.81] and in the speed envelope."""
    rng = np.random.default_rng(11)
    bad = [np.nan, np.inf, -np.inf, 0.0, 1e300, -1e300, 1e-300]
    kinds = (_cub_filter(), _cub_filter(lag_t=0.0, lag_n=0.0), _cub_filter(horizon=3.0, other_accel_max=CUB_ACCEL))
    changed = 0
    for i in range(300):
        safe = kinds[i % len(kinds)]
        m = int(rng.integers(0, 4))
        cmd = rng.normal(0, 30, 2)
        pos = rng.normal(0, 80, (m, 2))
        vel = rng.normal(0, 50, (m, 2))
        cov = rng.normal(0, 5, (m, 2, 2))
        flown = rng.normal(0, 10, 2)
        v = float(rng.uniform(0, 80))
        if i % 3 == 0 and m:
            for arr in (cmd, pos, vel, cov, flown):
                flat = arr.reshape(-1)
                flat[int(rng.integers(0, flat.size))] = bad[int(rng.integers(0, len(bad)))]
        if i % 7 == 0 and m:
            pos[0] = 0.0
        out, st = safe.filter(cmd, np.array([v, rng.uniform(-4, 4)]), pos, vel, cov, flown=flown)
        assert _in_cub_box(out, v), (i, cmd, out)
        changed += st.active and not st.envelope
    assert changed > 20  # the barrier itself acted in many of them, not only the clip
    out, st = kinds[0].filter(np.array([np.nan, 50.0]), np.array([np.nan, 0.0]), np.zeros((1, 2)),
                              np.zeros((1, 2)), np.full((1, 2, 2), np.nan), flown=np.array([np.inf, np.nan]))
    assert _in_cub_box(out, 30.0) and st.infeasible and st.barrier == -math.inf


def test_the_backups_fly_the_airframes_lag_from_its_state() -> None:
    """A vehicle ahead-left closing head-on. Already turning hard left (the lag's state at +a_N max), the airframe
    keeps turning towards it for most of a second whatever is commanded: the lagged barrier is lower than when it is
    turning right, and an unlagged filter does not see the difference (it takes a command as flown at once)."""
    own = np.array([30.0, 0.0])
    pos, vel, cov = np.array([[100.0, 40.0]]), np.array([[-60.0, 0.0]]), np.zeros((1, 2, 2))
    left, right = np.array([0.0, N_MAX]), np.array([0.0, -N_MAX])
    lagged = _cub_filter(other_accel_max=0.0)
    _, st_left = lagged.filter(np.zeros(2), own, pos, vel, cov, flown=left)
    _, st_right = lagged.filter(np.zeros(2), own, pos, vel, cov, flown=right)
    # measured 9.1 against 21.0 m
    assert math.isfinite(st_left.barrier) and st_left.barrier < st_right.barrier - 5.0, (st_left, st_right)
    instant = _cub_filter(other_accel_max=0.0, lag_t=0.0, lag_n=0.0)
    a = instant.filter(np.zeros(2), own, pos, vel, cov, flown=left)[1]
    b = instant.filter(np.zeros(2), own, pos, vel, cov, flown=right)[1]
    assert a == b


# --- closed loop ----------------------------------------------------------------------------------------------------

CUB_SCENARIO = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "paper_jsbsim.yaml"
ENVELOPE_FILTER = {"safety_filter": True, "safety_other_accel_max_mps2": CUB_ACCEL, "safety_horizon_s": 3.0}
"""The filter as a team of Cubs needs it: the others bounded at a Cub's acceleration, 3 s backups."""


def _fly(doc: dict[str, Any]) -> tuple[Any, Any, list[int], float]:
    """(scenario, series, steps at which some follower's filter was infeasible, closest approach to a follower [m])."""
    sc = parse_scenario(doc, str(CUB_SCENARIO))
    s = run_scenario(sc, "nmpcf-m")
    infeasible = s.infeasible_steps()
    d = min_pair_distance(s.states)[:, 1:len(sc.followers) + 1]
    u = s.commands[:, 1:len(sc.followers) + 1]
    assert np.isfinite(u).all() and u[..., 0].min() >= LO_T and u[..., 0].max() <= HI_T
    assert np.abs(u[..., 1]).max() <= N_MAX
    return sc, s, infeasible, float(d.min())


def _first_below(s: Any, n_followers: int) -> float:
    d = min_pair_distance(s.states)[:, 1:n_followers + 1]
    below = np.flatnonzero((d < R_C).any(axis=1))
    return float(below[0]) if below.size else math.inf


@pytest.mark.parametrize("kind", sorted(INTRUDERS))
def test_an_intruder_on_the_cubs_envelope_point_mass_truth(kind: str, margins: Any) -> None:
    """paper_jsbsim.yaml's missions on the point-mass truth with the Cub's envelope (no lag: the filter's model is
    the truth), the NMPC's collision term off (mu = 0), X1 flying straight through F1's path. Without the filter:
    0.08-0.15 m. With it as a team of Cubs needs it (others at 9.84 m/s^2, 3 s backups): kept out (30.4-32.5 m
    measured), its every command in the envelope. With the point mass's defaults (2 g, 1.5 s) a Cub cannot leave a
    disc within 1.5 s and X1 gets in (18-29 m), but never before the filter has said it cannot keep R_c."""
    intruder = {"X1": {"initial": INTRUDERS[kind]}}
    lagless = {"mu": 0.0, "airframe_lag_t_s": 0.0, "airframe_lag_n_s": 0.0}
    doc = cub_doc("point_mass", 60.0, **lagless, **ENVELOPE_FILTER)
    doc["intruders"] = intruder
    _, s, _, closest = _fly(doc)
    margins.above(f"{kind}, Cub filter: closest to a follower (m)", closest, R_C)
    assert s.meta["safety"]["F1"]["safety_interventions"] > 0
    doc = cub_doc("point_mass", 60.0, **lagless, safety_filter=True)
    doc["intruders"] = intruder
    _, s, infeasible, closest = _fly(doc)
    first = _first_below(s, 2)
    if math.isfinite(first):
        assert infeasible and infeasible[0] < first, (infeasible[:3], first)
        margins.above(f"{kind}, 2 g / 1.5 s: infeasible steps before the first below R_c", first - infeasible[0], 0.0)
    doc = cub_doc("point_mass", 60.0, **lagless, safety_filter=False)
    doc["intruders"] = intruder
    margins.below(f"{kind}, neither: closest to a follower (m)", _fly(doc)[3], 10.0)


def test_two_cubs_swapping_sides_on_jsbsim_truth_are_kept_apart(margins: Any) -> None:
    """JSBSim J3Cubs (the lag in the filter's backups is the identified model of the autopilot's response, not its
    truth), mission II swapping F1 and F2 sides at 70 m (+-45 deg), mu = 0. Without the filter they pass at 25.8 m;
    with it kept apart: 48.1 m (2 g, 1.5 s), 47.7 m (others as Cubs, 3 s backups) measured."""
    slots = {"F1": {"rho_d_m": 70.0, "theta_d_deg": 45.0}, "F2": {"rho_d_m": 70.0, "theta_d_deg": -45.0}}

    def swap(**controller: Any) -> dict[str, Any]:
        d = cub_doc("jsbsim", 80.0, mu=0.0, **controller)
        d["missions"][1]["slots"] = slots
        return d

    margins.below("Cub swap, neither: closest pair (m)", _fly(swap())[3], 29.0)
    for label, keys in (("2 g, 1.5 s", {"safety_filter": True}), ("others as Cubs, 3 s", ENVELOPE_FILTER)):
        _, s, _, closest = _fly(swap(**keys))
        margins.above(f"Cub swap, filter {label}: closest pair (m)", closest, R_C)
        assert sum(v["safety_interventions"] for v in s.meta["safety"].values()) > 0
