"""``python -m nmpc_formation.cli.estimate_plot``: a follower's estimate of the leader's acceleration against the truth.

Flies NMPCF-M (no radio) on the ideal and on the noisy paper scenario and plots F1's estimate of the
leader's tangential and normal acceleration beside the leader's true Eq. 37 profile, one column each.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.scenario import load_scenario  # noqa: E402
from ..core.simulator import run_scenario  # noqa: E402

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="estimate_plot", description=__doc__)
    ap.add_argument("--ideal", default="config/scenarios/paper.yaml")
    ap.add_argument("--noisy", default="config/scenarios/paper_noisy.yaml")
    ap.add_argument("--seed", type=int, default=0, help="noise seed of the noisy run")
    ap.add_argument("--out", default="docs/figures/estimate_vs_truth.png")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"estimate_plot: --out {out}: cannot create its folder ({exc.strerror})", file=sys.stderr)
        return 2
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True, sharey="row")
    for col, (title, path, seed) in enumerate((("ideal sensors", args.ideal, None),
                                               ("range 1 m, LOS 0.5 deg, 10 % dropout, rates estimated",
                                                args.noisy, args.seed))):
        sc = load_scenario(path)
        s = run_scenario(sc, "nmpcf-m", seed=seed)
        t = s.t[:-1]
        truth = np.array([sc.leader_profile.at(tk) for tk in t])
        est = s.estimate[:, 0, 0]  # F1's estimate of the leader (M index 0)
        for row, (axis, name) in enumerate(((0, "a_T"), (1, "a_N"))):
            ax = axes[row, col]
            ax.plot(t, truth[:, axis], "k-", lw=1.2, label="leader's true (Eq. 37)")
            ax.plot(t, est[:, axis], "C1-", lw=0.8, label="F1's estimate")
            err = est[20:, axis] - truth[20:, axis]
            ax.set_title(f"{title}\n{name}: rms error after 2 s {np.sqrt(np.mean(err ** 2)):.2f} m/s^2"
                         if row == 0 else f"{name}: rms error after 2 s {np.sqrt(np.mean(err ** 2)):.2f} m/s^2",
                         fontsize=9)
            ax.set_ylabel(f"{name} (m/s^2)")
            ax.grid(alpha=0.3)
            for m in sc.missions[1:]:
                ax.axvline(m.start, color="0.6", lw=0.6, ls="--")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
