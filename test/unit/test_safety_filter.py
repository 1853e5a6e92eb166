"""The safety filter (core.safety_filter, docs/safety_filter.md): what it guarantees, and where it says it cannot."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from nmpc_formation.core.dynamics import rk4_step, state_from_velocity
from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.follower import FollowerConfig, FollowerController, Measurement
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.results import results_json
from nmpc_formation.core.safety_filter import SafetyFilter, SafetySettings
from nmpc_formation.core.scenario import SensorModel, load_scenario, parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.solver import SolverSettings

G = 9.81
R_C = 30.0


def _filter(**kw: float) -> SafetyFilter:
    base = {"collision_radius": R_C, "u_max": 2 * G, "speed_min": 15.0, "speed_max": 60.0, "dt": 0.1}
    return SafetyFilter(SafetySettings(**{**base, **kw}))


def _relative(own: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative position (1, 2) and velocity (1, 2) of other (4,) seen from own (4,) (true states)."""
    vo = other[2] * np.array([math.cos(other[3]), math.sin(other[3])])
    vf = own[2] * np.array([math.cos(own[3]), math.sin(own[3])])
    return (other[:2] - own[:2])[None], (vo - vf)[None]


def _encounter(safe: SafetyFilter | None, own: np.ndarray, other: np.ndarray, seconds: float,
               steer: float = 0.0) -> tuple[float, int, int]:
    """One follower flying straight (raw command 0) against a scripted vehicle flying straight (or turning at
    ``steer`` m/s^2 normal), truth by RK4: (closest distance [m], steps changed, steps infeasible)."""
    closest, active, infeasible = math.inf, 0, 0
    for _ in range(int(round(seconds / 0.1))):
        cmd = np.zeros(2)
        if safe is not None:
            pos, vel = _relative(own, other)
            cmd, st = safe.filter(cmd, own[2:], pos, vel, np.zeros((1, 2, 2)))
            active += st.active
            infeasible += st.infeasible
        team = rk4_step(np.stack([own, other]), np.stack([cmd, [0.0, steer]]), 0.1)
        own, other = team[0], team[1]
        closest = min(closest, float(np.hypot(*(other[:2] - own[:2]))))
    return closest, active, infeasible


def test_a_head_on_vehicle_the_raw_command_flies_into_is_kept_outside_r_c() -> None:
    own = state_from_velocity(30.0, 0.0, 0.0, 0.0)
    other = state_from_velocity(-30.0, 0.0, 600.0, 2.0)  # 2 m off the line: the raw command passes at 2 m
    raw, _, _ = _encounter(None, own, other, 20.0)
    kept, active, infeasible = _encounter(_filter(), own, other, 20.0)
    assert raw < 3.0
    # measured 30.98 m (30.95-31.05 m for 0-10 m off the line): a minimal change rides the barrier, whose
    # first sample (0.1 s ahead) binds at closest approach. At 60 m/s closing the 1.5 s backups against a 2 g
    # other become infeasible for 4-7 steps (its best effort, clear longest, kept R_c); docs/safety_filter.md
    assert kept > R_C, kept
    assert active > 0 and infeasible < active


def test_the_filter_is_a_pass_through_bit_for_bit_when_nothing_is_near() -> None:
    rng = np.random.default_rng(1)
    safe = _filter()
    for _ in range(200):
        cmd = rng.uniform(-2 * G, 2 * G, 2)
        far = rng.uniform(-1.0, 1.0, (3, 2)) * 1e4 + np.sign(rng.uniform(-1, 1, (3, 2))) * 2000.0
        out, st = safe.filter(cmd, np.array([rng.uniform(20, 50), rng.uniform(-3, 3)]), far,
                              rng.normal(0, 10, (3, 2)), np.zeros((3, 2, 2)))
        assert out.tobytes() == cmd.tobytes() and not st.active and not st.infeasible and st.barrier == math.inf


def test_a_formation_neighbour_at_60_m_is_checked_and_the_command_passes_unchanged() -> None:
    """Parallel flight 60 m abeam, same speed: near enough to be checked, far enough for a 2 g neighbour."""
    cmd = np.array([0.37, -1.25])
    out, st = _filter().filter(cmd, np.array([30.0, 0.3]), np.array([[0.0, 60.0]]), np.zeros((1, 2)),
                               np.eye(2)[None])
    assert out.tobytes() == cmd.tobytes() and st.near == 1 and st.barrier > 0.0 and not st.active


def _in_envelope(out: np.ndarray, v: float) -> bool:
    lo, hi = (min(15.0, v) - v) / 0.1, (max(60.0, v) - v) / 0.1
    return bool(np.all(np.isfinite(out)) and np.all(np.abs(out) <= 2 * G) and lo - 1e-9 <= out[0] <= hi + 1e-9)


def test_the_output_is_finite_and_in_the_envelope_for_random_and_adversarial_inputs() -> None:
    rng = np.random.default_rng(7)
    safe = _filter()
    bad = [np.nan, np.inf, -np.inf, 0.0, 1e300, -1e300, 1e-300]
    refused = 0
    for i in range(300):
        m = int(rng.integers(0, 4))
        cmd = rng.normal(0, 30, 2)
        pos = rng.normal(0, 80, (m, 2))
        vel = rng.normal(0, 50, (m, 2))
        cov = rng.normal(0, 5, (m, 2, 2))
        v = float(rng.uniform(0, 80))
        if i % 3 == 0 and m:  # poison some entries
            for arr in (cmd, pos, vel, cov):
                flat = arr.reshape(-1)
                flat[int(rng.integers(0, flat.size))] = bad[int(rng.integers(0, len(bad)))]
        if i % 7 == 0 and m:
            pos[0] = 0.0  # zero range
        out, st = safe.filter(cmd, np.array([v, rng.uniform(-4, 4)]), pos, vel, cov)
        assert _in_envelope(out, v), (i, cmd, out)
        assert all(isinstance(x, bool) for x in (st.active, st.infeasible, st.envelope)), st
        assert all(isinstance(x, int) and not isinstance(x, bool) for x in (st.vehicle, st.near, st.ignored)), st
        assert isinstance(st.barrier, float), st
        refused += st.barrier < 0.0 and st.near > 0
    assert refused > 10  # the types are checked where the filter refused the command, not only where it passed
    out, st = safe.filter(np.array([np.nan, 5.0]), np.array([np.nan, 0.0]), np.zeros((1, 2)), np.zeros((1, 2)),
                          np.full((1, 2, 2), np.nan))
    assert np.all(np.isfinite(out)) and st.infeasible and st.barrier == -math.inf


@pytest.mark.parametrize("kw", [{}, {"other_accel_max": 0.5}, {"lag_t": 0.6, "lag_n": 0.7, "teammate_horizon": 1.0}])
def test_the_barrier_does_not_depend_on_the_backup_it_starts_from(kw: dict[str, float]) -> None:
    """The barrier tries the last step's best backup first (the others are then left early); the result must be
    the largest (kept, h) at the lowest backup index whatever the start: here on random scenes and on mirrored ones,
    where turning left and right tie exactly against different vehicles."""
    rng = np.random.default_rng(11)
    safe = SafetyFilter(SafetySettings(collision_radius=R_C, u_max=2 * G, speed_min=15.0, speed_max=60.0, dt=0.1,
                                       horizon=3.0, **kw), teammates=1)
    mirror = np.array([1.0, -1.0])
    scenes = []
    for i in range(120):
        m = int(rng.integers(1, 4))
        pos, vel = rng.normal(0, 70, (m, 2)), rng.normal(0, 30, (m, 2))
        if i % 2:  # random
            scenes.append((rng.normal(0, 10, 2), np.array([rng.uniform(20, 50), rng.uniform(-3, 3)]), pos, vel))
        else:  # each vehicle and its mirror image across the follower's track: the turns tie, their vehicles differ
            scenes.append((np.array([rng.normal(0, 10), 0.0]), np.array([rng.uniform(20, 50), 0.0]),
                           np.vstack([pos, pos * mirror]), np.vstack([vel, vel * mirror])))
    near = changed = 0
    for cmd, own, pos, vel in scenes:
        cov = np.zeros((pos.shape[0], 2, 2))
        outs = []
        for first in range(9):
            safe._work(pos.shape[0]).stat[6] = first
            out, st = safe.filter(cmd, own, pos, vel, cov, flown=np.array([1.0, 0.0]))
            outs.append((out.tolist(), tuple(st)))
        assert all(o == outs[0] for o in outs), (cmd, own, pos, vel, outs)
        near += outs[0][1][4] > 0
        changed += outs[0][1][0]
    assert near > 60 and changed > 20  # the barrier was computed, and refused commands, in many of the scenes


@pytest.mark.parametrize("kw", [{}, {"a_t_min": -0.5, "a_t_max": 0.7, "a_n_max": 9.81, "lag_t": 0.6, "lag_n": 0.7}])
def test_the_followers_one_call_is_the_filter_on_its_relative_tracks_bit_for_bit(kw: dict[str, float]) -> None:
    """``filter_tracks`` (the follower's every step: polar tracks in, one compiled call) against ``filter`` on
    ``relative_tracks`` of the rows not lost: the same command bytes and status, the vehicle a row of the tracks;
    formation neighbours, intruders at any range, lost rows, exact and noisy tracks, poisoned entries."""
    from nmpc_formation.core.safety_filter import relative_tracks

    rng = np.random.default_rng(11)
    safe = _filter(**kw)
    bad = [np.nan, np.inf, -np.inf, 0.0, 1e300]
    acted = near = 0
    for i in range(400):
        m = int(rng.integers(1, 6))
        states = np.column_stack([rng.uniform(0.0, 160.0, m), rng.uniform(-4, 4, m), rng.normal(0, 20, m),
                                  rng.normal(0, 0.3, m), rng.uniform(15, 45, m), rng.uniform(-4, 4, m)])
        root = rng.normal(0, 1.5, (m, 6, 6))
        cov = None if i % 4 == 0 else root @ root.transpose(0, 2, 1)
        lost = rng.uniform(size=m) < 0.25
        cmd = rng.normal(0, 8, 2)
        flown = rng.normal(0, 3, 2)
        if i % 5 == 0:
            flat = states.reshape(-1)
            flat[int(rng.integers(0, flat.size))] = bad[int(rng.integers(0, len(bad)))]
        own = np.array([rng.uniform(10, 70), rng.uniform(-4, 4)])
        out, st = safe.filter_tracks(cmd, own, states, cov, lost, flown=flown)
        seen = ~lost
        pos, vel, pcov, vcov = relative_tracks(states[seen, :4], states[seen, 4:6], own,
                                               None if cov is None else cov[seen, :4, :4])
        ref, rst = safe.filter(cmd, own, pos, vel, pcov, vel_cov=vcov, flown=flown)
        assert out.tobytes() == ref.tobytes(), i
        rows = np.flatnonzero(seen)
        assert st._replace(vehicle=-1) == rst._replace(vehicle=-1), (i, st, rst)
        assert st.vehicle == (-1 if rst.vehicle < 0 else int(rows[rst.vehicle])), i
        acted += st.active
        near += st.near > 0
    assert acted > 40 and near > 200, (acted, near)  # both paths of the filter compared, not only the pass


def test_zero_range_is_flagged_infeasible_and_its_best_effort_is_in_the_envelope() -> None:
    out, st = _filter().filter(np.zeros(2), np.array([30.0, 0.0]), np.zeros((1, 2)), np.zeros((1, 2)),
                               np.zeros((1, 2, 2)))
    assert st.infeasible and st.barrier < 0.0 and _in_envelope(out, 30.0)


def test_an_intruder_faster_than_the_follower_is_flagged_infeasible() -> None:
    """A 150 m/s intruder from behind, 300 m back on the follower's line, steering at it at 2 g: the follower
    (at most 60 m/s) cannot keep it out; the filter says so every step it cannot."""
    own = state_from_velocity(30.0, 0.0, 0.0, 0.0)
    intruder = state_from_velocity(150.0, 0.0, -300.0, 5.0)
    _, active, infeasible = _encounter(_filter(), own, intruder, 4.0)
    assert infeasible > 0 and active > 0


def test_a_vehicle_seen_too_late_is_flagged_and_counted_by_the_follower() -> None:
    """A vehicle first measured 40 m ahead closing at 60 m/s: no manoeuvre keeps a 2 g one out; the follower's
    output says so and counts it."""
    solver = SolverSettings(safety_filter=True, horizon=10)
    ctl = FollowerController(FollowerConfig("F1", ("leader", "F2", "X"), solver=solver, sigma_range=0.0,
                                            sigma_los=0.0))
    polar = np.array([[200.0, math.pi, 0.0, 0.0], [np.nan] * 4, [40.0, 0.0, -60.0, 0.0]])  # F2 not measured
    out = ctl.step(Measurement(t=0.0, own=np.array([30.0, 0.0]), polar=polar,
                               valid=np.array([True, False, True])), rho_d=200.0, theta_d=0.0)
    assert out.safety is not None and out.safety.infeasible and out.safety.vehicle == 2  # X, in config.others
    assert out.safety_infeasible == 1 and ctl.safety_infeasible == 1
    assert np.all(np.isfinite(out.command)) and np.all(np.abs(out.command) <= solver.u_max)
    assert out.intent.accel[0].tobytes() == out.command.tobytes()  # the others hear what is flown


def _four_followers(root, **controller: object):
    sc = load_scenario(root / "config" / "scenarios" / "four_followers.yaml")
    return dataclasses.replace(sc, duration=110.0,  # the swap is at 100-110 s
                               controller=dataclasses.replace(sc.controller, **controller))


def _pursuit(own: np.ndarray, other: np.ndarray, n: float = 4.0) -> np.ndarray:
    """Proportional navigation of ``other`` at ``own``: a_N = n closing-speed LOS-rate, at most 2 g, a_T = 0."""
    dx, dy = own[0] - other[0], own[1] - other[1]
    rho2 = max(dx * dx + dy * dy, 1e-6)
    dvx = own[2] * math.cos(own[3]) - other[2] * math.cos(other[3])
    dvy = own[2] * math.sin(own[3]) - other[2] * math.sin(other[3])
    closing = -(dx * dvx + dy * dvy) / math.sqrt(rho2)
    return np.array([0.0, float(np.clip(n * max(closing, 1.0) * (dx * dvy - dy * dvx) / rho2, -2 * G, 2 * G))])


def _chased(speed: float, start: tuple[float, float], heading: float) -> tuple[float, int | None, int | None]:
    """The follower (filter on, raw command 0, 30 m/s) chased for 40 s: (closest [m], first infeasible step,
    first step below R_c)."""
    own, other = state_from_velocity(30.0, 0.0, 0.0, 0.0), np.array([*start, speed, heading])
    safe = _filter()
    closest, first_inf, first_below = math.inf, None, None
    for k in range(400):
        pos, vel = _relative(own, other)
        cmd, st = safe.filter(np.zeros(2), own[2:], pos, vel, np.zeros((1, 2, 2)))
        if st.infeasible and first_inf is None:
            first_inf = k
        team = rk4_step(np.stack([own, other]), np.stack([cmd, _pursuit(own, other)]), 0.1)
        own, other = team[0], team[1]
        d = float(np.hypot(*(other[:2] - own[:2])))
        closest = min(closest, d)
        if d < R_C and first_below is None:
            first_below = k
    return closest, first_inf, first_below


@pytest.mark.parametrize("speed", [25.0, 40.0, 60.0, 80.0])
@pytest.mark.parametrize(("start", "heading"), [((800.0, 0.0), math.pi), ((0.0, 500.0), -math.pi / 2),
                                                ((-400.0, 0.0), 0.0)], ids=["head-on", "abeam", "behind"])
def test_an_intruder_that_steers_at_the_follower_at_2_g(speed: float, start: tuple[float, float],
                                                      heading: float) -> None:
    """The bound the filter assumes, used against it: proportional navigation at 2 g. Slower than the
    follower's top speed (60 m/s) it is kept outside R_c from every side (measured 30.9-400 m; the raw
    command is hit at 0-2.5 m); as fast or faster it can get in (head-on at 60 m/s: 17.0 m), but never
    before the filter has said it cannot keep it out (infeasible 20 steps or more before)."""
    closest, first_inf, first_below = _chased(speed, start, heading)
    if speed < 60.0:
        assert closest > R_C, closest
    else:
        assert first_below is None or (first_inf is not None and first_inf < first_below), (first_inf, first_below)


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_the_head_on_swap_without_the_collision_term_keeps_r_c_with_the_filter(root, mode: str) -> None:
    """four_followers.yaml to 110 s with mu = 0: F3 and F4 fly into each other (1.0 / 1.2 m); with the filter
    (defaults, 2 g others, 1.5 s backups) the closest pair keeps R_c (measured 32.2 / 31.4 m: the filter lets
    them come to the barrier, it does not add a buffer)."""
    seps = {}
    for on in (False, True):
        sc = _four_followers(root, mu=0.0, safety_filter=on)
        s = run_scenario(sc, mode)
        seps[on] = min(m["team_min_distance_m"] for m in mission_metrics(sc, s.states, s.commands))
        if on:
            assert sum(v["safety_interventions"] for v in s.meta["safety"].values()) > 0
    assert seps[False] < 10.0 and seps[True] > R_C, seps


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_the_filter_never_acts_in_the_papers_scenario(paper, mode: str) -> None:
    """Table 4 with the filter on: 0 interventions, every state and command bit for bit the same."""
    on = dataclasses.replace(paper, controller=dataclasses.replace(paper.controller, safety_filter=True))
    a, b = run_scenario(paper, mode), run_scenario(on, mode)
    assert all(v == {"safety_interventions": 0, "safety_infeasible": 0, "safety_raised": 0}
               for v in b.meta["safety"].values())
    assert a.states.tobytes() == b.states.tobytes() and a.commands.tobytes() == b.commands.tobytes()


def test_the_safety_keys_are_validated_like_every_other_key(root) -> None:
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"]["safety_filter"] = True
    raw["controller"]["safety_horizon_s"] = 2.5
    sc = parse_scenario(raw, "paper.yaml")
    assert sc.controller.safety_filter is True and sc.controller.safety_horizon == 2.5
    for key, value in (("safety_filter", "yes"), ("safety_filter", 1), ("safety_horizon_s", 0),
                       ("safety_sigma_k", 11), ("safety_other_accel_max_mps2", -1)):
        bad = {**raw, "controller": {**raw["controller"], key: value}}
        with pytest.raises(ScenarioError) as exc:
            parse_scenario(bad, "paper.yaml")
        assert str(exc.value).startswith(f"scenario paper.yaml: key 'controller.{key}' = {value!r}: must be")
        assert "\n" not in str(exc.value)


def _with_intruder(root, mu: float, on: bool):
    """paper.yaml to 40 s with X1 flying at 40 m/s head-on through where F1 is at 30 s when it does not avoid."""
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["controller"] = {**raw.get("controller", {}), "mu": mu, "safety_filter": on}
    raw["intruders"] = {"X1": {"initial": [-15.24121321257754, -36.982501535303854, 1285.2705728852138,
                                           1708.112375900154]}}  # from F1's flight with mu = 0 (t = 30 s)
    return dataclasses.replace(parse_scenario(raw, "paper.yaml"), duration=40.0)


def test_an_intruder_is_flown_measured_and_its_closest_approach_reported(root) -> None:
    """No intent, no reaction: without the collision term and the filter it flies through F1 (1e-11 m); the
    filter keeps it outside R_c (measured 30.92 m, 21 steps changed, 8 infeasible); with mu = 1e4 the NMPC
    alone keeps 43.7 m and the filter does not act. The follower tracks it like any vehicle (its sensor)."""
    seen = {}
    for mu, on in ((0.0, False), (0.0, True), (1e4, True)):
        sc = _with_intruder(root, mu, on)
        s = run_scenario(sc, "nmpcf-m")
        assert s.names == ("leader", "F1", "F2", "X1") and s.states.shape[1] == 4 and s.estimate.shape[2:] == (3, 2)
        seen[(mu, on)] = s.meta["intruders"]["X1"]
        assert results_json(sc, s, "nmpcf-m")["intruders"] == s.meta["intruders"]  # formation-sim --json
        assert seen[(mu, on)]["follower"] == "F1"
        if on:
            counts = s.meta["safety"]["F1"]
            assert (counts["safety_interventions"] > 0) == (mu == 0.0), counts
    assert seen[(0.0, False)]["min_distance_m"] < 3.0
    assert seen[(0.0, True)]["min_distance_m"] > R_C, seen
    assert seen[(1e4, True)]["min_distance_m"] > R_C + 5.0, seen


def test_intruders_are_validated_like_every_other_vehicle(root) -> None:
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    ok = {**raw, "intruders": {"X1": {"initial": [30, 0, 0, 500],
                                      "acceleration": {"normal": {"type": "constant", "value": 2.0}}}}}
    (x,) = parse_scenario(ok, "paper.yaml").intruders
    assert x.name == "X1" and x.profile.at(3.0).tolist() == [0.0, 2.0]
    for bad, key in ((["F1"], "intruders.F1"), (["X1", "speed"], "intruders.X1.speed"),
                     (["X1", "initial"], "intruders.X1.initial"), (["2X"], "intruders.2X")):
        d = {**raw, "intruders": {bad[0]: {"initial": [30, 0, 0, 500]}}}
        if len(bad) == 2:
            d["intruders"][bad[0]][bad[1]] = [0, 0, 0, 0] if bad[1] == "initial" else 1
        with pytest.raises(ScenarioError) as exc:
            parse_scenario(d, "paper.yaml")
        assert f"key '{key}'" in str(exc.value) and "\n" not in str(exc.value), str(exc.value)


def test_a_failed_follower_flies_on_straight_and_its_neighbour_is_kept_clear(root) -> None:
    """followers.F1.fails_at_s: 100 (mission III begins: F2 moves up from 140 m behind the leader to beside it):
    F1 flies on straight with command 0 and sends nothing. F2 drifts into it without the collision term (9.9 m);
    the filter keeps R_c (measured 30.96 m, 121 steps changed, none infeasible); with mu = 1e4 the NMPC alone
    keeps 35.0 m and the filter stays idle."""
    raw = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text(encoding="utf-8"))
    raw["followers"]["F1"]["fails_at_s"] = 100.0
    sep, changed = {}, {}
    for mu, on in ((0.0, False), (0.0, True), (1e4, True)):
        raw["controller"].update(mu=mu, safety_filter=on)
        sc = dataclasses.replace(parse_scenario(raw, "paper.yaml"), duration=120.0)
        s = run_scenario(sc, "nmpcf-m")
        assert np.all(s.commands[1000:, 1] == 0.0) and np.all(s.iterations[1000:, 0] == 0)
        assert np.all(s.states[1000:, 1, 2] == s.states[1000, 1, 2])  # speed held
        sep[(mu, on)] = float(np.hypot(*(s.states[:, 1, :2] - s.states[:, 2, :2]).T).min())
        changed[(mu, on)] = s.meta["safety"].get("F2", {}).get("safety_interventions", 0)
    assert sep[(0.0, False)] < 20.0 and sep[(0.0, True)] > R_C and sep[(1e4, True)] > R_C, sep
    assert changed[(0.0, True)] > 0, changed  # (idle at mu = 1e4 here, but 35 m is where it can act: not pinned)


def test_noisy_head_on_swaps_without_the_collision_term_keep_r_c_with_the_filter_over_seeds(root) -> None:
    """four_followers.yaml on noisy sensors (range 1 m, LOS 0.5 deg, 10 % dropout, rates estimated), mu = 0, the
    filter on, NMPCF-M, noise seeds 0-5. Measured over seeds 0-11: closest 34.1 m, median 38.9 m (without the filter
    0.5-5.2 m, and 4 of the 12 flights ended in a tracker or solver error after the collision; with mu = 1e4 and
    no filter 35.1 / 39.8 m, with both 37.9 / 42.2 m)."""
    sensors = SensorModel(range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1, rates="estimated")
    sc = dataclasses.replace(_four_followers(root, mu=0.0, safety_filter=True), sensors=sensors)
    seps = []
    for seed in range(6):
        s = run_scenario(sc, "nmpcf-m", seed=seed)
        seps.append(min(m["team_min_distance_m"] for m in mission_metrics(sc, s.states, s.commands)))
    assert min(seps) > R_C and np.median(seps) > R_C + 5.0, seps


def test_a_command_limited_to_the_speed_envelope_is_counted_as_changed() -> None:
    """eight_followers.yaml, NMPCF-M: F7 at 59.95 m/s is commanded a_T = 1.08 m/s^2 (the NMPC's speed bound is a
    penalty: without the filter it flies 60.25 m/s); the filter limits a_T so the step ends at 60 m/s. That is a
    change, and counted as one (before, it was flown silently: the flight differed with 0 interventions)."""
    safe = _filter()
    cmd = np.array([1.07894475, 2.40601941])
    out, st = safe.filter(cmd, np.array([59.95460742354128, 0.3]), np.zeros((0, 2)), np.zeros((0, 2)),
                          np.zeros((0, 2, 2)))
    assert out[0] == pytest.approx((60.0 - 59.95460742354128) / 0.1) and out[1] == cmd[1]
    assert st.active and st.envelope and not st.infeasible and st.barrier == math.inf
    near = np.array([[60.0, 0.0]]), np.array([[0.0, 0.0]]), np.zeros((1, 2, 2))  # a neighbour checked, not in danger
    out, st = safe.filter(cmd, np.array([59.95460742354128, 0.0]), *near)
    assert st.active and st.envelope and st.near == 1 and st.barrier >= 0.0
    out, st = safe.filter(cmd, np.array([30.0, 0.0]), *near)
    assert out.tobytes() == cmd.tobytes() and not st.active and not st.envelope
