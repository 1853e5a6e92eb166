"""Is the tracker's uncertainty true? The safety filter's assumption, measured (issues 27 and 28).

    .venv/bin/python bench/track_consistency.py [--scenario four_followers] [--seeds 5] [--cells 1x lat0.3 ...]

The filter (docs/safety_filter.md) assumes each tracked vehicle's true relative position is within k sigma of its
estimate (sigma the square root of the position covariance's largest eigenvalue, k = ``safety_sigma_k`` = 3) and its
relative velocity within k sigma_v. Every step, for each follower and each vehicle it tracks, this compares the
track the solver and the filter were given (the tracker predicted to the step's time, as ``relative_tracks``
converts it) with the truth, and prints per cell, pooled over followers, tracked vehicles and seeds, for the pairs
closer than ``--near`` (150 m: where a conflict can form within the filter's horizon):

- the steps compared; the share with the position error beyond 3 sigma, and the velocity error beyond 3 sigma_v;
- the 99th percentile and the largest of |error| / sigma, position and velocity;
- the largest position error [m] and the sigma the track claimed then;
- the closest any two vehicles came in those flights [m].

Cells (``--cells``): ``1x`` / ``2x`` / ``3x`` the campaigns' noise levels (1 m, 0.5 deg, 10 % dropout, times 1-3,
rates estimated), ``lat0.1`` / ``lat0.3`` 1x with that sensing latency (compensated), ``lat0.3raw`` without the
compensation, ``light`` / ``moderate`` 1x in that turbulence. NMPCF-M, the filter off (what the tracker sees does
not depend on it, except through the flight). In-process, point mass; about 10 s a four_followers flight on a quiet
2-core VM.

``--process``: the tracker's process alone (``core.tracker.process``, a second-order step in polar coordinates) on
a synthetic pass: two vehicles at 15 m/s or 30 m/s each, head-on, 26 m apart abeam, both flying a_N = +-2 g flipped
every step (the other also a_T +2 g then -2 g), each start 0-2.6 s, predicted 1 and 3 steps ahead with the true
accelerations and with the other's held at its first step's; the largest position error against RK4 truth [m].
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nmpc_formation.core.metrics import min_pair_distance
from nmpc_formation.core.safety_filter import relative_tracks
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"
K = 3.0
CELLS: dict[str, dict[str, Any]] = {
    "1x": {"sensors": {"noise": 1.0}},
    "2x": {"sensors": {"noise": 2.0}},
    "3x": {"sensors": {"noise": 3.0}},
    "lat0.1": {"sensors": {"noise": 1.0, "latency_s": 0.1}},
    "lat0.3": {"sensors": {"noise": 1.0, "latency_s": 0.3}},
    "lat0.3raw": {"sensors": {"noise": 1.0, "latency_s": 0.3, "latency_compensation": False}},
    "light": {"sensors": {"noise": 1.0}, "wind": {"turbulence": "light"}},
    "moderate": {"sensors": {"noise": 1.0}, "wind": {"turbulence": "moderate"}},
}


def _scenario(name: str, cell: str, sets: tuple[str, ...] = ()) -> Any:
    """The scenario ``name`` with the cell's sensors and air, and ``sets`` ("section.key=value", a YAML value)."""
    path = SCENARIOS / f"{name}.yaml"
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    spec = CELLS[cell]
    s = dict(spec["sensors"])
    f = s.pop("noise")
    doc["sensors"] = {**(doc.get("sensors") or {}), "range_noise_m": f, "los_noise_deg": 0.5 * f,
                      "dropout_probability": 0.1 * f, "rates": "estimated", **s}
    if "wind" in spec:
        doc["wind"] = {**(doc.get("wind") or {}), **spec["wind"]}
    for item in sets:
        key, _, value = item.partition("=")
        section, _, leaf = key.partition(".")
        doc.setdefault(section, {})[leaf] = yaml.safe_load(value)
    return parse_scenario(doc, str(path))


def _flight(sc: Any, seed: int, near: float) -> tuple[np.ndarray, float]:
    """Fly ``sc`` with NMPCF-M; rows (N, 10) per compared pair and step: position error [m], its sigma [m], velocity
    error [m/s], its sigma [m/s], true range [m], true range rate [m/s], seed, step, follower and other (indices in
    ``sc.all_names``); and the closest two vehicles came [m]."""
    seen: list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    names = sc.all_names
    dt = sc.controller.dt

    def recording(ctl: Any, meas: Any, out: Any) -> None:
        now = ctl._now
        if now is not None:
            own = np.asarray(meas.own[:2], dtype=np.float64)
            init, _, _ = now.snapshot(float(own[0]), float(own[1]), np.zeros(6))
            pos, vel, pcov, vcov = relative_tracks(init[:, :4], init[:, 4:6], own, now.p[:, :4, :4])
            seen.append((int(round(meas.t / dt)), names.index(ctl.config.name), now.active.copy(), pos, vel,
                         pcov, vcov))

    s = run_scenario(sc, "nmpcf-m", seed=seed, observe=recording)
    rows = []
    for k, i, active, pos, vel, pcov, vcov in seen:
        x = s.states[k]
        others = [j for j in range(len(names)) if j != i]
        dp = x[others, :2] - x[i, :2]
        dv = (x[others, 2:3] * np.stack([np.cos(x[others, 3]), np.sin(x[others, 3])], axis=-1)
              - x[i, 2] * np.array([np.cos(x[i, 3]), np.sin(x[i, 3])]))
        rng = np.hypot(dp[:, 0], dp[:, 1])
        use = active & (rng < near)
        sp = np.sqrt(np.linalg.eigvalsh(pcov)[:, -1])
        sv = np.sqrt(np.linalg.eigvalsh(vcov)[:, -1])
        rdot = np.einsum("ij,ij->i", dp, dv) / np.maximum(rng, 1e-9)
        for m in np.nonzero(use)[0]:
            rows.append((np.hypot(*(pos[m] - dp[m])), sp[m], np.hypot(*(vel[m] - dv[m])), sv[m], rng[m], rdot[m],
                         seed, k, i, others[m]))
    return np.array(rows).reshape(-1, 10), float(min_pair_distance(s.states).min())


def process_check() -> None:
    """Print the ``--process`` table."""
    from nmpc_formation.core.dynamics import relative_polar, rk4_step, state_from_velocity
    from nmpc_formation.core.tracker import process

    dt, g2 = 0.1, 2 * 9.81
    print("| speed each (m/s) | closest (m) | 1 step, true accel | 3 steps, true accel | 3 steps, other's held |")
    print("|---|---|---|---|---|")
    for v in (15.0, 30.0):
        s = np.array([state_from_velocity(v, 0.0, 0.0, 0.0), state_from_velocity(-v, 0.0, 3.0 * v, 26.0)])
        states, cmds = [s], []
        for k in range(30):
            a = np.array([[0.0, g2 if k % 2 else -g2], [g2 if k < 15 else -g2, -g2 if k % 2 else g2]])
            cmds.append(a)
            s = rk4_step(s, a, dt, 4)
            states.append(s)
        worst = {(1, False): 0.0, (3, False): 0.0, (3, True): 0.0}
        for k in range(27):
            for n, held in worst:
                x = np.append(relative_polar(states[k][0], states[k][1][None])[0], cmds[k][1])[None]
                for j in range(n):
                    if not held:
                        x[0, 4:6] = cmds[k + j][1]
                    o = states[k + j][0]
                    x, _ = process(x, float(o[2]), float(o[3]), cmds[k + j][0], dt)
                q = relative_polar(states[k + n][0], states[k + n][1][None])[0]
                e = np.hypot(x[0, 0] * np.cos(x[0, 1]) - q[0] * np.cos(q[1]),
                             x[0, 0] * np.sin(x[0, 1]) - q[0] * np.sin(q[1]))
                worst[(n, held)] = max(worst[(n, held)], float(e))
        closest = min(float(np.hypot(*(x[1, :2] - x[0, :2]))) for x in states)
        print(f"| {v:g} | {closest:.1f} | {worst[(1, False)]:.2f} | {worst[(3, False)]:.2f} | {worst[(3, True)]:.2f} |")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="four_followers", help="a file in config/scenarios, without .yaml")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--near", type=float, default=150.0, help="compare pairs closer than this [m]")
    ap.add_argument("--set", nargs="*", default=[], metavar="SECTION.KEY=VALUE",
                    help="scenario keys for every cell, e.g. estimator.maneuver_jerk_psd_m2ps5=300")
    ap.add_argument("--worst", type=int, default=0, help="also list the N largest position errors of each cell")
    ap.add_argument("--cells", nargs="+", default=["1x", "2x", "lat0.1", "lat0.3", "lat0.3raw", "light"],
                    choices=sorted(CELLS))
    ap.add_argument("--process", action="store_true", help="only the process on a synthetic pass (see above)")
    a = ap.parse_args(argv)
    if a.process:
        process_check()
        return
    print(f"{a.scenario}, NMPCF-M, seeds 0-{a.seeds - 1}, pairs closer than {a.near:g} m, k = {K:g}"
          f"{', ' + ', '.join(a.set) if a.set else ''}\n")
    print("| cell | pair-steps | pos > 3 sigma | vel > 3 sigma_v | pos err / sigma p99, max | vel err / sigma_v p99, "
          "max | largest pos error [m] (sigma then) | closest [m] |")
    print("|---|---|---|---|---|---|---|---|")
    worst: list[tuple[str, Any, np.ndarray]] = []
    for cell in a.cells:
        sc = _scenario(a.scenario, cell, tuple(a.set))
        flights = [_flight(sc, seed, a.near) for seed in range(a.seeds)]
        r = np.concatenate([f[0] for f in flights])
        closest = min(f[1] for f in flights)
        zp, zv = r[:, 0] / np.maximum(r[:, 1], 1e-9), r[:, 2] / np.maximum(r[:, 3], 1e-9)
        w = int(np.argmax(r[:, 0]))
        print(f"| {cell} | {len(r)} | {100 * np.mean(zp > K):.2f} % | {100 * np.mean(zv > K):.2f} % | "
              f"{np.percentile(zp, 99):.1f}, {zp.max():.1f} | {np.percentile(zv, 99):.1f}, {zv.max():.1f} | "
              f"{r[w, 0]:.1f} ({r[w, 1]:.1f}) at {r[w, 4]:.0f} m | {closest:.1f} |", flush=True)
        worst.append((cell, sc, r))
    for cell, sc, r in worst if a.worst else []:
        print(f"\n{cell}: the {a.worst} largest position errors (one per follower, vehicle and seed)")
        seen: set[tuple[int, int, int]] = set()
        for w in np.argsort(-r[:, 0]):
            key = (int(r[w, 6]), int(r[w, 8]), int(r[w, 9]))
            if key in seen:
                continue
            seen.add(key)
            print(f"  seed {key[0]}, t = {r[w, 7] * sc.controller.dt:.1f} s, {sc.all_names[key[1]]} of "
                  f"{sc.all_names[key[2]]}: {r[w, 0]:.1f} m ({r[w, 0] / r[w, 1]:.1f} sigma), range {r[w, 4]:.0f} m, "
                  f"range rate {r[w, 5]:.1f} m/s, velocity error {r[w, 2]:.1f} m/s ({r[w, 2] / r[w, 3]:.1f} sigma_v)")
            if len(seen) == a.worst:
                break


if __name__ == "__main__":
    main()
