"""F1's estimate of the leader's acceleration against its truth, with late measurements (docs/sensing.md).

    .venv/bin/python -m bench.sensing_figure --out docs/figures/estimate_latency.png

NMPCF-M (no radio) on the paper's scenario with 1x noise (config/scenarios/paper_noisy.yaml), seed 0: latency 0 s, and
0.3 s with and without the compensation; the leader's true a_T and a_N (Eq. 37) in black. The first 30 s, where the
leader manoeuvres hardest. The RMS error over 5-30 s of each curve is in the legend.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from nmpc_formation.core.scenario import load_scenario  # noqa: E402
from nmpc_formation.core.simulator import run_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = (("latency 0 s", 0.0, True, "tab:blue"), ("latency 0.3 s, compensated", 0.3, True, "tab:green"),
         ("latency 0.3 s, not compensated", 0.3, False, "tab:red"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "config/scenarios/paper_noisy.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--until", type=float, default=30.0, help="end of the plotted window [s]")
    ap.add_argument("--out", default=str(ROOT / "docs/figures/estimate_latency.png"))
    a = ap.parse_args(argv)
    base = load_scenario(Path(a.scenario))
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    truth_drawn = False
    for label, lat, comp, color in CASES:
        sc = dataclasses.replace(base, sensors=dataclasses.replace(base.sensors, latency_s=lat,
                                                                   latency_compensation=comp))
        s = run_scenario(sc, "nmpcf-m", seed=a.seed)
        t = s.t[:-1]
        w = t <= a.until
        judged = (t >= 5.0) & w
        for ax, i, name in ((axes[0], 0, "a_T"), (axes[1], 1, "a_N")):
            if not truth_drawn:
                ax.plot(t[w], s.commands[w, 0, i], color="black", lw=2.0, label="leader's truth")
            rms = float(np.sqrt(np.mean((s.estimate[judged, 0, 0, i] - s.commands[judged, 0, i]) ** 2)))
            ax.plot(t[w], s.estimate[w, 0, 0, i], color=color, lw=1.0, label=f"{label} (RMS {rms:.2f} m/s$^2$)")
            ax.set_ylabel(f"leader {name} (m/s$^2$)")
        truth_drawn = True
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("t (s)")
    axes[0].set_title("F1's estimate of the leader's acceleration, NMPCF-M, range 1 m, LOS 0.5 deg, 10 % dropout")
    fig.tight_layout()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
