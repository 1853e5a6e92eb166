"""``formation-slots``: a ground station's formation change in flight - send new slots to the leader of a flight.

    formation-slots --scenario S.yaml --mission "M2 echelon right" --at 30 --domain-id 7
    formation-slots --scenario S.yaml --slots F1=140,-45 F2=70,-45 --at 30

The slots are a mission of the scenario (``--mission``) or one ``NAME=RHO_M,THETA_DEG`` per follower (``--slots``);
they are checked against the scenario as the leader checks them (core ``slot_changes.validate_slots``: every
follower once, finite, rho_d in (0, 10 km], no two slots nor a slot and the leader closer than R_c). The request
is published on ``formation/slots`` of the team (``--namespace``) to apply from ``--at`` seconds of simulated time
(0: at once, i.e. two steps after the leader's current one) and the tool waits up to ``--timeout`` seconds for the
leader's relay. Exit 0 relayed (one line: from which step), 1 not relayed (the leader's /diagnostics count a
request it did not relay: its intent is off the air; or nothing within the timeout: no leader in this domain and
namespace), 2 bad input (one line).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import NoReturn

from ..core.errors import FormationError
from ..core.scenario import Scenario, load_scenario
from ..core.slot_changes import Slots, mission_slots, requested_step, validate_slots
from ..launch.args import NAMESPACE
from ..launch.domain import MAX_DOMAIN_ID, ros_env
from ..launch.paths import default_scenario

__all__ = ["main", "parse_slot", "request_of"]

PROG = "formation-slots"


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (no usage block), exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: {message} (see --help)\n")


def parse_slot(text: str) -> tuple[str, float, float]:
    """``F1=140,-45`` as (name, rho_d [m], theta_d [rad]); ValueError with one sentence otherwise."""
    name, eq, values = text.partition("=")
    parts = values.split(",")
    try:
        rho, theta_deg = (float(p) for p in parts) if eq and len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        rho = theta_deg = math.nan
    if not name or not (math.isfinite(rho) and math.isfinite(theta_deg)):
        msg = f"--slots {text!r}: must be NAME=RHO_M,THETA_DEG (F1=140,-45)"
        raise ValueError(msg)
    return name, rho, math.radians(theta_deg)


def request_of(sc: Scenario, mission: str | None, slots: list[str]) -> Slots:
    """The slots the arguments ask for, validated against the scenario (SlotRequestError / ValueError)."""
    if (mission is None) == (not slots):
        msg = "give either --mission NAME or --slots NAME=RHO_M,THETA_DEG ..."
        raise ValueError(msg)
    if mission is not None:
        asked = mission_slots(sc, mission)
        names = list(asked)
        rho, theta = [asked[n][0] for n in names], [asked[n][1] for n in names]
    else:
        parsed = [parse_slot(s) for s in slots]
        names, rho, theta = [p[0] for p in parsed], [p[1] for p in parsed], [p[2] for p in parsed]
    return validate_slots(sc, names, rho, theta)


def main(argv: list[str] | None = None) -> int:
    ap = _Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", type=Path, default=None, help="the flight's scenario (default: the paper's)")
    ap.add_argument("--mission", default=None, help="fly the slots of this mission of the scenario")
    ap.add_argument("--slots", nargs="+", default=[], metavar="NAME=RHO_M,THETA_DEG", help="one slot per follower")
    ap.add_argument("--at", type=float, default=0.0, metavar="T",
                    help="simulated time [s] the slots apply from (default 0: as soon as the leader can)")
    ap.add_argument("--domain-id", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID (default: the env's)")
    ap.add_argument("--namespace", default="", metavar="NS", help="the team's namespace (default: root)")
    ap.add_argument("--timeout", type=float, default=10.0, help="wait this long for the leader's relay [s] (10)")
    args = ap.parse_args(argv)
    if args.domain_id is not None and not 0 <= args.domain_id <= MAX_DOMAIN_ID:
        ap.error(f"--domain-id {args.domain_id}: must be in 0..{MAX_DOMAIN_ID}")
    if args.namespace and not NAMESPACE.fullmatch(args.namespace):
        ap.error(f"--namespace {args.namespace!r}: must be a ROS namespace such as /team2")
    if not (math.isfinite(args.at) and args.at >= 0.0):
        ap.error(f"--at {args.at}: must be a time >= 0 s")
    if not (math.isfinite(args.timeout) and args.timeout > 0.0):
        ap.error(f"--timeout {args.timeout}: must be > 0 s")
    try:
        sc = load_scenario(args.scenario or default_scenario())
        slots = request_of(sc, args.mission, args.slots)
        requested_step(sc, args.at)
    except (FormationError, ValueError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if args.domain_id is not None:
        os.environ.update(ros_env(args.domain_id))
    import rclpy  # only now: the argument errors above need no ROS

    from ..ros.ground_station_node import request_slots

    ns = args.namespace.rstrip("/")
    rclpy.init(args=["--ros-args", "-r", f"__ns:={ns}"] if ns else None)
    try:
        stamp, why = request_slots(sc.leader.name, slots, args.at, args.timeout)
    except KeyboardInterrupt:
        return 130
    finally:
        rclpy.try_shutdown()
    if stamp is None and why:
        print(f"{PROG}: {why} (--no-intent, a radio failure or the switch): the scenario's missions stay in force",
              file=sys.stderr)
        return 1
    if stamp is None:
        print(f"{PROG}: not relayed by the leader within {args.timeout:g} s (no leader in this domain and namespace, "
              "or its intent is off the air: --no-intent, a radio failure, the switch)", file=sys.stderr)
        return 1
    k = int(round(stamp / round(sc.controller.dt * 1e9)))
    print(f"{PROG}: relayed by {sc.leader.name}: the followers fly the new slots from t = {stamp * 1e-9:.1f} s "
          f"(step {k})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
