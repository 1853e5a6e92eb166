"""The paper's missions in turbulence, closed loop (docs/wind.md): the point mass and the J3Cubs in light
turbulence end near their slots and clear of R_c, and the Cubs' autopilot keeps flying in moderate turbulence.
Bounds wide against the spread over seeds (bench/wind_table.py) and the four CPU paths (scripts/test_cpu_paths.sh:
at most 0.42 m), both in docs/wind.md."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.scenario.model import WindModel
from nmpc_formation.core.simulator import run_scenario
from support.paths import PAPER

CUBS = PAPER.parent / "paper_jsbsim.yaml"


@pytest.mark.parametrize(("mode", "bound"), [("nmpcf", 8.0), ("nmpcf-m", 2.0)])
def test_point_mass_missions_in_light_turbulence_end_near_their_slots(mode: str, bound: float,
                                                                      margins: Any) -> None:
    """paper.yaml, light MIL-F-8785C turbulence, seeds 0 and 1. Measured over seeds 0-4: terminal abs(rho - rho_d)
    at most 3.24 m (nmpcf; 1.57 in still air) and 0.45 m (nmpcf-m; 0.34), smallest separation 53.7 m."""
    sc = dataclasses.replace(load_scenario(PAPER), wind=WindModel(turbulence="light"))
    for seed in (0, 1):
        s = run_scenario(sc, mode, seed=seed)
        ms = mission_metrics(sc, s.states, s.commands)
        margins.above(f"seed {seed} team min distance", min(m["team_min_distance_m"] for m in ms),
                      sc.controller.collision_radius)
        for m in ms:
            for f, e in m["followers"].items():
                margins.below(f"seed {seed} {f} terminal range error {m['name']}", e["terminal_range_error_m"],
                              bound, e)


jsbsim = pytest.importorskip("jsbsim")


@pytest.mark.parametrize(("mode", "later"), [("nmpcf", 20.0), ("nmpcf-m", 6.0)])
def test_cubs_in_light_turbulence_fly_every_mission_and_end_near_their_slots(mode: str, later: float,
                                                                             margins: Any) -> None:
    """paper_jsbsim.yaml (J3Cubs, the Cub's envelope), light turbulence, seed 0; no stall or upset (a TruthError
    would end the flight). Seed 0 differs by at most 0.42 m over the four CPU paths (docs/wind.md), but the seeds
    spread far more, so the bounds cover every value over seeds 0-4 (bench/wind_table.py). Mission I (F1 joins
    from 210 m behind, with a braking the 5 s horizon does not see): worst 28.4 m (nmpcf), 41.7 m (nmpcf-m), bound 60
    m; missions II and III: worst 8.3 and 2.2 m, bounds ``later``; the smallest distance: 22.8 m at worst (nmpcf-m,
    seed 1, in mission I's join: below R_c = 30 m), bound 15 m."""
    sc = dataclasses.replace(load_scenario(CUBS), wind=WindModel(turbulence="light"))
    s = run_scenario(sc, mode, seed=0)
    ms = mission_metrics(sc, s.states, s.commands)
    margins.above("team min distance", min(m["team_min_distance_m"] for m in ms), 15.0)
    for m in ms:
        for f, e in m["followers"].items():
            bound = 60.0 if m["name"] == "I" else later
            margins.below(f"{f} terminal range error {m['name']}", e["terminal_range_error_m"], bound, e)
    for name, v in s.meta["truth"]["vehicles"].items():
        margins.above(f"{name} lowest airspeed", v["airspeed_min_mps"], 17.0)  # trim 30; the check's stall: 15


def test_cubs_keep_flying_in_moderate_turbulence(margins: Any) -> None:
    """paper_jsbsim.yaml, moderate turbulence, NMPCF, seed 3 (before the underspeed protection its NMPCF flight
    stalled F2 at 30 s: the altitude loop pitched up to 18 deg at full throttle): the whole 150 s flown, every
    airspeed above 17 m/s and every altitude within 40 m of the 300 m held."""
    sc = dataclasses.replace(load_scenario(CUBS), wind=WindModel(turbulence="moderate"))
    s = run_scenario(sc, "nmpcf", seed=3)
    assert s.states.shape[0] == sc.steps + 1
    for name, v in s.meta["truth"]["vehicles"].items():
        margins.above(f"{name} lowest airspeed", v["airspeed_min_mps"], 17.0)
        margins.above(f"{name} lowest altitude", v["altitude_min_m"], 260.0)
        margins.below(f"{name} highest altitude", v["altitude_max_m"], 340.0)
