"""Per-mission metrics (Table 4 and more) from a run's states and commands, and their table."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .dynamics import slot_position
from .scenario import Scenario

__all__ = ["mission_metrics", "format_table", "min_pair_distance", "slot_errors", "outages", "intruder_approach",
           "approach_line"]


def min_pair_distance(states: NDArray[np.float64]) -> NDArray[np.float64]:
    """(K, V) distance [m] from each vehicle to its nearest other vehicle, from states (K, V, 4)."""
    d = np.linalg.norm(states[:, :, None, :2] - states[:, None, :, :2], axis=-1)
    v = states.shape[1]
    d[:, np.arange(v), np.arange(v)] = np.inf
    nearest: NDArray[np.float64] = d.min(axis=2)
    return nearest


def intruder_approach(states: NDArray[np.float64], followers: int,
                      names: tuple[str, ...]) -> dict[str, dict[str, object]]:
    """Each intruder's closest approach to any follower over a run, and to the leader: states (K+1, V, 4), the leader
    first, then ``followers`` followers, then the intruders; {intruder: {min_distance_m, follower, t_index,
    leader_distance_m, leader_t_index}} (distances in m, t_index the step)."""
    out: dict[str, dict[str, object]] = {}
    team = states[:, 1:followers + 1, :2]
    for j in range(followers + 1, states.shape[1]):
        if followers == 0:
            break
        d = np.hypot(*(team - states[:, j:j + 1, :2]).transpose(2, 0, 1))  # (K+1, F)
        k, f = np.unravel_index(int(np.argmin(d)), d.shape)
        to_leader = np.hypot(*(states[:, 0, :2] - states[:, j, :2]).T)  # (K+1,)
        kl = int(np.argmin(to_leader))
        out[names[j]] = {"min_distance_m": float(d[k, f]), "follower": names[1 + int(f)], "t_index": int(k),
                         "leader_distance_m": float(to_leader[kl]), "leader_t_index": kl}
    return out


def approach_line(name: str, approach: dict[str, Any], dt: float) -> str:
    """One intruder's closest approaches as the reports print them (``approach``: an ``intruder_approach`` entry;
    ``dt`` [s] the step)."""
    line = (f"intruder {name}: closest approach {approach['min_distance_m']:.2f} m to {approach['follower']} at "
            f"t = {approach['t_index'] * dt:.1f} s")
    if "leader_distance_m" in approach:  # (a launcher's JSON written before it had none)
        line += f"; to the leader {approach['leader_distance_m']:.2f} m at t = {approach['leader_t_index'] * dt:.1f} s"
    return line


def _slot_frame(sc: Scenario, leader: NDArray[np.float64]) -> NDArray[np.float64]:
    """The leader's state (4,) whose gamma the slots turn with: its ground track in still air; in wind its velocity
    over the steady air mass (its heading: what the followers fly their slots about, docs/wind.md)."""
    if sc.wind is None:
        return leader
    vx = leader[2] * math.cos(leader[3]) - sc.wind.east
    vy = leader[2] * math.sin(leader[3]) - sc.wind.north
    return np.array([leader[0], leader[1], math.hypot(vx, vy), math.atan2(vy, vx)])


def slot_errors(sc: Scenario, states: NDArray[np.float64]) -> NDArray[np.float64]:
    """(K+1, F) distance [m] from each follower to its slot of the mission flown at that step; NaN
    between missions. states (K+1, V, 4), leader first."""
    dt = sc.controller.dt
    out = np.full((states.shape[0], len(sc.followers)), np.nan)
    for k in range(states.shape[0]):
        t = k * dt
        m = next((m for m in sc.missions if m.start - 1e-9 <= t <= m.end + 1e-9), None)
        if m is None:
            continue
        for i, f in enumerate(sc.followers, start=1):
            out[k, i - 1] = np.hypot(*(states[k, i, :2] - slot_position(_slot_frame(sc, states[k, 0]),
                                                                        *m.slots[f.name])))
    return out


def outages(sc: Scenario, states: NDArray[np.float64], source: NDArray[np.int8], slot_tol_m: float = 5.0,
            min_s: float = 0.5) -> list[dict[str, Any]]:
    """Spells without fresh commands, from the simulator's command source (K, V): 0 fresh, 1 held last
    command, 2 flown straight. A spell is a maximal run of steps that are not fresh and either holds
    straight flight or lasts ``min_s`` [s] or more (a realtime command late for one step is not one).

    Each: vehicle, start_s, end_s (first fresh command again; None: never), held_s, straight_s and,
    for a follower, back_in_slot_s: the first time from end_s on within ``slot_tol_m`` of its slot.
    """
    dt = sc.controller.dt
    errs = slot_errors(sc, states) if sc.followers else np.zeros((states.shape[0], 0))
    out: list[dict[str, Any]] = []
    for v, name in enumerate(sc.names):
        src = source[:, v]
        k = 0
        while k < len(src):
            if src[k] == 0:
                k += 1
                continue
            e = k
            while e < len(src) and src[e] != 0:
                e += 1
            run = src[k:e]
            if (run == 2).any() or (e - k) * dt >= min_s - 1e-9:
                item: dict[str, Any] = {"vehicle": name, "start_s": k * dt, "end_s": e * dt if e < len(src) else None,
                                        "held_s": float((run == 1).sum() * dt),
                                        "straight_s": float((run == 2).sum() * dt)}
                if v > 0:
                    ok = np.nonzero(errs[e:, v - 1] <= slot_tol_m)[0] if e < len(src) else np.array([], dtype=int)
                    item["back_in_slot_s"] = float((e + ok[0]) * dt) if ok.size else None
                out.append(item)
            k = e
    return out


def mission_metrics(sc: Scenario, states: NDArray[np.float64], commands: NDArray[np.float64],
                    iterations: NDArray[np.int64] | None = None,
                    solve_time: NDArray[np.float64] | None = None) -> list[dict[str, Any]]:
    """Metrics per mission and follower; states (K+1, V, 4), commands (K, V, 2), solver stats (K, F).

    terminal_range_error_m is |rho - rho_d| at the mission's end (Table 4's "terminal distance"),
    terminal_slot_error_m the distance to the slot point, min_distance_m the smallest distance to
    any other vehicle over the mission, max_abs_u_mps2 the largest |u_i| commanded in it.
    """
    dt = sc.controller.dt
    dist = min_pair_distance(states)
    out = []
    last = states.shape[0] - 1
    for m in sc.missions:
        ks, ke = int(round(m.start / dt)), min(int(round(m.end / dt)), last)
        if ks >= ke:  # the run ended before this mission began
            continue
        lead = states[ke, 0]
        fol: dict[str, Any] = {}
        for i, f in enumerate(sc.followers, start=1):
            rho_d, theta_d = m.slots[f.name]
            rho = float(np.hypot(*(lead[:2] - states[ke, i, :2])))
            slot = slot_position(_slot_frame(sc, lead), rho_d, theta_d)
            entry: dict[str, Any] = {
                "terminal_range_error_m": abs(rho - rho_d),
                "terminal_slot_error_m": float(np.hypot(*(states[ke, i, :2] - slot))),
                "min_distance_m": float(dist[ks:ke + 1, i].min()),
                "max_abs_u_mps2": float(np.abs(commands[ks:ke, i]).max()) if ke > ks else 0.0,
            }
            if iterations is not None and ke > ks:
                it = iterations[ks:ke, i - 1]
                entry["iterations_mean"] = float(it.mean())
                entry["iterations_max"] = int(it.max())
            if solve_time is not None and ke > ks:
                st = solve_time[ks:ke, i - 1] * 1e3
                entry["solve_time_median_ms"] = float(np.median(st))
                entry["solve_time_max_ms"] = float(st.max())
            fol[f.name] = entry
        out.append({"name": m.name, "start_s": m.start, "end_s": m.end,
                    "team_min_distance_m": float(dist[ks:ke + 1].min()), "followers": fol})
    return out


def format_table(sc: Scenario, missions: list[dict[str, Any]], mode: str) -> str:
    """Plain-text table of ours beside the scenario's reference values (Table 4) for ``mode``."""
    ref = sc.reference.get(mode, {}) if isinstance(sc.reference, dict) else {}
    w = max([8] + [len(m["name"]) + 2 for m in missions])
    lines = [f"mode {mode}  (dt = {sc.controller.dt} s, horizon = {sc.controller.horizon} steps"
             f" = {sc.controller.horizon * sc.controller.dt:g} s)",
             f"{'mission':<{w}}{'follower':<9}{'|rho-rho_d| (m)':>16}{'paper':>8}{'slot err (m)':>14}"
             f"{'min dist (m)':>14}{'paper':>8}{'max|u| (m/s2)':>15}"]
    for m in missions:
        for f, e in m["followers"].items():
            r = ref.get(m["name"], {}).get(f, {}) if isinstance(ref, dict) else {}
            pr = r.get("terminal_distance_m")
            pm = r.get("min_distance_m")
            lines.append(f"{m['name']:<{w}}{f:<9}{e['terminal_range_error_m']:>16.2f}"
                         f"{(f'{pr:.2f}' if pr is not None else '-'):>8}{e['terminal_slot_error_m']:>14.2f}"
                         f"{e['min_distance_m']:>14.2f}{(f'{pm:.2f}' if pm is not None else '-'):>8}"
                         f"{e['max_abs_u_mps2']:>15.2f}")
    return "\n".join(lines)
