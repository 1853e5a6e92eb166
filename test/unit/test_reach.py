"""``core.reach`` and ``controller.safety_teammate_envelope_residual_mps2``: a teammate of the team's airframe is in
its envelope's box, and the filter may use that box besides the disc (docs/safety_filter.md, "Teammates in the
envelope")."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from nmpc_formation.core.errors import ScenarioError
from nmpc_formation.core.reach import envelope_box
from nmpc_formation.core.safety_filter import SafetyFilter, SafetySettings
from nmpc_formation.core.scenario import parse_scenario
from support.paths import ROOT

G = 9.81
CUB = (-0.5, 0.7, 9.81)
TIMES = 0.1 + 0.1 * np.arange(31)  # the filter's samples: dt 0.1 s, 3 s backups


def _fly(v0: float, box: tuple[float, float, float], rng: np.random.Generator, kind: int) -> np.ndarray:
    """(J, 2) the deviation [along, across] of one path within ``box`` from the straight line at TIMES: hard turns
    speeding up or slowing (kind 0, 1), a random bang-bang turn (2), random inputs (3); midpoint steps of 0.005 s."""
    x = y = g = 0.0
    v, h, n, out = v0, 0.005, 0, []
    at, an = 0.0, 0.0
    for t in TIMES:
        while n * h < t - 1e-9:
            if n % 40 == 0:  # a new input every 0.2 s
                at = (box[0], box[1], rng.uniform(box[0], box[1]), rng.uniform(box[0], box[1]))[kind]
                an = (box[2], box[2], rng.choice([-1.0, 1.0]) * box[2], rng.uniform(-box[2], box[2]))[kind]
            v1 = max(v + at * h, 0.0)
            vm = 0.5 * (v + v1)
            g1 = g + an / max(vm, 1e-3) * h
            gm = 0.5 * (g + g1)
            x, y, v, g, n = x + vm * math.cos(gm) * h, y + vm * math.sin(gm) * h, v1, g1, n + 1
        out.append((x - v0 * t, y))
    return np.array(out)


@pytest.mark.parametrize("box", [CUB, (-1.0, 1.0, 9.81), (-2 * G, 2 * G, 2 * G), (-0.2, 5.0, 1.0)])
def test_every_path_in_the_envelope_stays_in_its_box_and_the_hardest_manoeuvres_reach_it(box) -> None:
    rng = np.random.default_rng(3)
    for v0 in (15.0, 31.5, 45.0):
        ext = envelope_box(v0, TIMES, box)
        assert np.all(ext[:, 0] <= 0.0) and np.all(ext[:, 1] >= 0.0) and np.all(np.diff(ext[:, 2]) >= 0.0)
        for kind in range(4):
            for _ in range(6 if kind > 1 else 1):
                d = _fly(v0, box, rng, kind)
                assert np.all(d[:, 0] >= ext[:, 0] - 1e-9) and np.all(d[:, 0] <= ext[:, 1] + 1e-9), (v0, kind)
                assert np.all(np.abs(d[:, 1]) <= ext[:, 2] + 1e-9), (v0, kind)
        # the bounds are reached, not loose: full throttle gains hi exactly; for a fixed wing (a_N above a_T) in a
        # turn short of 45 deg, braking in the hardest turn loses 90 % of lo's progress and the hardest turn gets
        # within 10 % of w
        throttle = _fly(v0, (box[1], box[1], 1e-9), rng, 0)
        assert throttle[-1, 0] == pytest.approx(ext[-1, 1], rel=1e-3), (v0, throttle[-1], ext[-1])
        if box[2] * TIMES[-1] / v0 < 0.25 * math.pi and box[2] > max(-box[0], box[1]):
            assert _fly(v0, box, rng, 0)[-1, 0] < 0.9 * ext[-1, 0], (v0, ext[-1])
            assert abs(_fly(v0, box, rng, 1)[-1, 1]) > 0.9 * ext[-1, 2], (v0, ext[-1])


def test_the_cubs_box_is_thin_along_its_track_and_grows_by_the_residual() -> None:
    ext = envelope_box(31.5, TIMES, CUB)
    lo, hi, w = ext[-1]  # at 3.1 s, where the disc at the Cub's 9.84 m/s^2 is 47.3 m every way
    assert -20.0 < lo < -10.0 and hi == pytest.approx(0.5 * 0.7 * 3.1 ** 2), ext[-1]
    assert w == pytest.approx(0.5 * math.hypot(0.7, 9.81) * 3.1 ** 2), ext[-1]
    grown = envelope_box(31.5, TIMES, CUB, residual=2.0)
    np.testing.assert_allclose(grown - ext, np.outer(TIMES ** 2, [-1.0, 1.0, 1.0]), atol=1e-9)


@pytest.mark.parametrize("box", [CUB, (-1.0, 1.0, 9.81), (-2 * G, 2 * G, 2 * G)])
def test_a_box_over_a_speed_interval_holds_the_paths_from_every_speed_in_it(box) -> None:
    """The filter's box is for a speed known within +-k sigma_v: every start speed between must stay inside."""
    rng = np.random.default_rng(5)
    for v, spread in ((31.5, 4.0), (20.0, 8.0), (45.0, 1.0)):
        ext = envelope_box(v, TIMES, box, v_spread=spread)
        for s in np.linspace(v - spread, v + spread, 5):
            assert np.all(envelope_box(s, TIMES, box)[:, 0] >= ext[:, 0] - 1e-9), (box, v, s)
            for kind in range(4):
                d = _fly(s, box, rng, kind)  # the deviation from the straight line at its own speed s
                assert np.all(d[:, 0] >= ext[:, 0] - 1e-9) and np.all(d[:, 0] <= ext[:, 1] + 1e-9), (v, s, kind)
                assert np.all(np.abs(d[:, 1]) <= ext[:, 2] + 1e-9), (v, s, kind)


def _cub_filter(residual: float | None, teammates: int = 1) -> SafetyFilter:
    return SafetyFilter(SafetySettings(
        collision_radius=30.0, u_max=2 * G, speed_min=15.0, speed_max=60.0, dt=0.1, horizon=3.0,
        other_accel_max=9.84, a_t_min=CUB[0], a_t_max=CUB[1], a_n_max=CUB[2], lag_t=0.6, lag_n=0.7,
        teammate_envelope_residual=residual), teammates)


def test_the_box_only_ever_passes_more_and_without_teammates_it_is_the_disc_bit_for_bit() -> None:
    rng = np.random.default_rng(11)
    disc, box, none = _cub_filter(None), _cub_filter(2.5, teammates=3), _cub_filter(2.5, teammates=0)
    own = np.array([31.5, 0.3])
    more = compared = 0
    for _ in range(300):
        m = int(rng.integers(1, 4))
        rho, lam = rng.uniform(35.0, 200.0, m), rng.uniform(-math.pi, math.pi, m)
        pos = np.stack([rho * np.cos(lam), rho * np.sin(lam)], axis=1)
        vel = rng.normal(0.0, 4.0, (m, 2))  # relative: teammates fly near the follower's velocity
        cov = np.eye(2)[None] * rng.uniform(0.0, 4.0, (m, 1, 1))
        vcov = np.eye(2)[None] * rng.uniform(0.0, 2.0, (m, 1, 1))
        cmd = np.array([rng.uniform(*CUB[:2]), rng.uniform(-CUB[2], CUB[2])])  # in the box: changed only to keep h
        flown = np.array([rng.uniform(*CUB[:2]), rng.uniform(-CUB[2], CUB[2])])
        (c_d, s_d), (c_b, s_b), (c_n, s_n) = (f.filter(cmd, own, pos, vel, cov, None, vcov, flown)
                                              for f in (disc, box, none))
        assert c_n.tobytes() == c_d.tobytes() and s_n == s_d  # no teammate rows: the disc alone
        assert np.all(np.isfinite(c_b)) and CUB[0] <= c_b[0] <= CUB[1] and abs(c_b[1]) <= CUB[2]
        assert not (s_b.infeasible and not s_d.infeasible), (pos, vel)  # a smaller set never loses feasibility
        if not s_d.active and not math.isinf(s_d.barrier):
            compared += 1
            assert not s_b.active and s_b.barrier >= s_d.barrier - 1e-9, (pos, vel)  # h of the same command
        more += s_d.active and not s_b.active
    assert compared > 100 and more >= 5, (compared, more)  # and some the disc refuses, the box passes


def test_a_cub_teammate_ahead_in_trail_is_a_disc_no_backup_leaves_and_a_box_none_needs_to() -> None:
    """Mission II's trail: the leader 70 m ahead at the follower's speed, a noisy track (0.6 m, 1 m/s sigma). The
    disc at 9.84 m/s^2 reaches 47 m back in 3.1 s, and a Cub can neither brake nor turn out of it: infeasible.
    The box reaches 17 m back (its turning deficit), 23 m with a residual of 1.25 m/s^2: the NMPC's command is
    flown as it is."""
    pos, vel = np.array([[70.0, 0.0]]), np.zeros((1, 2))
    cov, vcov = np.eye(2)[None] * 0.36, np.eye(2)[None] * 1.0
    own, cmd = np.array([31.5, 0.0]), np.array([0.2, 1.0])
    out_d, st_d = _cub_filter(None).filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
    out_b, st_b = _cub_filter(1.25).filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
    assert st_d.infeasible and st_d.barrier < 0.0
    assert not st_b.active and not st_b.infeasible and st_b.barrier > 0.0 and out_b.tolist() == cmd.tolist()


def test_the_residual_key_is_validated_in_one_line() -> None:
    with pytest.raises(ValueError, match="teammate_envelope_residual"):
        _cub_filter(-1.0)
    d = yaml.safe_load((ROOT / "config" / "scenarios" / "paper_jsbsim.yaml").read_text())
    for value in (-1.0, 101.0, "2 m/s^2", True):
        bad = copy.deepcopy(d)
        bad["controller"]["safety_teammate_envelope_residual_mps2"] = value
        with pytest.raises(ScenarioError) as err:
            parse_scenario(bad, "x.yaml")
        assert "key 'controller.safety_teammate_envelope_residual_mps2'" in str(err.value), err.value
        assert "\n" not in str(err.value)
    good = copy.deepcopy(d)
    good["controller"]["safety_teammate_envelope_residual_mps2"] = 2.5
    assert parse_scenario(good, "x.yaml").controller.safety_teammate_envelope_residual == 2.5


# --- a teammate's horizon (controller.safety_teammate_horizon_s) ------------------------------------------------------

def _cub_filter_h(residual: float | None, teammate_horizon: float | None, teammates: int = 1) -> SafetyFilter:
    base = _cub_filter(residual, teammates)
    return SafetyFilter(SafetySettings(**{**base.settings.__dict__, "teammate_horizon": teammate_horizon}), teammates)


def test_a_teammate_horizon_equal_to_the_backups_is_none_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    a, b = _cub_filter_h(1.25, None, teammates=2), _cub_filter_h(1.25, 3.0, teammates=2)
    for _ in range(200):
        m = int(rng.integers(1, 4))
        pos, vel = rng.normal(0.0, 60.0, (m, 2)), rng.normal(0.0, 5.0, (m, 2))
        cov = np.eye(2)[None] * rng.uniform(0.0, 4.0, (m, 1, 1))
        vcov = np.eye(2)[None] * rng.uniform(0.0, 2.0, (m, 1, 1))
        cmd = np.array([rng.uniform(*CUB[:2]), rng.uniform(-CUB[2], CUB[2])])
        (c_a, s_a), (c_b, s_b) = (f.filter(cmd, np.array([31.5, 0.0]), pos, vel, cov, None, vcov, np.zeros(2))
                                  for f in (a, b))
        assert c_a.tobytes() == c_b.tobytes() and s_a == s_b


def test_a_shorter_teammate_horizon_keeps_the_teammate_for_that_long_and_an_intruder_for_the_backups() -> None:
    """The trail case on a 1x-noise track (0.6 m, 1.3 m/s sigma) with the light-turbulence residual 2.5 m/s^2: over
    3 s backups the teammate's box leaves no backup clear; over 1.5 s it does, and the command is flown. The same
    vehicle as an intruder (not a teammate row) keeps the 3 s backups and is refused."""
    pos, vel = np.array([[70.0, 0.0]]), np.zeros((1, 2))
    cov, vcov = np.eye(2)[None] * 0.36, np.eye(2)[None] * 1.69
    own, cmd = np.array([31.5, 0.0]), np.array([0.2, 1.0])
    _, long_ = _cub_filter_h(2.5, None).filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
    out, short = _cub_filter_h(2.5, 1.5).filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
    _, intruder = _cub_filter_h(2.5, 1.5, teammates=0).filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
    assert long_.infeasible and intruder.infeasible
    assert not short.active and short.barrier > 0.0 and out.tolist() == cmd.tolist()


def test_the_teammate_horizon_key_is_validated_in_one_line() -> None:
    with pytest.raises(ValueError, match="teammate_horizon"):
        _cub_filter_h(None, 4.0)
    d = yaml.safe_load((ROOT / "config" / "scenarios" / "intruder_crossing_jsbsim.yaml").read_text())
    for value, expected in ((4.0, "must be at most controller.safety_horizon_s (3 s)"),
                            (0.0, "must be a number in (0, safety_horizon_s]"), ("1.5 s", "= '1.5 s'")):
        bad = copy.deepcopy(d)
        bad["controller"]["safety_teammate_horizon_s"] = value
        with pytest.raises(ScenarioError) as err:
            parse_scenario(bad, "x.yaml")
        assert "key 'controller.safety_teammate_horizon_s'" in str(err.value) and expected in str(err.value), err.value
        assert "\n" not in str(err.value)


def test_with_an_intruder_near_every_vehicle_is_checked_over_the_whole_backup() -> None:
    """Evading an intruder may mean turning towards a teammate: the trail case above, with an intruder near (120 m
    abeam, closing) the teammate is checked over 3 s again and the step is infeasible; with it far (5 km) the
    teammate keeps its 1.5 s and the command is flown."""
    cov, vcov = np.eye(2)[None].repeat(2, 0) * 0.36, np.eye(2)[None].repeat(2, 0) * 1.69
    vcov[1] = 0.0
    own, cmd = np.array([31.5, 0.0]), np.array([0.2, 1.0])
    f = _cub_filter_h(2.5, 1.5)  # row 0 the teammate, row 1 an intruder
    for intruder, infeasible in (([0.0, 5000.0], False), ([0.0, 120.0], True)):
        pos, vel = np.array([[70.0, 0.0], intruder]), np.array([[0.0, 0.0], [-31.5, -10.0]])
        out, st = f.filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
        assert st.infeasible == infeasible, (intruder, st)
        if infeasible:  # and it is the teammate, over its 3 s, that no backup clears: without it the step is flown
            _, alone = _cub_filter_h(2.5, 1.5, teammates=0).filter(cmd, own, pos[1:], vel[1:], cov[1:], None,
                                                                  vcov[1:], np.zeros(2))
            assert not alone.infeasible, alone
        else:
            assert not st.active and out.tolist() == cmd.tolist()


# --- what is flown where the guarantee is lost (controller.safety_best_effort) ---------------------------------------

def test_where_no_command_keeps_the_barrier_command_flies_the_nmpcs_in_the_envelope_and_says_so() -> None:
    pos, vel = np.array([[70.0, 0.0]]), np.zeros((1, 2))
    cov, vcov = np.eye(2)[None] * 0.36, np.eye(2)[None] * 1.69
    own = np.array([31.5, 0.0])
    base = _cub_filter(None).settings.__dict__
    longest = SafetyFilter(SafetySettings(**base), 1)
    command = SafetyFilter(SafetySettings(**{**base, "best_effort": "command"}), 1)
    for cmd, flown in ((np.array([0.2, 1.0]), [0.2, 1.0]), (np.array([5.0, -30.0]), [CUB[1], -CUB[2]]),
                       (np.array([np.nan, 2.0]), [0.0, 2.0])):
        out_l, st_l = longest.filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
        out_c, st_c = command.filter(cmd, own, pos, vel, cov, None, vcov, np.zeros(2))
        assert st_l.infeasible and st_c.infeasible  # the disc case: no command keeps it
        assert out_c.tolist() == flown and np.isfinite(st_c.barrier) and st_c.barrier < 0.0
        assert out_l.tolist() != out_c.tolist()  # the default flies the longest-clear grid command instead
        assert st_c.active == (flown != cmd.tolist())  # changed only where the box or a NaN changed it


def test_the_best_effort_key_is_validated_in_one_line() -> None:
    with pytest.raises(ValueError, match="best_effort"):
        SafetyFilter(SafetySettings(**{**_cub_filter(None).settings.__dict__, "best_effort": "nmpc"}))
    d = yaml.safe_load((ROOT / "config" / "scenarios" / "intruder_crossing_jsbsim.yaml").read_text())
    for value in ("nmpc", 1, None):
        bad = copy.deepcopy(d)
        bad["controller"]["safety_best_effort"] = value
        with pytest.raises(ScenarioError) as err:
            parse_scenario(bad, "x.yaml")
        assert "key 'controller.safety_best_effort'" in str(err.value) and "'longest_clear'" in str(err.value)
        assert "\n" not in str(err.value)
