"""How long a follower's estimate of another vehicle's acceleration stays true: the basis of
``estimator.others_maneuver_tau_s``; and what teammates fly: the basis of ``safety_teammate_accel_max_mps2``
(issue 27, docs/safety_filter.md).

    .venv/bin/python bench/estimate_persistence.py [--noise 1 2] [--seeds 4]
    .venv/bin/python bench/estimate_persistence.py --flown [--seeds 20]
    .venv/bin/python bench/estimate_persistence.py --watch [--seeds 5]

The paper's scenario, NMPCF-M, range / LOS / dropout noise of 1 m / 0.5 deg / 10 % times the factor, rates estimated,
whole flights. Every step each follower's tracker estimates the others' [a_T, a_N]; on the point mass what they flew
is their command. Printed per factor, for the leader and for the teammate, pooled over both followers and the seeds,
from 5 s into the flight on:

- the autocorrelation of the estimate's error e = a_hat - a at lags 0-5 s: how long an error persists;
- c(s) = sum(a_hat(t) . a(t + s)) / sum(|a_hat(t)|^2): the share of today's estimate that is flown s later (the
  least-squares gain of a predictor that scales it; 1 for a perfect, held estimate).

``--watch``: what ``core.teammate_monitor`` can see of it where teammates fly hard: four_followers_swap.yaml, NMPCF-M
(the estimate alone), the filter on with teammates at 1 g, 1x and 2x noise, seeds 0 .. N-1 (5): the teammates' flown
|u| and each follower's estimate of them, and how many of the steps flown above 1 g the estimate saw above 1 g within
a second, the tracks' IMM above ``--imm`` (0.2: ``controller.safety_teammate_maneuver_probability``) within a
second, or either; and how often the IMM is above it in the paper's formation flight (its false alarms).

``--flown``: the magnitude of the commands the followers and the leader flew in config/campaigns/no_false_alarms.yaml's
second variant (2x noise, perturbed starts, auto@20, the others' estimates fading in 1 s, the filter off), seeds
0 .. N-1: percentiles and the share of follower steps above 1 g.

In-process, about 2 s a flight on a quiet 2-core VM.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

PAPER = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper.yaml"
NO_FALSE_ALARMS = Path(__file__).resolve().parents[1] / "config" / "campaigns" / "no_false_alarms.yaml"
LAGS_S = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0)
SKIP_S = 5.0


def _flight(noise: float, seed: int) -> tuple[dict[str, np.ndarray], np.ndarray, float]:
    """Each follower's estimates (T, M, 2) by name, the commands flown (T, V, 2) and dt [s]."""
    doc = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    doc["sensors"] = {"range_noise_m": noise, "los_noise_deg": 0.5 * noise, "dropout_probability": 0.1 * noise,
                      "rates": "estimated"}
    sc = parse_scenario(doc, str(PAPER))
    seen, s = _recorded(sc, seed)
    return seen, s.commands, sc.controller.dt


def _recorded(sc: Any, seed: int, imm: dict[str, list[np.ndarray]] | None = None) -> tuple[
        dict[str, np.ndarray], Any]:
    """Fly ``sc`` with NMPCF-M: each follower's estimates (T, M, 2) by name, and the Series; with ``imm`` (a dict to
    fill) also each follower's (M,) IMM manoeuvring probabilities per step."""
    seen: dict[str, list[np.ndarray]] = {}

    def recording(ctl: Any, meas: Any, out: Any) -> None:
        seen.setdefault(ctl.config.name, []).append(out.estimate.copy())
        if imm is not None and ctl.tracks is not None and ctl.tracks.maneuvering is not None:
            imm.setdefault(ctl.config.name, []).append(ctl.tracks.maneuvering.copy())

    s = run_scenario(sc, "nmpcf-m", seed=seed, observe=recording)
    return {k: np.array(v) for k, v in seen.items()}, s


def flown_table(seeds: int) -> None:
    """Print what the vehicles flew in no_false_alarms.yaml's second variant, seeds 0 .. seeds - 1."""
    import copy

    from nmpc_formation.campaign.spec import apply_axes, load_campaign

    runs = [r for r in load_campaign(NO_FALSE_ALARMS).runs
            if r.config["variant"]["name"] == "others tau 1 s" and r.config["seed"] < seeds]
    lead, team = [], []
    for run in runs:
        sc = parse_scenario(apply_axes(copy.deepcopy(run.config)), str(NO_FALSE_ALARMS))
        u = run_scenario(sc, run.config["mode"], seed=run.config["seed"]).commands
        size = np.hypot(u[..., 0], u[..., 1])
        lead.append(size[:, 0])
        team.append(size[:, 1:].ravel())
    ld, tm = np.concatenate(lead), np.concatenate(team)
    q = (50, 90, 99, 99.9)
    print(f"{len(runs)} flights; followers |u| p50/p90/p99/p99.9 " + "/".join(f"{v:.2f}" for v in np.percentile(tm, q))
          + f", max {tm.max():.2f} m/s^2, {100 * (tm > 9.81).mean():.2f} % of steps above 9.81")
    print("leader |u| p50/p90/p99/p99.9 " + "/".join(f"{v:.2f}" for v in np.percentile(ld, q))
          + f", max {ld.max():.2f}")


def watch_table(seeds: int, imm_p: float) -> None:
    """Print what the followers' estimates, and their tracks' IMM, see of teammates flying above 1 g in the head-on
    swap, and how often the IMM calls a teammate manoeuvring in the paper's formation flight (its false alarms)."""
    path = PAPER.with_name("four_followers_swap.yaml")
    for noise in (1.0, 2.0):
        est_all, imm_all, flown_all = [], [], []
        for seed in range(seeds):
            sc = _noisy(path, noise)
            probs: dict[str, list[np.ndarray]] = {}
            seen, s = _recorded(sc, seed, probs)
            names = list(sc.all_names)
            start = int(round(SKIP_S / sc.controller.dt))
            for f, est in seen.items():  # est: (T, M, 2)
                mu = np.array(probs[f])
                others = [n for n in names if n != f]
                for j, other in enumerate(others[1:], start=1):  # the teammates (no intruder here)
                    v = names.index(other)
                    est_all.append(np.hypot(est[start:, j, 0], est[start:, j, 1]))
                    imm_all.append(mu[start:, j])
                    flown_all.append(np.hypot(s.commands[start:, v, 0], s.commands[start:, v, 1]))
        e, u = np.concatenate(est_all), np.concatenate(flown_all)
        hard = [(es, im, k) for es, im, fl in zip(est_all, imm_all, flown_all) for k in np.flatnonzero(fl > 9.81)]
        by_est = sum(bool((es[k:k + 10] > 9.81).any()) for es, _, k in hard)
        by_imm = sum(bool((im[k:k + 10] > imm_p).any()) for _, im, k in hard)
        either = sum(bool((es[k:k + 10] > 9.81).any() or (im[k:k + 10] > imm_p).any()) for es, im, k in hard)
        calm = []
        for seed in range(seeds):
            probs = {}
            _recorded(_noisy(PAPER, noise), seed, probs)
            calm += [np.array(v)[int(round(SKIP_S / 0.1)):, 1:].ravel() for v in probs.values()]
        q = (50, 99, 99.9)
        print(f"noise {noise:g}x, {seeds} flights: teammates flew |u| p50/p99/p99.9 "
              + "/".join(f"{x:.1f}" for x in np.percentile(u, q)) + f" m/s^2, {100 * (u > 9.81).mean():.2f} % of steps "
              f"above 1 g; estimated p50/p99/p99.9 " + "/".join(f"{x:.1f}" for x in np.percentile(e, q))
              + f", {100 * (e > 9.81).mean():.2f} % above 1 g; of the {len(hard)} steps flown above 1 g, seen within "
              f"1 s: {by_est} by the estimate above 1 g, {by_imm} by the IMM above {imm_p:g}, {either} by either; "
              f"the paper's formation flight: IMM above {imm_p:g} in "
              f"{100 * float(np.mean(np.concatenate(calm) > imm_p)):.2f} % of teammate-steps", flush=True)


def _noisy(path: Path, noise: float) -> Any:
    """``path`` with noisy sensing (``noise`` x 1 m, 0.5 deg, 10 % dropout, rates estimated), the filter on with
    teammates at 1 g (the monitor's setting)."""
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    doc["sensors"] = {"range_noise_m": noise, "los_noise_deg": 0.5 * noise, "dropout_probability": 0.1 * noise,
                      "rates": "estimated"}
    doc["controller"].update(safety_filter=True, safety_teammate_accel_max_mps2=9.81)
    doc.pop("reference", None)
    return parse_scenario(doc, str(path))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--noise", type=float, nargs="+", default=[1.0, 2.0], help="noise factors (1: 1 m, 0.5 deg, 10 %%)")
    ap.add_argument("--seeds", type=int, default=None, help="noise seeds 0 .. N-1 (4; with --flown 20)")
    ap.add_argument("--flown", action="store_true", help="what the vehicles flew (see above)")
    ap.add_argument("--watch", action="store_true", help="what the estimates see of a hard-flying teammate (above)")
    ap.add_argument("--imm", type=float, default=0.2, help="with --watch: the IMM manoeuvring probability threshold")
    a = ap.parse_args()
    if a.watch:
        watch_table(5 if a.seeds is None else a.seeds, a.imm)
        return
    if a.flown:
        flown_table(20 if a.seeds is None else a.seeds)
        return
    a.seeds = 4 if a.seeds is None else a.seeds
    for noise in a.noise:
        err = {k: np.zeros(len(LAGS_S)) for k in ("leader", "teammate")}
        num = {k: np.zeros(len(LAGS_S)) for k in err}
        den = dict.fromkeys(err, 0.0)
        for seed in range(a.seeds):
            est, cmd, dt = _flight(noise, seed)
            lags = [int(round(s / dt)) for s in LAGS_S]
            start, stop = int(round(SKIP_S / dt)), cmd.shape[0] - max(lags)
            for name, rows in (("F1", (0, 2)), ("F2", (0, 1))):  # others: the leader, the other follower
                for row, vehicle, kind in ((0, rows[0], "leader"), (1, rows[1], "teammate")):
                    a_hat, flown = est[name][:, row], cmd[:, vehicle]
                    e = a_hat - flown
                    for i, lag in enumerate(lags):
                        err[kind][i] += (e[start:stop] * e[start + lag:stop + lag]).sum()
                        num[kind][i] += (a_hat[start:stop] * flown[start + lag:stop + lag]).sum()
                    den[kind] += (a_hat[start:stop] ** 2).sum()
        for kind in err:
            r, c = err[kind] / err[kind][0], num[kind] / den[kind]
            print(f"noise {noise:g}x, {kind:8s}: error autocorrelation "
                  + ", ".join(f"{s:g} s {v:+.2f}" for s, v in zip(LAGS_S, r)))
            print(f"noise {noise:g}x, {kind:8s}: c(s) share flown later      "
                  + ", ".join(f"{s:g} s {v:+.2f}" for s, v in zip(LAGS_S, c)))


if __name__ == "__main__":
    main()
