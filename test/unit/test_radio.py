"""The radio that delays and loses (issue 28): the channel model, and what it does to a flight in-process."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nmpc_formation.core.follower import FollowerController, Intent, align_intent
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.radio import IntentReceiver, Link, delay_steps, mean_loss
from nmpc_formation.core.scenario import Scenario, parse_scenario
from nmpc_formation.core.scenario.model import Burst, RadioModel
from nmpc_formation.core.simulator import run_scenario


def _losses(model: RadioModel, n: int, seed: int = 0, sender: str = "leader", receiver: str = "F1") -> np.ndarray:
    link = Link(model, seed, sender, receiver)
    return np.array([link.lost(j) for j in range(n)])


def _runs(lost: np.ndarray) -> np.ndarray:
    """Lengths of the runs of consecutive losses."""
    edges = np.diff(np.concatenate(([0], lost.astype(int), [0])))
    return np.nonzero(edges == -1)[0] - np.nonzero(edges == 1)[0]


# --- the channel model ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("latency", "dt", "steps"), [(0.0, 0.1, 0), (0.1, 0.1, 1), (0.3, 0.1, 3), (0.25, 0.1, 3),
                                                       (1.0, 0.1, 10), (0.3, 0.05, 6), (1e-12, 0.1, 0)])
def test_latency_is_rounded_up_to_whole_steps(latency: float, dt: float, steps: int) -> None:
    assert delay_steps(latency, dt) == steps


@pytest.mark.parametrize("p", [0.1, 0.3, 0.8])
def test_independent_loss_rate_is_within_binomial_bounds(p: float) -> None:
    n = 20000
    lost = _losses(RadioModel(loss_probability=p), n)
    sigma = math.sqrt(n * p * (1 - p))
    assert abs(lost.sum() - n * p) < 5 * sigma


def test_no_loss_and_total_loss() -> None:
    assert not _losses(RadioModel(), 1000).any()
    assert _losses(RadioModel(loss_probability=1.0), 1000).all()


def test_bursts_are_longer_than_independent_losses_of_the_same_rate() -> None:
    burst = RadioModel(burst=Burst(p_good_to_bad=0.02, p_bad_to_good=0.1, loss_bad=1.0))
    rate = mean_loss(burst)
    assert rate == pytest.approx(1 / 6)
    n = 60000
    b = _losses(burst, n)
    ind = _losses(RadioModel(loss_probability=rate), n)
    # the same mean loss (the chain's is noisier: spells of ~10, about 1000 of them)
    assert abs(b.mean() - rate) < 0.03 and abs(ind.mean() - rate) < 5 * math.sqrt(rate * (1 - rate) / n)
    assert _runs(b).mean() > 7.0  # 1 / p_bad_to_good = 10
    assert _runs(ind).mean() < 1.5  # 1 / (1 - 1/6) = 1.2
    assert _runs(b).max() > 3 * _runs(ind).max()


def test_losses_are_deterministic_per_seed_and_link_and_do_not_depend_on_the_order_asked() -> None:
    model = RadioModel(loss_probability=0.3, burst=Burst())
    a = _losses(model, 2000, seed=7)
    assert np.array_equal(a, _losses(model, 2000, seed=7))
    link = Link(model, 7, "leader", "F1")
    backwards = [link.lost(j) for j in reversed(range(2000))]
    assert np.array_equal(a, backwards[::-1])
    assert not np.array_equal(a, _losses(model, 2000, seed=8))
    assert not np.array_equal(a, _losses(model, 2000, seed=7, receiver="F2"))  # each link its own channel
    assert not np.array_equal(a, _losses(model, 2000, seed=7, sender="F2"))


def test_receiver_keeps_the_newest_arrived_and_drops_it_past_the_age_bound() -> None:
    model = RadioModel(latency_s=0.2, loss_probability=1e-9, intent_max_age_s=0.5)
    rx = IntentReceiver(model, 0, "F1", "leader", 0.1)
    sent = {j: Intent(0.1 * j, 0.1, np.full((5, 2), float(j))) for j in range(10)}
    assert rx.arriving(5, "leader") == 3 and rx.arriving(5, "F2") == 2  # the others' of k-1, then the delay
    assert rx.deliver(1, 0.1, ["leader"], {}) == {}
    got = rx.deliver(4, 0.4, ["leader"], {"leader": sent[2]})
    assert got["leader"] is sent[2]
    for k in range(5, 8):  # nothing arrives: the held one is used while at most 0.5 s old
        got = rx.deliver(k, 0.1 * k, ["leader"], {})
        assert ("leader" in got) == (0.1 * k - 0.2 <= 0.5 + 1e-9)
    rx.clear()
    assert rx.deliver(8, 0.8, ["leader"], {}) == {}


def test_realtime_buffered_intents_wait_for_their_latency_and_are_judged_once() -> None:
    """Realtime across processes (deliver_buffered): an intent that came early waits for its step; each is judged by
    its link once (the same losses as lockstep's), a late arrival newer than the held one is still used."""
    model = RadioModel(latency_s=0.3, loss_probability=0.4, intent_max_age_s=10.0)
    rx, ref = IntentReceiver(model, 7, "F1", "leader", 0.1), Link(model, 7, "leader", "F1")
    sent = {j: Intent(0.1 * j, 0.1, np.full((5, 2), float(j))) for j in range(60)}
    buffers: dict[str, dict[int, Intent]] = {"leader": {}}
    used = []
    for k in range(60):
        buffers["leader"][k] = sent[k]  # DDS brings the leader's intent of step k at once
        got = rx.deliver_buffered(k, 0.1 * k, ["leader"], buffers)
        assert all(j > k - 3 for j in buffers["leader"])  # judged ones left, the 3 younger ones wait
        used.append(round(got["leader"].t0 / 0.1) if "leader" in got else None)
    for k, j in enumerate(used):  # the newest kept intent of a step <= k - 3, as a lockstep receiver holds
        kept = [i for i in range(0, k - 2) if not ref.lost(i)]
        assert j == (kept[-1] if kept else None), k
    assert rx.lost_count["leader"] == sum(ref.lost(i) for i in range(57)) >= 10
    rx = IntentReceiver(dataclasses.replace(model, loss_probability=0.0), 7, "F1", "leader", 0.1)
    buffers = {"leader": {5: sent[5], 11: sent[11]}}  # 11 came early: it waits until step 14
    assert rx.deliver_buffered(10, 1.0, ["leader"], buffers)["leader"] is sent[5] and list(buffers["leader"]) == [11]
    buffers["leader"][8] = sent[8]  # step 8's came late (after step 11's): newer than the held 5, so used
    assert rx.deliver_buffered(12, 1.2, ["leader"], buffers)["leader"] is sent[8]
    buffers["leader"][6] = sent[6]  # older than the held one: judged, not used
    assert rx.deliver_buffered(13, 1.3, ["leader"], buffers)["leader"] is sent[8]
    assert rx.deliver_buffered(14, 1.4, ["leader"], buffers)["leader"] is sent[11] and buffers["leader"] == {}


# --- in-process ---------------------------------------------------------------------------------------------------
def _record(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, float, dict, object]]:
    """Every follower step of the next runs: (follower, t, intents given, output)."""
    calls: list[tuple[str, float, dict, object]] = []
    step = FollowerController.step

    def spy(self, meas, rho_d, theta_d, intents=None):  # type: ignore[no-untyped-def]
        out = step(self, meas, rho_d, theta_d, intents)
        calls.append((self.config.name, meas.t, dict(intents or {}), out))
        return out

    monkeypatch.setattr(FollowerController, "step", spy)
    return calls


def _with(sc: Scenario, duration: float, **radio: object) -> Scenario:
    return dataclasses.replace(sc, duration=duration, radio=RadioModel(**radio))  # type: ignore[arg-type]


def test_with_latency_0_3_s_the_used_intent_is_3_steps_old_and_aligned(paper: Scenario, monkeypatch) -> None:
    calls = _record(monkeypatch)
    run_scenario(_with(paper, 5.0, latency_s=0.3), "nmpcf")
    dt, n = paper.controller.dt, paper.controller.horizon
    for name, t, intents, out in calls:
        k = round(t / dt)
        lead = intents.get("leader")
        assert (lead is None) == (k < 3)
        other = intents.get("F2" if name == "F1" else "F1")
        assert (other is None) == (k < 4)  # the other follower's of k-1, 3 steps late
        if lead is not None:
            assert round((t - lead.t0) / dt) == 3
            assert np.array_equal(out.accel_used[0], align_intent(lead, t, n)[0])
            assert np.array_equal(out.accel_used[0], lead.accel[3])
        if other is not None:
            assert round((t - other.t0) / dt) == 4


def test_an_ideal_radio_hands_out_the_step_s_intents_as_before(paper: Scenario, monkeypatch) -> None:
    """No latency, no loss: the leader's intent of step k and the other follower's of k - 1, until the radio
    fails (and none after it): the rule every published result was flown with."""
    calls = _record(monkeypatch)
    run_scenario(dataclasses.replace(paper, duration=3.0, comm_failure_at=2.0), "auto")
    dt = paper.controller.dt
    for name, t, intents, _ in calls:
        k = round(t / dt)
        if k >= 20:
            assert intents == {}
            continue
        assert intents["leader"].t0 == t
        other = intents.get("F2" if name == "F1" else "F1")
        assert (other is None) == (k == 0)
        if other is not None:
            assert round((t - other.t0) / dt) == 1


def test_absent_keys_change_nothing_bit_for_bit(paper: Scenario) -> None:
    doc = {"name": "x", "duration_s": 1.0, "leader": {"initial": [30, 0, 120, 0], "acceleration": {
        "tangential": {"type": "constant", "value": 0}, "normal": {"type": "constant", "value": 1}}},
        "followers": {"F1": {"initial": [30, 0, 50, -200]}},
        "missions": [{"start_s": 0.0, "end_s": 1.0, "slots": {"F1": {"rho_d_m": 70, "theta_d_deg": -45}}}]}
    absent = parse_scenario(doc)
    given = parse_scenario({**doc, "communication": {"latency_s": 0, "loss_probability": 0.0, "failure_at_s": None}})
    assert absent.radio == given.radio == RadioModel() and absent.radio.ideal
    sc = dataclasses.replace(paper, duration=20.0)
    a, b = run_scenario(sc, "auto"), run_scenario(dataclasses.replace(sc, radio=RadioModel()), "auto")
    assert np.array_equal(a.states, b.states) and np.array_equal(a.commands, b.commands)


def test_with_every_intent_lost_auto_flies_nmpcf_m(paper: Scenario) -> None:
    sc = _with(paper, 30.0, loss_probability=1.0)
    auto, est = run_scenario(sc, "auto"), run_scenario(sc, "nmpcf-m")
    assert not auto.intent_used.any()
    assert np.array_equal(auto.states, est.states) and np.array_equal(auto.commands, est.commands)


def test_an_intent_older_than_the_bound_is_not_used(paper: Scenario) -> None:
    for mode in ("nmpcf", "auto"):
        assert not run_scenario(_with(paper, 5.0, latency_s=0.5, intent_max_age_s=0.4), mode).intent_used.any()
        assert run_scenario(_with(paper, 5.0, latency_s=0.4, intent_max_age_s=0.4), mode).intent_used[4:].all()


def test_in_a_burst_auto_switches_to_the_estimate_after_the_age_bound_and_back(paper: Scenario) -> None:
    """The leader's intent is used at step k iff the newest that arrived is at most intent_max_age_s old."""
    model = RadioModel(burst=Burst(p_good_to_bad=0.02, p_bad_to_good=0.1, loss_bad=1.0), intent_max_age_s=0.5,
                       intent_fade_s=0.2)
    sc = dataclasses.replace(paper, duration=60.0, radio=model)
    s = run_scenario(sc, "auto")
    for i, f in enumerate(("F1", "F2")):
        link = Link(model, sc.seed, "leader", f)
        newest, want = -1, []
        for k in range(sc.steps):
            if not link.lost(k):
                newest = k
            want.append(newest >= 0 and (k - newest) <= 5)
        assert np.array_equal(s.intent_used[:, i], np.array(want))
        assert not all(want) and any(want)  # the burst did switch it


def test_auto_switches_without_a_jump(paper: Scenario, margins) -> None:
    """A burst of lost intents: with the fade the command changes no more near a switch than NMPCF-M's does at
    the same steps (plus a margin); a hard switch (fade 0) jumps."""
    burst = Burst(p_good_to_bad=0.02, p_bad_to_good=0.1, loss_bad=1.0)
    jumps = {}
    ref = run_scenario(dataclasses.replace(paper, duration=40.0), "nmpcf-m")
    d_ref = np.linalg.norm(np.diff(ref.commands[:, 1:], axis=0), axis=2)
    for fade in (0.0, 0.5):
        s = run_scenario(_with(paper, 40.0, burst=burst, intent_fade_s=fade), "auto")
        d = np.linalg.norm(np.diff(s.commands[:, 1:], axis=0), axis=2)
        switch = s.intent_used[1:] != s.intent_used[:-1]
        near = np.zeros_like(switch)
        for k, f in zip(*np.nonzero(switch)):
            near[max(k - 10, 0):k + 11, f] = True
        assert near.any()
        jumps[fade] = (float(d[near].max()), float(d_ref[near].max()))
    margins.below("largest step change near a switch, fade 0.5 s [m/s^2]", jumps[0.5][0], 2.0 * jumps[0.5][1] + 0.5,
                  jumps)
    margins.above("the same with a hard switch [m/s^2]", jumps[0.0][0], jumps[0.5][0] + 0.5, jumps)


def test_a_late_lossy_radio_still_flies_the_formation(paper: Scenario, margins) -> None:
    sc = _with(paper, 150.0, latency_s=0.3, loss_probability=0.3)
    for mode in ("nmpcf", "auto"):
        s = run_scenario(sc, mode)
        ms = mission_metrics(sc, s.states, s.commands)
        margins.above(f"{mode} team min distance", min(m["team_min_distance_m"] for m in ms), 31.0)
        worst = max(e["terminal_range_error_m"] for m in ms for e in m["followers"].values())
        margins.below(f"{mode} worst terminal range error", worst, 5.0)
