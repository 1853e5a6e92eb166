"""The JSBSim truth: the FDM wrapper's frames and units, what ends a flight, and the paper's first mission flown by
J3Cubs through run_scenario (bounds with a wide margin: nothing bit-exact across machines)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.core.errors import TruthError
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import Scenario, parse_scenario, truncate_document
from nmpc_formation.core.scenario.aircraft import find_aircraft
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.truth import make_truth
from nmpc_formation.core.truth.autopilot import AirframeState
from nmpc_formation.core.truth.jsbsim_fdm import JsbsimFdm
from nmpc_formation.core.truth.jsbsim_truth import JsbsimTruth, unflyable
from support.paths import PAPER


def _paper_jsbsim(duration: float, **truth: Any) -> dict[str, Any]:
    d = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    d["truth"] = {"model": "jsbsim", **truth}
    truncate_document(d, duration)
    return d


def test_the_fdm_starts_where_the_scenario_says_and_reports_its_ground_track() -> None:
    """A Cub started at (120 m, -200 m) on a 45 deg track at 30 m/s flies 10 s straight: 300 m along that track."""
    cub = find_aircraft("J3Cub")
    assert cub is not None
    fdm = JsbsimFdm(cub, 1.0 / 120.0, "F1 (J3Cub)")
    trim = fdm.start(120.0, -200.0, 30.0, math.radians(45.0), 300.0)
    assert trim.airspeed == pytest.approx(30.0, abs=0.01)
    x, y, v, gamma = fdm.track()
    assert (x, y, v, gamma) == pytest.approx((120.0, -200.0, 30.0, math.radians(45.0)), abs=1e-3)
    assert fdm.airframe().altitude == pytest.approx(300.0, abs=0.01)
    for _ in range(1200):
        fdm.run(trim.surfaces)  # the trim held: no autopilot
    x, y, v, gamma = fdm.track()
    d = 300.0 / math.sqrt(2.0)
    assert (x, y) == pytest.approx((120.0 + d, -200.0 + d), abs=3.0)
    assert v == pytest.approx(30.0, abs=0.3) and gamma == pytest.approx(math.radians(45.0), abs=math.radians(1.0))


def test_what_ends_a_flight() -> None:
    ok = AirframeState(phi=0.3, theta=0.05, p=0.0, q=0.0, r=0.0, beta=0.0, speed=30.0, altitude=300.0, climb_rate=0.0)
    assert unflyable(ok, 30.0, 0.05, 30.0, False) == ""
    assert unflyable(ok._replace(q=math.nan), 30.0, 0.05, 30.0, False).startswith("diverged")
    assert unflyable(ok._replace(altitude=-0.1), 30.0, 0.05, 30.0, False).startswith("hit the ground")
    assert unflyable(ok, 30.0, 0.05, 30.0, True).startswith("hit the ground")
    assert unflyable(ok, 14.0, 0.05, 30.0, False).startswith("stalled")
    assert unflyable(ok, 30.0, math.radians(25.0), 30.0, False).startswith("stalled")
    assert unflyable(ok._replace(phi=math.radians(120.0)), 30.0, 0.05, 30.0, False).startswith("upset")


def test_a_cub_flown_into_the_ground_stops_the_flight_in_one_line() -> None:
    sc = parse_scenario(_paper_jsbsim(30.0, altitude_m=3.0))
    with pytest.raises(TruthError) as err:
        run_scenario(sc, "nmpcf")
    text = str(err.value)
    assert "\n" not in text and "(J3Cub) hit the ground" in text and "at t = " in text


def test_an_initial_speed_the_cub_cannot_trim_at_is_one_line_naming_the_vehicle() -> None:
    d = _paper_jsbsim(10.0)
    d["followers"]["F2"]["initial"] = [80.0, 0.0, 50.0, 200.0]
    with pytest.raises(TruthError, match=r"^truth: F2 \(J3Cub\): does not trim in level flight at 80.0 m/s"):
        make_truth(parse_scenario(d))


@pytest.fixture(scope="module")
def mission_one() -> tuple[Scenario, dict[str, Any]]:
    """The paper's mission I (40 s) flown by J3Cubs, nmpcf and nmpcf-m."""
    sc = parse_scenario(_paper_jsbsim(40.0))
    return sc, {mode: run_scenario(sc, mode) for mode in ("nmpcf", "nmpcf-m")}


@pytest.mark.parametrize("mode", ["nmpcf", "nmpcf-m"])
def test_cubs_fly_the_paper_mission_one_clear_of_r_c_and_close_to_their_slots(
        mission_one: tuple[Scenario, dict[str, Any]], mode: str, margins) -> None:
    """Measured on the four CPU paths of scripts/test_cpu_paths.sh: terminal abs(rho - rho_d) 0.95 / 4.81 m (nmpcf,
    on all four), 0.67-0.76 / 3.76-11.95 m (nmpcf-m: F2's join overshoots by an amount the last bit decides, see
    docs/jsbsim.md); smallest separation 49.0 / 47.8 m; altitudes within 2 m of 300 m. The bounds hold that spread
    with room: 8 m for NMPCF and NMPCF-M's F1, 25 m for NMPCF-M's F2."""
    sc, flights = mission_one
    s = flights[mode]
    assert isinstance(make_truth(sc), JsbsimTruth)
    (m,) = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", m["team_min_distance_m"], sc.controller.collision_radius)
    for f in ("F1", "F2"):
        bound = 25.0 if (mode, f) == ("nmpcf-m", "F2") else 8.0
        e = m["followers"][f]
        margins.below(f"{f} terminal range error", e["terminal_range_error_m"], bound, e)
    truth = s.meta["truth"]
    assert truth["model"] == "jsbsim" and truth["aircraft"] == "J3Cub" and truth["fdm_rate_hz"] == pytest.approx(120.0)
    for name, v in truth["vehicles"].items():
        assert 290.0 < v["altitude_min_m"] <= v["altitude_max_m"] < 310.0, name
        assert v["bank_max_deg"] < 55.0, name  # the autopilot's bank limit (50 deg) with its overshoot (51.6 measured)
    assert np.isfinite(s.states).all()


def test_an_aircraft_file_jsbsim_cannot_read_is_one_line_with_jsbsims_reason(tmp_path: Path) -> None:
    (tmp_path / "Junk").mkdir()
    (tmp_path / "Junk" / "Junk.xml").write_text("<fdm_config name='Junk'><broken", encoding="utf-8")
    junk = find_aircraft(str(tmp_path / "Junk"))
    assert junk is not None  # there is a file: the loader lets it through, JSBSim refuses it
    with pytest.raises(TruthError) as err:
        JsbsimFdm(junk, 1.0 / 120.0, "F1 (Junk)")
    text = str(err.value)
    assert "\n" not in text and text.startswith("truth: F1 (Junk): JSBSim cannot load") and "XML parse error" in text


def _cub_crossing(duration: float, **controller: Any) -> Scenario:
    d = yaml.safe_load((PAPER.parent / "intruder_crossing_jsbsim.yaml").read_text(encoding="utf-8"))
    d["controller"].update(controller)
    truncate_document(d, duration)
    return parse_scenario(d)


def test_an_intruder_cub_flies_straight_at_its_speed_and_the_nmpc_sees_it(margins) -> None:
    """intruder_crossing_jsbsim.yaml to 31 s, NMPCF-M, ideal sensors: X1 is a J3Cub of its own (trimmed at 40 m/s,
    commanded (0, 0): its autopilot holds its speed and track), aimed where F1 is at t = 30 s when F1 does not avoid.
    With mu = 0 and no filter it meets F1 there (1.5 m on this machine); with the NMPC's collision term it passes
    well outside R_c (48.7 m over the whole flight)."""
    sc = _cub_crossing(31.0, mu=0.0, safety_filter=False)
    assert sc.all_names[-1] == "X1" and sc.truth.model == "jsbsim"
    truth = make_truth(sc, with_intruders=True)
    assert isinstance(truth, JsbsimTruth) and truth.names == sc.all_names
    s = run_scenario(sc, "nmpcf-m")
    x1 = s.states[:, -1]
    assert np.abs(x1[:, 2] - 40.0).max() < 0.5  # speed held by its own autopilot [m/s]
    assert np.degrees(np.abs(x1[:, 3] - x1[0, 3])).max() < 1.0  # track held [deg]
    sep = np.hypot(*(x1[:, :2] - s.states[:, 1, :2]).T)  # X1 to F1 [m]
    margins.below("Cub intruder, mu = 0, no filter: closest to F1 (m)", float(sep.min()), 10.0)
    assert s.meta["intruders"]["X1"]["follower"] == "F1"  # type: ignore[index]
    ok = run_scenario(_cub_crossing(31.0, safety_filter=False), "nmpcf-m")
    closest = float(ok.meta["intruders"]["X1"]["min_distance_m"])  # type: ignore[index]
    margins.above("Cub intruder, mu = 1e4: closest to a follower (m)", closest, 30.0 + 5.0)


def test_the_cub_crossing_as_shipped_keeps_x1_out_with_the_filter_on_the_envelope(margins) -> None:
    """intruder_crossing_jsbsim.yaml as shipped (the filter on the Cub's envelope and lag, the others at 9.84 m/s^2,
    3 s backups) to 40 s, auto: X1 passes F1 at 52 m (the NMPC alone: 29.7 m); the filter alone (mu = 0) keeps it at
    30.1 m where nothing gets 5.0 m: asserted with a margin the CPU paths leave, not at R_c."""
    s = run_scenario(_cub_crossing(40.0), "auto")
    assert s.meta["safety"]["F1"]["safety_interventions"] > 0  # type: ignore[index]
    closest = float(s.meta["intruders"]["X1"]["min_distance_m"])  # type: ignore[index]
    margins.above("Cub crossing as shipped, auto: X1's closest (m)", closest, 30.0 + 10.0)
    alone = run_scenario(_cub_crossing(40.0, mu=0.0), "auto")
    margins.above("Cub crossing, the filter alone, auto: X1's closest (m)",
                  float(alone.meta["intruders"]["X1"]["min_distance_m"]), 20.0)  # type: ignore[index]

