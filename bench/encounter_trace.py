"""One campaign flight's encounter, step by step: where a follower's safety filter lost its barrier, and why.

    .venv/bin/python bench/encounter_trace.py CAMPAIGN --variant NAME --seed N [--follower F1] [--intruder X1]
        [--mode nmpcf-m] [--scenario NAME] [--noise NAME] [--set JSON] [--ideal] [--before 6.0] [--after 1.0]

Flies the campaign's run (the variant, seed and mode given; ``--scenario`` and ``--noise`` where the campaign has
several) in-process, as the campaign flies it, and prints for the follower, around its closest approach to the
intruder, one row a step: the true distance to the intruder and to the leader, the filter's status (changed the
command, infeasible, barrier h [m] and the vehicle that bounds it) and the command flown [m/s^2]. ``--set`` adds
scenario keys over the variant's (JSON, e.g. '{"controller.safety_best_effort": "longest_clear"}'); ``--ideal``
flies the same run on ideal sensors (no noise, no dropout). Ends with a summary line: the closest approach, the
first step the intruder bounded the barrier and the first infeasible step (time, true distance). Not a timing; every
figure is a function of the code.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from nmpc_formation.campaign.flight import row_axes
from nmpc_formation.campaign.spec import CampaignError, apply_axes, load_campaign
from nmpc_formation.core.errors import FormationError
from nmpc_formation.core.follower import FollowerController, FollowerOutput, Measurement
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario


def _args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", type=Path)
    ap.add_argument("--variant", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--mode", default="nmpcf-m")
    ap.add_argument("--scenario", default=None, help="the scenario's name, as in the campaign's rows (when several)")
    ap.add_argument("--noise", default=None, help="the noise level's name (when several)")
    ap.add_argument("--follower", default="F1")
    ap.add_argument("--intruder", default="X1")
    ap.add_argument("--set", default="{}", help="scenario keys over the variant's (JSON object)")
    ap.add_argument("--ideal", action="store_true", help="no sensor noise and no dropout")
    ap.add_argument("--before", type=float, default=6.0, help="seconds printed before the closest approach")
    ap.add_argument("--after", type=float, default=1.0, help="seconds printed after it")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    a = _args(argv)
    try:
        extra = json.loads(a.set)
    except ValueError as exc:
        extra = exc
    if not isinstance(extra, dict):
        shown = a.set if len(a.set) <= 80 else a.set[:77] + "..."
        print(f"encounter_trace: --set {shown!r}: not a JSON object of scenario keys ({str(extra)[:120]})",
              file=sys.stderr)
        return 2
    try:
        camp = load_campaign(a.campaign)
        runs = [(r, ax) for r in camp.runs if (ax := row_axes(r))["variant"] == a.variant and ax["seed"] == a.seed
                and ax["mode"] == a.mode and a.scenario in (None, ax["scenario"]) and a.noise in (None, ax["noise"])]
        if not runs:
            raise ValueError(f"no run with variant {a.variant!r}, seed {a.seed} and mode {a.mode!r}"
                             + "".join(f", {k} {v!r}" for k, v in (("scenario", a.scenario), ("noise", a.noise)) if v))
        cells = sorted({f"{ax['scenario']} / {ax['noise']}" for _, ax in runs})
        if len(cells) > 1:
            more = f"; and {len(cells) - 10} more" if len(cells) > 10 else ""
            raise ValueError(f"several runs match: give --scenario and --noise, one of {'; '.join(cells[:10])}{more}")
        cfg = copy.deepcopy(runs[0][0].config)
        cfg["variant"]["set"].update(extra)
        sc = parse_scenario(apply_axes(cfg), f"encounter_trace seed {a.seed}")
    except (ValueError, CampaignError, FormationError, OSError) as exc:
        print(f"encounter_trace: {exc}", file=sys.stderr)
        return 2
    if a.ideal:
        sc = dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, range_noise=0.0, los_noise=0.0,
                                                                 dropout=0.0))
    names = sc.all_names
    if a.follower not in names or a.intruder not in names:
        print(f"encounter_trace: vehicles are {', '.join(names)}: no {a.follower!r} or {a.intruder!r}", file=sys.stderr)
        return 2
    seen: dict[int, FollowerOutput] = {}

    def observe(ctl: FollowerController, meas: Measurement, out: FollowerOutput) -> None:
        if ctl.config.name == a.follower:
            seen[int(round(meas.t / sc.controller.dt))] = out

    s = run_scenario(sc, a.mode, seed=a.seed, observe=observe)
    fi, xi = names.index(a.follower), names.index(a.intruder)
    others = [n for n in names if n != a.follower]
    d_x = np.hypot(*(s.states[:, fi, :2] - s.states[:, xi, :2]).T)
    d_l = np.hypot(*(s.states[:, fi, :2] - s.states[:, 0, :2]).T)
    k0 = int(np.argmin(d_x))
    print(f"| t (s) | to {a.intruder} (m) | to {names[0]} (m) | changed | infeasible | h (m) | bound by | a_T | a_N |")
    print("|---|---|---|---|---|---|---|---|---|")
    first_bound = first_infeasible = None
    for k in sorted(seen):
        st = seen[k].safety
        who = others[st.vehicle] if st is not None and st.vehicle >= 0 else "-"
        if st is not None and who == a.intruder and first_bound is None:
            first_bound = k
        if st is not None and st.infeasible and first_infeasible is None:
            first_infeasible = k
        if not k0 - a.before / s.dt <= k <= k0 + a.after / s.dt:
            continue
        cmd = seen[k].command
        flags = ("off", "off", "-") if st is None else ("yes" if st.active else "", "yes" if st.infeasible else "",
                                                        f"{st.barrier:.2f}")
        print(f"| {s.t[k]:.1f} | {d_x[k]:.1f} | {d_l[k]:.1f} | {flags[0]} | {flags[1]} | {flags[2]} | {who} | "
              f"{cmd[0]:.2f} | {cmd[1]:.2f} |")

    def when(k: int | None) -> str:
        return "never" if k is None else f"t = {s.t[k]:.1f} s at {d_x[k]:.1f} m"

    print(f"\n{a.follower}-{a.intruder} closest {d_x[k0]:.1f} m at t = {s.t[k0]:.1f} s; {a.intruder} first bounds the "
          f"barrier {when(first_bound)}; first infeasible step (any vehicle) {when(first_infeasible)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
