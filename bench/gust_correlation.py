"""How much of the flight-test cell's turbulence cost is the gusts' independence between the Cubs (issue 28).

    .venv/bin/python bench/gust_correlation.py [--seeds 0 40] [--gusts shared|independent|both]

JSBSim gives each aircraft its own turbulence generator (``vehicle_seed(seed, i)``): the leader and the two
followers, 55-70 m apart, fly through uncorrelated gusts. In real air they would be correlated (MIL-F-8785C's low
altitude scale length L_u is a few hundred metres). This flies ``config/campaigns/jsbsim_energy.yaml``'s
flight-test cell (light turbulence, 0.1 s of sensing latency compensated, 1x noise, NMPCF-M) with the campaign's own
``fly`` as shipped (independent gusts) and with every aircraft given the leader's turbulence seed (shared: the
same gust series for all, the fully correlated bound), and prints, per setting, the terminal error over all
missions and followers (p50, p90, max), the p90 per mission and follower, and the closest approach. In-process, one
flight at a time (about 4 s a flight on a quiet 2-core VM).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import nmpc_formation.core.truth.jsbsim_truth as jsbsim_truth
from nmpc_formation.campaign.flight import fly
from nmpc_formation.campaign.spec import load_campaign

CAMPAIGN = Path(__file__).resolve().parents[1] / "config" / "campaigns" / "jsbsim_energy.yaml"
CELL = "light, 0.1 s compensated"


def _flights(gusts: str, seeds: range) -> tuple[list[str], np.ndarray, list[float]]:
    """(terminal keys, terminal range errors (runs, keys) [m], closest approach of each run [m])."""
    runs = [r for r in load_campaign(CAMPAIGN).runs
            if r.config["variant"]["name"] == CELL and r.config["mode"] == "nmpcf-m" and r.config["seed"] in seeds]
    shipped = jsbsim_truth.vehicle_seed
    if gusts == "shared":
        jsbsim_truth.vehicle_seed = lambda seed, vehicle: shipped(seed, 0)  # type: ignore[assignment]
    try:
        rows = [fly(r) for r in runs]
    finally:
        jsbsim_truth.vehicle_seed = shipped  # type: ignore[assignment]
    failed = [r["error"] for r in rows if r.get("error")]
    if failed:
        raise SystemExit(f"gust_correlation: {len(failed)} flights failed, the first: {failed[0]}")
    return rows[0]["terminal_keys"], np.array([r["terminal_range_m"] for r in rows]), [
        float(r["min_separation_m"]) for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 40), metavar=("START", "STOP"))
    ap.add_argument("--gusts", choices=("shared", "independent", "both"), default="both")
    args = ap.parse_args()
    seeds = range(*args.seeds)
    print(f"| gusts ({len(seeds)} seeds) | terminal p50 / p90 / max (m) | p90 per mission / follower (m) "
          "| closest (m) |")
    print("|---|---|---|---|")
    for gusts in (("independent", "shared") if args.gusts == "both" else (args.gusts,)):
        keys, t, sep = _flights(gusts, seeds)
        per = ", ".join(f"{k} {np.percentile(t[:, i], 90):.2f}" for i, k in enumerate(keys))
        print(f"| {gusts} | {np.median(t):.2f} / {np.percentile(t, 90):.2f} / {t.max():.2f} | {per} | {min(sep):.1f} |",
              flush=True)


if __name__ == "__main__":
    main()
