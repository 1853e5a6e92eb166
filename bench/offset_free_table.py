"""Offset-free slot tracking measured (issue 26 item 4, docs/offset_free.md): the paper's missions with and without
``controller.offset_free`` and ``controller.terminal_braking_weight``, every mode, on both truths.

    .venv/bin/python -m bench.offset_free_table [--modes nmpcf nmpcf-m auto] [--no-cubs]
    .venv/bin/python -m bench.offset_free_table --cause | --identify | --noisy SEEDS

Flights (ideal sensors, one deterministic run each, in-process):
- point mass, paper.yaml (Table 4's scenario): as it is, and with ``offset_free: true``;
- point mass, paper_jsbsim's missions and the Cub's envelope (a_T in [-0.5, 0.7] m/s^2): paper_jsbsim.yaml with the
  point-mass truth, and paper_jsbsim_offset_free.yaml with the point-mass truth (without its command delay: the
  point mass has none);
- J3Cubs (JSBSim): paper_jsbsim.yaml, paper_jsbsim_offset_free.yaml without its command delay, and as it is.
Per flight and mission, per follower: terminal abs(rho - rho_d) and the terminal slot error (the distance to the slot
point, ``core.metrics.mission_metrics``), and the team's smallest distance.

``--cause`` prints what located the offset of the paper's formulation: NMPCF on paper.yaml with the control
weights R of Eq. 16 scaled by 0.1, 0.01 and 10 (an offset that is a trade of weights would shrink with R), and the
last solve's plan at t = 150 s: the predicted terminal errors beside the actual ones, and the plan's first and last
inputs; then the a_T each slot of paper_jsbsim's missions needs (the slot's own acceleration along the leader's
profile) against the Cub's envelope.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core import kernels as K
from nmpc_formation.core import solver as solver_module
from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.offset_free import slot_reference
from nmpc_formation.core.scenario import Scenario, load_scenario
from nmpc_formation.core.scenario.model import TruthModel
from nmpc_formation.core.simulator import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "config" / "scenarios"


def flights(cubs: bool) -> list[tuple[str, str, Scenario]]:
    """(truth and scenario, keys, scenario) of the table, each without and with the keys."""
    paper = load_scenario(SCENARIOS / "paper.yaml")
    paper_of = dataclasses.replace(paper, controller=dataclasses.replace(paper.controller, offset_free=True))
    jsb = load_scenario(SCENARIOS / "paper_jsbsim.yaml")
    jsb_of = load_scenario(SCENARIOS / "paper_jsbsim_offset_free.yaml")
    pm = TruthModel(model="point_mass")
    no_delay = dataclasses.replace(jsb_of, controller=dataclasses.replace(jsb_of.controller, command_delay=0.0))
    out = [("point mass, paper.yaml", "off (Table 4)", paper),
           ("point mass, paper.yaml", "offset_free", paper_of),
           ("point mass, paper_jsbsim's envelope", "off", dataclasses.replace(jsb, truth=pm)),
           ("point mass, paper_jsbsim's envelope", "offset_free + braking 3000",
            dataclasses.replace(no_delay, truth=pm))]
    if cubs:
        out += [("J3Cubs, paper_jsbsim", "off", jsb),
                ("J3Cubs, paper_jsbsim", "offset_free + braking 3000", no_delay),
                ("J3Cubs, paper_jsbsim", "offset_free + braking 3000 + delay 0.3", jsb_of)]
    return out


def cells(mode: str, sc: Scenario) -> tuple[list[str], float]:
    """Per mission "F1 range, slot / F2 range, slot" (m) and the team's smallest distance (m) of one flight."""
    s = run_scenario(sc, mode)
    ms = mission_metrics(sc, s.states, s.commands)
    out = [" / ".join(f"{m['followers'][f.name]['terminal_range_error_m']:.2f}, "
                      f"{m['followers'][f.name]['terminal_slot_error_m']:.2f}" for f in sc.followers) for m in ms]
    return out, min(m["team_min_distance_m"] for m in ms)


def row(mode: str, label: str, keys: str, sc: Scenario) -> str:
    c, team_min = cells(mode, sc)
    return f"| {mode} | {label} | {keys} | " + " | ".join(c) + f" | {team_min:.1f} |"


@contextmanager
def _control_weights_scaled(scale: float) -> Iterator[None]:
    """Every NmpcSolver's R of Eq. 16 times ``scale`` (the measurement of --cause only)."""
    original = solver_module.NmpcSolver.params_for

    def scaled(self: solver_module.NmpcSolver, problem: solver_module.Problem) -> np.ndarray:
        p = original(self, problem)
        p[K.P_R1] *= scale
        p[K.P_R2] *= scale
        return p

    solver_module.NmpcSolver.params_for = scaled  # type: ignore[method-assign]
    try:
        yield
    finally:
        solver_module.NmpcSolver.params_for = original  # type: ignore[method-assign]


def cause() -> None:
    paper = load_scenario(SCENARIOS / "paper.yaml")
    print("| NMPCF, paper.yaml, keys off | I: F1 / F2 terminal abs(rho - rho_d), slot error (m) | II | III "
          "| smallest distance (m) |")
    print("|---|---|---|---|---|")
    for scale in (1.0, 0.1, 0.01, 10.0):
        with _control_weights_scaled(scale):
            c, team_min = cells("nmpcf", paper)
        print(f"| R x {scale:g} | " + " | ".join(c) + f" | {team_min:.1f} |", flush=True)
    last: dict[int, Any] = {}
    original = solver_module.NmpcSolver.solve

    def recording(self: solver_module.NmpcSolver, problem: solver_module.Problem,
                  u0: np.ndarray | None = None) -> solver_module.SolveResult:
        r = original(self, problem, u0)
        last[id(self)] = (problem, r)
        return r

    for keys, sc in (("off", paper),
                     ("offset_free", dataclasses.replace(paper, controller=dataclasses.replace(paper.controller,
                                                                                               offset_free=True)))):
        solver_module.NmpcSolver.solve = recording  # type: ignore[method-assign]
        try:
            run_scenario(sc, "nmpcf")
        finally:
            solver_module.NmpcSolver.solve = original  # type: ignore[method-assign]
        for name, (pr, r) in zip(("F1", "F2"), last.values()):
            o, n = r.other_states, r.other_states.shape[0] - 1
            e = [pr.rho_d - o[k, 0, 0] for k in (0, n)]
            t = [math.degrees(pr.theta_d - (o[k, 0, 5] - o[k, 0, 1])) for k in (0, n)]
            print(f"{keys:12s} {name} at t = 150 s: rho_d - rho now {e[0]:+.3f} m, predicted at the horizon's end "
                  f"{e[1]:+.3f} m; theta_d - theta now {t[0]:+.3f} deg, predicted {t[1]:+.3f} deg; plan u(0) = "
                  f"[{r.inputs[0, 0]:+.3f}, {r.inputs[0, 1]:+.3f}], u(N-1) = [{r.inputs[-1, 0]:+.3f}, "
                  f"{r.inputs[-1, 1]:+.3f}] m/s^2")
        last.clear()
    slot_demand()


def slot_demand() -> None:
    """The a_T each slot of paper_jsbsim's missions needs to be held exactly (``slot_reference`` along the leader's
    flown profile, point-mass leader) against the Cub's envelope [-0.5, 0.7] m/s^2, per window of each mission."""
    sc = load_scenario(SCENARIOS / "paper_jsbsim.yaml")
    lo, hi = sc.controller.envelope[:2]
    s = run_scenario(dataclasses.replace(sc, truth=TruthModel(model="point_mass")), "nmpcf")
    dt = sc.controller.dt
    print(f"| mission, follower | window (s) | a_T the slot needs (m/s^2) | steps outside [{lo:g}, {hi:g}] |")
    print("|---|---|---|---|")
    for m in sc.missions:
        edges = [m.start, m.start + 0.5 * (m.end - m.start), m.end - 5.0, m.end]
        for f in sc.followers:
            rho_d, theta_d = m.slots[f.name]
            for a, b in zip(edges[:-1], edges[1:]):
                ka, kb = int(round(a / dt)), int(round(b / dt))
                u, _, _, _ = slot_reference(s.states[ka, 0, 2], s.states[ka, 0, 3], s.commands[ka:kb, 0], rho_d,
                                            theta_d, dt)
                out = float(np.mean((u[:, 0] < lo) | (u[:, 0] > hi)))
                print(f"| {m.name}, {f.name} | {a:g}-{b:g} | [{u[:, 0].min():.2f}, {u[:, 0].max():.2f}] "
                      f"| {100 * out:.0f} % |")


def noisy(seeds: int, modes: list[str]) -> None:
    """paper.yaml with issue 26's noisy sensing (1 m, 0.5 deg, 10 % dropout) over ``seeds`` seeds, keys off and on:
    median and p90 over seeds, followers and missions of the terminal range and slot errors, the smallest distance."""
    paper = load_scenario(SCENARIOS / "paper.yaml")
    sens = dataclasses.replace(paper.sensors, range_noise=1.0, los_noise=math.radians(0.5), dropout=0.1)
    base = dataclasses.replace(paper, sensors=sens)
    on = dataclasses.replace(base, controller=dataclasses.replace(base.controller, offset_free=True))
    print(f"| mode | keys | terminal abs(rho - rho_d) p50 / p90 (m) | slot error p50 / p90 (m) | smallest distance (m) "
          f"| runs below R_c (of {seeds}) |")
    print("|---|---|---|---|---|---|")
    for mode in modes:
        for keys, sc in (("off", base), ("offset_free", on)):
            rng_err, slot_err, mins = [], [], []
            for seed in range(seeds):
                s = run_scenario(sc, mode, seed=seed)
                ms = mission_metrics(sc, s.states, s.commands)
                for m in ms:
                    for e in m["followers"].values():
                        rng_err.append(e["terminal_range_error_m"])
                        slot_err.append(e["terminal_slot_error_m"])
                mins.append(min(m["team_min_distance_m"] for m in ms))
            below = sum(x < sc.controller.collision_radius for x in mins)
            print(f"| {mode} | {keys} | {np.median(rng_err):.2f} / {np.percentile(rng_err, 90):.2f} "
                  f"| {np.median(slot_err):.2f} / {np.percentile(slot_err, 90):.2f} | {min(mins):.1f} | {below} |",
                  flush=True)


def identify(aircraft: str = "J3Cub") -> None:
    """The autopilot's response to a step of a_N and of a_T (``core.truth.step_response``, trimmed at 30 m/s, 300 m):
    the time it takes to reach half the step, and its mean delay (the integral of 1 - achieved / commanded after the
    step, the delay of the pure-delay model with the same area)."""
    from nmpc_formation.core.scenario.aircraft import find_aircraft
    from nmpc_formation.core.truth.step_response import fly_step
    files = find_aircraft(aircraft)
    if files is None:
        print(f"offset_free_table: no aircraft {aircraft!r}")
        return
    print(f"| {aircraft} step | half the step after (s) | mean delay (s) |")
    print("|---|---|---|")
    for label, a_t, a_n in (("a_N +0.5 g", 0.0, 4.905), ("a_N -0.5 g", 0.0, -4.905), ("a_T +0.3", 0.3, 0.0),
                            ("a_T -0.3", -0.3, 0.0)):
        r = fly_step(files, a_t, a_n, duration_s=12.0)
        y, target = (r.a_n, a_n) if a_n else (r.a_t, a_t)
        after = (r.t >= r.t_step) & np.isfinite(y)
        dt = float(r.t[1] - r.t[0])
        half = float(r.t[after][np.argmax(y[after] / target >= 0.5)] - r.t_step)
        print(f"| {label} | {half:.2f} | {float(np.sum(1.0 - y[after] / target)) * dt:.2f} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="offset_free_table", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modes", nargs="+", default=["nmpcf", "nmpcf-m", "auto"])
    ap.add_argument("--no-cubs", action="store_true", help="the point-mass flights only (no JSBSim)")
    ap.add_argument("--cause", action="store_true", help="the measurements that located the offset, then stop")
    ap.add_argument("--identify", action="store_true", help="the J3Cub autopilot's step delays, then stop")
    ap.add_argument("--noisy", type=int, metavar="SEEDS", default=0,
                    help="paper.yaml with noisy sensing over SEEDS seeds, keys off and on, then stop")
    args = ap.parse_args(argv)
    if args.cause:
        cause()
        return 0
    if args.noisy:
        noisy(args.noisy, args.modes)
        return 0
    if args.identify:
        identify()
        return 0
    print("| mode | truth, scenario | keys | I: F1 / F2 terminal abs(rho - rho_d), slot error (m) | II | III "
          "| smallest distance (m) |")
    print("|---|---|---|---|---|---|---|")
    table = flights(not args.no_cubs)
    for mode in args.modes:
        for label, keys, sc in table:
            print(row(mode, label, keys, sc), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
