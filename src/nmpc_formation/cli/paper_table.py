"""``python -m nmpc_formation.cli.paper_table``: Table 4 as Markdown, ours beside the paper's, all modes.

Besides our default NMPCF-M (tracking filter, estimate decaying over the horizon), the row
``nmpcf-m (Eq. 32)`` holds the estimate constant over the horizon as the paper does; with ideal
sensors its filter gives Eq. 29-30's estimate (to 1e-3 m/s^2), so that row is the paper's method.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from ..core.metrics import mission_metrics
from ..core.scenario import load_scenario
from ..core.simulator import run_scenario


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="paper_table", description=__doc__)
    ap.add_argument("--scenario", default="config/scenarios/paper.yaml")
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    print(f"dt = {sc.controller.dt} s, horizon = {sc.controller.horizon} steps "
          f"({sc.controller.horizon * sc.controller.dt:g} s), method {sc.controller.method}, mu = {sc.controller.mu:g}\n")
    print("| mode | follower | abs(rho-rho_d) I (m) | II | III | paper I | II | III | min dist I (m) | II | III "
          "| paper I | II | III | slot error I (m) | II | III |")
    print("|---|---|" + "---|" * 15)
    rows: list[tuple[str, str, dict[str, Any]]] = [  # FollowerConfig overrides
        ("nmpcf", "nmpcf", {}), ("nmpcf-m", "nmpcf-m", {}), ("nmpcf-m (Eq. 32)", "nmpcf-m", {"maneuver_tau": math.inf}),
        ("nmpcf-zero", "nmpcf-zero", {})]
    for label, mode, options in rows:
        s = run_scenario(sc, mode, **options)
        ms = mission_metrics(sc, s.states, s.commands)
        ref = sc.reference.get(mode, {})
        for f in sc.followers:
            def ours(key: str) -> list[str]:
                return [f"{m['followers'][f.name][key]:.2f}" for m in ms]

            def paper(key: str) -> list[str]:
                return [f"{ref[m['name']][f.name][key]:.2f}" if m["name"] in ref else "-" for m in ms]

            cells = (ours("terminal_range_error_m") + paper("terminal_distance_m") + ours("min_distance_m")
                     + paper("min_distance_m") + ours("terminal_slot_error_m"))
            print(f"| {label} | {f.name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
