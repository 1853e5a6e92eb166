"""Step responses of the autopilot on JSBSim aircraft: commanded against achieved a_T and a_N, bank, altitude.

    .venv/bin/python -m bench.autopilot_steps [--aircraft J3Cub c172p] [--out docs/figures]

Each aircraft is trimmed level at 30 m/s and 300 m, flies 2 s of zero command, then one step for 18 s: a_N of
+0.5 g (a left turn), -0.5 g, g tan(30 deg) (a 30 deg bank), a_T of +0.3 and -0.3 m/s^2. Writes
``<out>/autopilot_steps_<aircraft>.png`` and prints per step the settling time into a band (10 % of a_N, 0.1 m/s^2
of a_T), the overshoot, the steady value (mean of the last 5 s) and the largest altitude change. The autopilot's
gains are the defaults of ``core.truth.autopilot.AutopilotGains`` (tuned on the J3Cub) for every aircraft.

It also writes ``<out>/autopilot_energy_<aircraft>.png``: a_T steps of +-1.0 m/s^2 for 8 s (more than the J3Cub's
throttle gives, +0.7 / -0.5), then 0, flown with the energy trade (``energy_band_m`` 40, paper_jsbsim_energy.yaml)
and without, and prints the mean a_T achieved 1-6 s after the step, the height borrowed and what is left of it 40 s
after the command ends, for the ``--energy-aircraft`` (the J3Cub: the trade's thresholds are its; the c172p on the
J3Cub's gains sinks 240-300 m after a -1.0 m/s^2 step with the trade and without: its own gains are not done).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from nmpc_formation.core.scenario.aircraft import AircraftFiles, find_aircraft  # noqa: E402
from nmpc_formation.core.truth.autopilot import AutopilotGains, G  # noqa: E402
from nmpc_formation.core.truth.step_response import StepResponse, fly_step, settling_time  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STEPS = (("a_N +0.5 g", 0.0, 0.5 * G), ("a_N -0.5 g", 0.0, -0.5 * G),
         ("bank 30 deg", 0.0, G * math.tan(math.radians(30.0))), ("a_T +0.3", 0.3, 0.0), ("a_T -0.3", -0.3, 0.0))


def _row(label: str, r: StepResponse, a_t: float, a_n: float) -> str:
    turn = a_n != 0.0
    y, target = (r.a_n, a_n) if turn else (r.a_t, a_t)
    band = 0.1 * abs(a_n) if turn else 0.1
    settle = settling_time(r.t, y, target, band, r.t_step)
    last = (r.t >= r.t[-1] - 5.0) & np.isfinite(y)
    overshoot = 100.0 * (float(np.nanmax(y * np.sign(target))) / abs(target) - 1.0)
    steady = float(np.mean(y[last]))
    dh = float(np.max(np.abs(r.altitude - r.altitude[0])))
    return (f"| {label} | {target:+.2f} | {settle:.2f} (band {band:.2f}) | {overshoot:.0f} % | {steady:+.3f} | "
            f"{dh:.2f} | {math.degrees(float(r.phi[-1])):+.1f} |")


def _aircraft(name: str) -> AircraftFiles:
    """The JSBSim aircraft ``name``, or exit with one line."""
    aircraft = find_aircraft(name)
    if aircraft is None:
        msg = f"no JSBSim aircraft {name!r}"
        raise SystemExit(msg)
    return aircraft


def figure(name: str, out: Path) -> list[str]:
    """Fly every step on aircraft ``name``, draw them to ``out``; the table rows."""
    aircraft = _aircraft(name)
    flights = [(label, a_t, a_n, fly_step(aircraft, a_t, a_n)) for label, a_t, a_n in STEPS]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for i, (label, _, a_n, r) in enumerate(flights):
        color = f"C{i}"  # one colour per step in every panel
        if a_n:
            ax[0, 0].plot(r.t, r.a_n, color=color, label=f"{label} achieved")
            ax[0, 0].plot(r.t, r.a_n_cmd, "--", color=color, lw=0.8)
            ax[1, 0].plot(r.t, np.degrees(r.phi), color=color, label=f"{label}")
            ax[1, 0].plot(r.t, np.degrees(r.phi_cmd), "--", color=color, lw=0.8)
        else:
            ax[0, 1].plot(r.t, r.a_t, color=color, label=f"{label} achieved")
            ax[0, 1].plot(r.t, r.a_t_cmd, "--", color=color, lw=0.8)
        ax[1, 1].plot(r.t, r.altitude, color=color, label=label)
    ax[0, 0].set_ylabel("a_N (m/s^2)")
    ax[0, 0].set_title("normal acceleration: achieved (solid), commanded (dashed)")
    ax[0, 1].set_ylabel("a_T (m/s^2)")
    ax[0, 1].set_title("tangential acceleration: achieved, commanded")
    ax[1, 0].set_ylabel("bank (deg)")
    ax[1, 0].set_title("bank: flown (solid), commanded atan(a_N/g) (dashed)")
    ax[1, 1].set_ylabel("altitude (m)")
    ax[1, 1].set_title("altitude (held: 300 m)")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("t (s); step at 2 s")
    fig.suptitle(f"Autopilot step responses, JSBSim {name}, trimmed at 30 m/s, 300 m "
                 "(a_T, a_N of the ground track over 0.1 s)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return [_row(label, r, a_t, a_n) for label, a_t, a_n, r in flights]


ENERGY = AutopilotGains(energy_band_m=40.0)
"""paper_jsbsim_energy.yaml's trade."""


def energy_figure(name: str, out: Path) -> list[str]:
    """a_T steps of +-1.0 m/s^2 for 8 s, with and without the energy trade, on aircraft ``name``; the table rows."""
    aircraft = _aircraft(name)
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    rows = []
    for i, a_t in enumerate((1.0, -1.0)):
        for gains, style, what in ((ENERGY, "-", "trade"), (None, ":", "throttle only")):
            r = fly_step(aircraft, a_t, 0.0, duration_s=60.0, gains=gains, t_off=10.0)
            color = f"C{i}"
            ax[0].plot(r.t, r.a_t, style, color=color, label=f"a_T {a_t:+.1f}, {what}")
            ax[1].plot(r.t, r.speed, style, color=color, label=f"a_T {a_t:+.1f}, {what}")
            ax[2].plot(r.t, r.altitude, style, color=color, label=f"a_T {a_t:+.1f}, {what}")
            keep = (r.t >= r.t_step + 1.0) & (r.t <= r.t_step + 6.0) & np.isfinite(r.a_t)
            dh = r.altitude - r.altitude[0]
            borrowed = float(dh[np.argmax(np.abs(dh))])
            end = float(dh[np.searchsorted(r.t, 50.0)])
            rows.append(f"| {a_t:+.1f} | {what} | {float(np.mean(r.a_t[keep])):+.3f} | {borrowed:+.1f} | {end:+.1f} | "
                        f"{float(r.speed[np.searchsorted(r.t, 10.0)]):.1f} |")
        ax[0].plot(r.t, r.a_t_cmd, "--", color=f"C{i}", lw=0.8)
    ax[0].set_ylabel("a_T (m/s^2)")
    ax[0].set_title("tangential acceleration: achieved, commanded (dashed): +-1.0 from 2 to 10 s")
    ax[1].set_ylabel("ground speed (m/s)")
    ax[2].set_ylabel("altitude (m)")
    ax[2].set_title("altitude: the height traded (40 m band), paid back with the throttle's margin")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    ax[2].set_xlabel("t (s)")
    fig.suptitle(f"Trading height for speed, JSBSim {name}, trimmed at 30 m/s, 300 m")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return rows


STEPS_HEADER = ("step", "target (m/s^2)", "settling time (s)", "overshoot", "steady (last 5 s)",
                "max altitude change (m)", "bank at the end (deg)")
ENERGY_HEADER = ("a_T commanded 2-10 s (m/s^2)", "autopilot", "a_T achieved, mean 3-8 s", "height borrowed (m)",
                 "left at 50 s (m)", "speed at 10 s (m/s)")


def _print_table(title: str, path: Path, header: tuple[str, ...], rows: list[str]) -> None:
    """One figure's Markdown table on stdout, under its title and the figure's path."""
    print(f"\n{title} ({path.relative_to(ROOT) if path.is_relative_to(ROOT) else path})\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    print("\n".join(rows))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="autopilot_steps", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--aircraft", nargs="+", default=["J3Cub", "c172p"])
    ap.add_argument("--energy-aircraft", nargs="*", default=["J3Cub"])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = ap.parse_args(argv)
    for name in args.aircraft:
        path = args.out / f"autopilot_steps_{name}.png"
        _print_table(f"{name}", path, STEPS_HEADER, figure(name, path))
    for name in args.energy_aircraft:
        path = args.out / f"autopilot_energy_{name}.png"
        _print_table(f"{name}, energy trade", path, ENERGY_HEADER, energy_figure(name, path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
