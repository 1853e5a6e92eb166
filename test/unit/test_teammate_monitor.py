"""``core.teammate_monitor``: the safety filter's bound on teammates is held only while nothing says a teammate flies
harder; seen flying harder (its estimate, the intent flown for it), it has 2 g again for T_b (docs/safety_filter.md,
"Teammates")."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import yaml

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import make_followers, run_scenario
from nmpc_formation.core.teammate_monitor import TeammateMonitor
from support.paths import ROOT

G = 9.81
TEAM, OTHER, HOLD, DT = 9.81, 2 * G, 1.5, 0.1


def _monitor(m: int = 3, teammates: int = 2) -> TeammateMonitor:
    static = np.full(m, OTHER)
    static[:teammates] = TEAM
    return TeammateMonitor(static, TEAM, OTHER, HOLD, 17)


def _quiet(m: int = 3, n: int = 50) -> tuple[np.ndarray, np.ndarray]:
    return np.full((m, 2), 1.0), np.full((n, m, 2), 1.0)


def test_quiet_teammates_keep_their_bound_and_the_static_array_itself() -> None:
    mon = _monitor()
    est, acc = _quiet()
    for k in range(30):
        assert mon.bounds(k * DT, est, acc) is mon.static
    assert mon.raised_steps == 0 and mon.static.tolist() == [TEAM, TEAM, OTHER]


def test_an_estimate_above_the_bound_raises_that_teammate_for_the_hold_then_it_comes_back() -> None:
    mon = _monitor()
    est, acc = _quiet()
    est[1] = [8.0, 7.0]  # |a| 10.6 > 9.81
    assert mon.bounds(1.0, est, acc).tolist() == [TEAM, OTHER, OTHER]
    est, _ = _quiet()
    held = [mon.bounds(1.0 + k * DT, est, acc)[1] for k in range(1, 20)]
    n_held = int(round(HOLD / DT))
    assert held[:n_held - 1] == [OTHER] * (n_held - 1)  # (the step at exactly t + T_b may go either way in floats)
    assert held[n_held + 1:] == [TEAM] * (len(held) - n_held - 1)
    assert n_held - 1 <= mon.raised_steps - 1 <= n_held + 1


def test_an_intent_that_plans_harder_within_the_window_raises_it_and_beyond_the_window_does_not() -> None:
    mon = _monitor()
    est, acc = _quiet()
    acc[16, 0] = [0.0, 15.0]  # the leader's plan: 1.5 g 1.6 s ahead (row 16 of a 17-row window)
    assert mon.bounds(0.0, est, acc).tolist() == [OTHER, TEAM, OTHER]
    mon = _monitor()
    est, acc = _quiet()
    acc[17:, 0] = [0.0, 15.0]  # beyond the disc's T_b: not the filter's business
    assert mon.bounds(0.0, est, acc) is mon.static


def test_a_non_finite_estimate_is_taken_as_flying_harder_and_intruders_never_change() -> None:
    mon = _monitor()
    est, acc = _quiet()
    est[0] = [math.nan, 0.0]
    est[2] = [50.0, 50.0]  # the intruder's row: at 2 g whatever it flies
    acc[:, 2] = math.inf
    assert mon.bounds(0.0, est, acc).tolist() == [OTHER, TEAM, OTHER]


def _swap(team: float | None) -> tuple[float, dict[str, dict[str, int]]]:
    path = ROOT / "config" / "scenarios" / "four_followers_swap.yaml"
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    doc.setdefault("controller", {}).update(safety_filter=True, safety_teammate_accel_max_mps2=team)
    sc = parse_scenario(doc, str(path))
    s = run_scenario(sc, "nmpcf")
    return float(min_pair_distance(s.states)[:, 1:len(sc.followers) + 1].min()), s.meta["safety"]


def test_in_the_head_on_swap_the_monitor_sees_the_teammates_fly_harder_and_gives_them_2_g(margins) -> None:
    """four_followers_swap.yaml (two pairs cross head-on, each follower's NMPC flying up to 2 g), NMPCF (the intents
    say what the teammates plan), filter on, teammates bounded at 1 g: every follower sees teammates plan harder and
    bounds them at 2 g for tens of steps; the filter then acts where it must; without a teammate bound nothing is
    raised. Separation is kept either way."""
    near, saf = _swap(TEAM)
    near_2g, saf_2g = _swap(None)
    raised = {f: v["safety_raised"] for f, v in saf.items()}
    assert min(raised.values()) >= 10, raised
    assert sum(v["safety_raised"] for v in saf_2g.values()) == 0
    assert sum(v["safety_interventions"] for v in saf.values()) > 0, saf
    margins.above("swap closest, teammates at 1 g and monitored", near, 32.0)
    margins.above("swap closest, every vehicle at 2 g", near_2g, 32.0)


def test_without_a_teammate_bound_there_is_no_monitor_and_the_count_stays_zero() -> None:
    path = ROOT / "config" / "scenarios" / "intruder_head_on.yaml"
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    doc.setdefault("controller", {}).update(safety_filter=True, mu=0.0)  # mu = 0: the filter alone acts
    sc = parse_scenario(doc, str(path))
    ctl = make_followers(sc, "nmpcf-m")
    assert all(c.monitor is None for c in ctl)
    s = run_scenario(dataclasses.replace(sc, duration=40.0), "nmpcf-m")
    assert s.meta["safety"]["F1"]["safety_interventions"] > 0
    assert [v["safety_raised"] for v in s.meta["safety"].values()] == [0] * len(sc.followers)


# --- the IMM's manoeuvring probability (controller.safety_teammate_maneuver_probability) ----------------------------

def test_a_track_the_imm_calls_manoeuvring_raises_that_teammate_before_its_estimate_does() -> None:
    static = np.array([TEAM, TEAM, OTHER])
    mon = TeammateMonitor(static, TEAM, OTHER, HOLD, 17, maneuver_probability=0.2)
    est, acc = _quiet()
    assert mon.bounds(0.0, est, acc, np.array([0.05, 0.2, 0.9])) is mon.static  # at the threshold: quiet
    assert mon.bounds(0.1, est, acc, np.array([0.05, 0.21, 0.9])).tolist() == [TEAM, OTHER, OTHER]  # row 1 raised
    mon = TeammateMonitor(static, TEAM, OTHER, HOLD, 17, maneuver_probability=0.2)
    assert mon.bounds(0.0, est, acc, np.array([np.nan, 0.0, 0.0])).tolist() == [OTHER, TEAM, OTHER]  # not finite
    mon = TeammateMonitor(static, TEAM, OTHER, HOLD, 17, maneuver_probability=0.2)
    assert mon.bounds(0.0, est, acc, None) is mon.static  # a single filter per track: no probabilities
    off = TeammateMonitor(static, TEAM, OTHER, HOLD, 17)  # without the key the probabilities are not read
    assert off.bounds(0.0, est, acc, np.array([1.0, 1.0, 1.0])) is off.static


def test_the_maneuver_probability_key_is_refused_in_one_line_where_it_cannot_watch(root) -> None:
    from nmpc_formation.core.errors import ScenarioError

    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"].update(safety_filter=True, safety_teammate_maneuver_probability=0.2)
    for extra, key, why in (({}, "controller.safety_teammate_maneuver_probability", "without a teammate bound"),
                            ({"safety_teammate_accel_max_mps2": TEAM, "safety_teammate_maneuver_probability": 0.0},
                             "controller.safety_teammate_maneuver_probability", "a probability in (0, 1]"),
                            ({"safety_teammate_accel_max_mps2": TEAM, "safety_teammate_maneuver_probability": 1.5},
                             "controller.safety_teammate_maneuver_probability", "a probability in (0, 1]")):
        doc = yaml.safe_load(yaml.safe_dump(raw))
        doc["controller"].update(extra)
        try:
            parse_scenario(doc, "paper.yaml")
        except ScenarioError as exc:
            assert f"key '{key}'" in str(exc) and why in str(exc) and "\n" not in str(exc), str(exc)
        else:
            raise AssertionError(f"{extra} was accepted")
    doc = yaml.safe_load(yaml.safe_dump(raw))
    doc["controller"]["safety_teammate_accel_max_mps2"] = TEAM
    doc["estimator"] = {"maneuver_jerk_psd_m2ps5": 0.0}
    try:
        parse_scenario(doc, "paper.yaml")
    except ScenarioError as exc:
        assert "single filter per track" in str(exc) and "\n" not in str(exc)
    else:
        raise AssertionError("accepted with a single filter per track")
    doc["estimator"] = {}
    sc = parse_scenario(doc, "paper.yaml")
    assert sc.controller.safety_teammate_maneuver_probability == 0.2


def test_in_the_radio_less_swap_the_imm_raises_teammates_more_often_and_separation_is_kept(root, margins) -> None:
    """four_followers_swap.yaml, NMPCF-M (no intents: the estimate alone watched the bound), 1x noise, seed 0, the
    filter on with teammates at 1 g: with the IMM watching too (0.2) teammates are raised at about three times as
    many steps (measured 1272 against 419) and no follower comes near R_c either way (46.2 / 47.0 m).
    config/campaigns/teammate_maneuver.yaml has the 120 flights: it costs terminal error there."""
    raw = yaml.safe_load((root / "config" / "scenarios" / "four_followers_swap.yaml").read_text(encoding="utf-8"))
    raw["sensors"] = {"range_noise_m": 1.0, "los_noise_deg": 0.5, "dropout_probability": 0.1, "rates": "estimated"}
    raw["controller"].update(safety_filter=True, safety_teammate_accel_max_mps2=TEAM)
    raised = {}
    for p in (None, 0.2):
        raw["controller"]["safety_teammate_maneuver_probability"] = p
        sc = parse_scenario(raw, "four_followers_swap.yaml")
        s = run_scenario(sc, "nmpcf-m", seed=0)
        raised[p] = sum(v["safety_raised"] for v in s.meta["safety"].values())
        d = min_pair_distance(s.states)[:, 1:]
        margins.above(f"swap, IMM {p}: closest to a follower (m)", float(d.min()), 30.0)
    margins.above("swap: teammate-steps raised, with the IMM / without", raised[0.2] / raised[None], 2.0)
