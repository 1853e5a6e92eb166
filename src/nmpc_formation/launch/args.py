"""The launcher's command line (scripts/run_formation.sh --help) and the checks made before any node starts."""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from pathlib import Path

from ..bag.sink import bag_path_problem
from ..core.follower import MODES
from ..core.results import unwritable
from ..core.scenario import MAX_COLLISION_RADIUS_M, MAX_DURATION_S
from .domain import MAX_DOMAIN_ID

__all__ = ["MAX_REALTIME_FACTOR", "MAX_RESTART_AFTER_S", "parse_args", "check_outputs"]

NAMESPACE = re.compile(r"/|(/[A-Za-z_][A-Za-z0-9_]*)+")
"""A ROS 2 absolute namespace (rcl's rules: tokens of alphanumerics and '_', none starting with a digit)."""
MAX_REALTIME_FACTOR = 1000.0
MAX_RESTART_AFTER_S = 3600.0
MAX_FOLLOWERS_PER_PROCESS = 64


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The launcher's options; exits 2 with a usage line naming a refused value (argparse)."""
    ap = argparse.ArgumentParser(prog="run_formation.sh", description="Fly a scenario with every node in its own "
                                 "ROS 2 process and print the per-mission table beside the paper's values.")
    ap.add_argument("--scenario", default=None, help="scenario YAML file (default: config/scenarios/paper.yaml "
                    "under the working directory, else the installed one)")
    ap.add_argument("--mode", default="auto", choices=MODES, help="information mode of every follower")
    ap.add_argument("--no-intent", action="store_true", help="no radio: no vehicle sends or uses intents")
    ap.add_argument("--comm-failure-at", type=float, default=None, metavar="T",
                    help="radio failure at T s (default: the scenario's communication.failure_at_s)")
    ap.add_argument("--realtime", action="store_true", help="wall-clock timers at dt instead of lockstep")
    ap.add_argument("--trigger", default="arrival", choices=("arrival", "timer"),
                    help="realtime: followers solve when their sensors arrive, or on a wall timer at dt")
    ap.add_argument("--domain-id", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID (default: a free one)")
    ap.add_argument("--record", default=None, metavar="PATH", help="record a bag here (the recorder node); its path "
                    "is printed at the end")
    ap.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"), help="with --record: the bag's storage")
    ap.add_argument("--compression", default="none", choices=("none", "zstd"),
                    help="with --record (mcap): zstd-compressed chunks (a paper run: 25.8 -> 4.0 MiB)")
    ap.add_argument("--overwrite", action="store_true",
                    help="with --record: replace an existing bag at PATH (only a bag or an empty folder is removed)")
    ap.add_argument("--viz", action="store_true",
                    help="start the viz node: markers, paths and /tf for RViz and Foxglove (docs/live_view.md)")
    ap.add_argument("--foxglove", action="store_true",
                    help="--viz and serve its scene on the Foxglove WebSocket protocol, ws://localhost:8765")
    ap.add_argument("--foxglove-port", type=int, default=None, metavar="N",
                    help="--foxglove on this port (0: any free one; default: config/ros/viz.yaml, 8765)")
    ap.add_argument("--json", default=None, metavar="PATH", help="write the metrics as JSON here")
    ap.add_argument("--collision-radius", type=float, default=None, metavar="M",
                    help="separation below which the run fails (default: the scenario's R_c)")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="fly only the first S seconds (a truncated copy of the scenario)")
    ap.add_argument("--log-dir", default=None, metavar="DIR", help="node logs and reports (default: a temp dir)")
    ap.add_argument("--realtime-factor", type=float, default=None, metavar="F",
                    help="realtime: simulated s per wall s (default: config/ros/simulator.yaml, 1)")
    ap.add_argument("--pace", type=float, default=None, metavar="F",
                    help="lockstep: at most F simulated s per wall s, every step still waiting for every command "
                         "(default: config/ros/simulator.yaml, 0 = as fast as the commands come)")
    ap.add_argument("--followers-per-process", type=int, default=1, metavar="N",
                    help="fly the followers N to a process (one DDS participant each; a team of more than about 28 "
                         "needs it under LOCALHOST discovery; default 1: a process each)")
    ap.add_argument("--keep-going", action="store_true",
                    help="a leader or follower node that dies does not end the run (its vehicle holds, then "
                         "flies straight)")
    ap.add_argument("--restart-after", type=float, default=None, metavar="S",
                    help="restart a dead leader or follower node S s (wall) after it died (implies --keep-going)")
    ap.add_argument("--slot-change", action="append", default=[], metavar="T:MISSION",
                    help="a ground station (formation-slots) asks the leader for the slots of the scenario's MISSION "
                         "from T s of simulated time (repeatable; relayed only while the radio is up)")
    ap.add_argument("--kill", action="append", default=[], metavar="VEHICLE@T",
                    help="fault injection: SIGKILL the node of VEHICLE once simulated time reaches T s "
                         "(repeatable; add --keep-going or --restart-after to fly on)")
    ap.add_argument("--namespace", default="", metavar="NS",
                    help="fly the team in this ROS namespace (/team2: its topics /team2/clock, /team2/F1/cmd_accel, "
                         "...), so that two teams can share a domain (default: the root namespace)")
    ap.add_argument("--config-dir", default=None, metavar="DIR",
                    help="the folder with ros/*.yaml params files and scenarios/ (default: $NMPC_FORMATION_CONFIG, "
                         "else the checkout's config/, else the installed share/nmpc_formation/config)")
    ap.add_argument("--wait-for", action="append", default=[], metavar="NODE",
                    help="step 0 only once this node (a full name such as /my_logger) says ready: true on "
                         "/diagnostics, e.g. an observer of yours with ros.ready_beacon (repeatable; the launcher's "
                         "own monitor is always waited for)")
    args = ap.parse_args(argv)
    for name in args.wait_for:
        if not NAMESPACE.fullmatch(name) or name == "/":
            ap.error(f"--wait-for {name!r}: must be a node's full name such as /my_logger or /team2/logger ('/' "
                     "then names of letters, digits and '_', not starting with a digit, joined by '/')")
    if args.namespace and not NAMESPACE.fullmatch(args.namespace):
        ap.error(f"--namespace {args.namespace!r}: must be a ROS namespace such as /team2 ('/' then names of letters, "
                 "digits and '_', not starting with a digit, joined by '/')")
    args.namespace = args.namespace.rstrip("/") if args.namespace != "/" else ""
    if args.foxglove_port is not None and not (args.foxglove and 0 <= args.foxglove_port <= 65535):
        ap.error(f"--foxglove-port {args.foxglove_port}: must be a port in 0..65535, with --foxglove")
    args.viz = args.viz or args.foxglove
    if args.domain_id is not None and not 0 <= args.domain_id <= MAX_DOMAIN_ID:
        ap.error(f"--domain-id {args.domain_id}: must be in 0..{MAX_DOMAIN_ID}")
    if args.duration is not None and not 0 < args.duration <= MAX_DURATION_S:
        ap.error(f"--duration {args.duration}: must be in (0, {MAX_DURATION_S:g}] s")
    if args.comm_failure_at is not None and not (0 <= args.comm_failure_at <= MAX_DURATION_S
                                                 or args.comm_failure_at == math.inf):
        ap.error(f"--comm-failure-at {args.comm_failure_at}: must be a time in [0, {MAX_DURATION_S:g}] s or inf")
    if args.realtime_factor is not None and not (args.realtime and 0 < args.realtime_factor <= MAX_REALTIME_FACTOR):
        ap.error(f"--realtime-factor {args.realtime_factor}: must be > 0 and <= {MAX_REALTIME_FACTOR:g}, "
                 "with --realtime")
    if args.pace is not None and not (not args.realtime and 0 < args.pace <= MAX_REALTIME_FACTOR):
        ap.error(f"--pace {args.pace}: must be > 0 and <= {MAX_REALTIME_FACTOR:g}, in lockstep (not with --realtime: "
                 "there --realtime-factor sets the pace)")
    if not 1 <= args.followers_per_process <= MAX_FOLLOWERS_PER_PROCESS:
        ap.error(f"--followers-per-process {args.followers_per_process}: must be in 1..{MAX_FOLLOWERS_PER_PROCESS}")
    if args.followers_per_process > 1 and (args.kill or args.keep_going or args.restart_after is not None):
        ap.error(f"--followers-per-process {args.followers_per_process}: not with --kill, --keep-going or "
                 "--restart-after (a process then flies several vehicles: killing or restarting one is not possible)")
    if args.restart_after is not None and not 0 <= args.restart_after <= MAX_RESTART_AFTER_S:
        ap.error(f"--restart-after {args.restart_after}: must be a wall time in [0, {MAX_RESTART_AFTER_S:g}] s")
    given = [f for f, on in (("--storage", args.storage != "mcap"), ("--compression", args.compression != "none"),
                             ("--overwrite", args.overwrite)) if on]
    if given and not args.record:
        ap.error(f"{given[0]}: only with --record PATH")
    if args.compression != "none" and args.storage != "mcap":
        ap.error(f"--compression {args.compression}: only with --storage mcap (sqlite3 has no chunks to compress)")
    if args.collision_radius is not None and not 0 <= args.collision_radius <= MAX_COLLISION_RADIUS_M:
        ap.error(f"--collision-radius {args.collision_radius}: must be a distance in [0, {MAX_COLLISION_RADIUS_M:g}] m")
    return args


def check_outputs(args: argparse.Namespace) -> str | None:
    """Why --log-dir, --json or --record cannot be written (checked before the flight, not after it), or None."""
    if args.record:
        why = bag_path_problem(Path(args.record), args.overwrite) or _cannot_make_in(Path(args.record))
        if why is not None:
            return f"--record {args.record}: {why}"
    if args.log_dir:
        d = Path(args.log_dir)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return f"--log-dir {d}: cannot be created ({exc.strerror or exc}): must be a writable folder"
        if not os.access(d, os.W_OK | os.X_OK):
            return f"--log-dir {d}: is not writable: must be a writable folder"
    if args.json:
        why = unwritable(Path(args.json))
        if why is not None:
            return f"--json {args.json}: {why}: must be a writable file path"
    return None


def _cannot_make_in(path: Path) -> str | None:
    """Why the recorder could not make ``path`` (a folder) even where os.access says yes (root, /proc, a read-only
    mount): a folder made and removed in its nearest existing parent, or None (an existing path: None)."""
    if path.exists() or path.is_symlink():
        return None
    parent = next((p for p in path.absolute().parents if p.exists()), Path("/"))
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".run_formation_probe_", dir=parent))
    except OSError as exc:
        return f"cannot be created in {parent} ({exc.strerror or exc}): must be a path whose folder is writable"
    return None
