"""Process launcher of scripts/run_formation.sh: every node in its own process, the run to its end, the table.

It starts simulator, sensor emulator, leader and one follower per scenario follower (plus the
recorder with --record), watches them, prints the per-mission table (core ``format_table``) from the
simulator's final report, writes the JSON of ``formation-sim`` (plus a "ros" section) and stops every
process it started, also on Ctrl-C / SIGTERM.

A node that dies ends the run, unless it guides a vehicle and --keep-going / --restart-after say
otherwise (``supervisor``); --kill VEHICLE@T injects that fault. Spells without fresh commands and the
time back in the slot are printed after the table (core ``outages``).

Exit status: 0 ok; 1 a node died or the run did not finish; 2 bad arguments; 3 collision (two vehicles
closer than the collision radius R_c, the scenario's controller.collision_radius_m unless
--collision-radius); 130 / 143 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from ..core.errors import FormationError, MeasurementError
from ..core.follower import MODES
from ..core.metrics import format_table, outages
from ..core.scenario import MAX_COLLISION_RADIUS_M, MAX_DURATION_S, Scenario, load_scenario, read_yaml
from ..core.simulator import Series
from ..core.step_clock import StepClock
from .supervisor import Supervisor, parse_kill

__all__ = ["main", "reserve_domain", "truncate_scenario", "node_commands", "NodeProcess", "stop_all", "ros_env"]

ROOT = Path(__file__).resolve().parents[3]
EXIT_OK, EXIT_NODE, EXIT_USAGE, EXIT_COLLISION = 0, 1, 2, 3
SLOT_TOL_M = 5.0
"""A follower back from an outage is "in its slot" once within this distance [m] of it."""
MAX_DOMAIN_ID = 232
"""The largest ROS_DOMAIN_ID (DDS port arithmetic; ids 0..101 and 215..232 are safe on Linux)."""
MAX_REALTIME_FACTOR = 1000.0
MAX_RESTART_AFTER_S = 3600.0
_DOMAIN_PORT_BASE = 27000
"""Domain reservation: a TCP port 27000 + id bound on localhost while a run uses that ROS_DOMAIN_ID
(the same ports the bag tests bind, so the two never share a domain)."""


NODE_REPORTS = {"leader": "leader.json", "sensor_emulator": "sensor_emulator.json"}
"""The final counts each of these nodes writes into the run's folder at exit (what they refused, per input and
reason): the report reads them after every node has stopped, not the last /diagnostics the monitor happened to get."""


def reserve_domain(preferred: int | None = None) -> tuple[int, socket.socket]:
    """A ROS_DOMAIN_ID in 1..100 no other run on this machine holds, and the socket that holds it.

    Like ros-jazzy-domain-coordinator: the id is taken by binding a localhost port; keep the socket
    open as long as the id is in use. Starts from ``preferred`` (default: from the pid).
    """
    start = (os.getpid() % 100) if preferred is None else (preferred - 1) % 100
    for i in range(100):
        dom = (start + i) % 100 + 1
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.bind(("127.0.0.1", _DOMAIN_PORT_BASE + dom))
        except OSError:
            s.close()
            continue
        return dom, s
    msg = "no free ROS_DOMAIN_ID in 1..100 (all reserved by other runs)"
    raise RuntimeError(msg)


def truncate_scenario(src: str, duration: float, dst: Path) -> str:
    """Write the first ``duration`` seconds of a scenario file to ``dst`` (missions cut there); returns dst."""
    data = read_yaml(src)
    data["duration_s"] = float(duration)
    missions = [m for m in data.get("missions", []) if float(m.get("start_s", 0.0)) < duration]
    if missions:
        missions[-1]["end_s"] = float(duration)
    data["missions"] = missions
    kept = {str(m.get("name")) for m in missions}
    if isinstance(data.get("reference"), dict):  # the published values of the missions that are left
        data["reference"] = {mode: {k: v for k, v in per.items() if str(k) in kept}
                             for mode, per in data["reference"].items() if isinstance(per, dict)}
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return str(dst)


def ros_env(domain: int) -> dict[str, str]:
    """Environment of every node: the domain, localhost-only discovery, unbuffered output."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
    return env


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL (Linux prctl)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


@dataclass
class NodeProcess:
    name: str
    argv: list[str]
    log_path: Path
    proc: subprocess.Popen[bytes] | None = None
    started: float = 0.0
    log: IO[bytes] | None = field(default=None, repr=False)

    def start(self, env: dict[str, str]) -> None:
        self.log = self.log_path.open("wb")
        self.started = time.monotonic()
        self.proc = subprocess.Popen(self.argv, stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     env=env, cwd=str(ROOT), start_new_session=True, preexec_fn=_die_with_parent)
        if _reaper is not None:
            _reaper.watch(self.proc.pid)

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def signal(self, sig: int) -> None:
        """``sig`` to the process group; SIGINT and SIGTERM are followed by SIGCONT: they stay pending on a
        stopped process (SIGSTOP), which then never ends (SIGKILL needs no SIGCONT)."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
                if sig in (signal.SIGINT, signal.SIGTERM):
                    os.killpg(self.proc.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass

    def tail(self, n: int = 8) -> str:
        try:
            lines = self.log_path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    " + x for x in lines[-n:])


class _Reaper:
    """``python -m nmpc_formation.ros.reaper`` in its own session: told every group the launcher starts, it stops
    them if the launcher dies without saying ``done`` (even by SIGKILL, even a stopped node)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "nmpc_formation.ros.reaper"], stdin=subprocess.PIPE,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=str(ROOT),
                                     start_new_session=True)

    def _say(self, line: str) -> None:
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.write(f"{line}\n".encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            pass

    def watch(self, pgid: int) -> None:
        self._say(str(pgid))

    def done(self) -> None:
        """Every group was stopped by the launcher itself: the reaper ends without touching any."""
        self._say("done")
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(5.0)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()


_reaper: _Reaper | None = None
"""The running launcher's reaper (None in tools and tests that use NodeProcess directly)."""


def stop_all(procs: list[NodeProcess], timeout: float = 5.0) -> None:
    """SIGINT every process group, then SIGTERM, then SIGKILL, waiting for each (each SIGINT and SIGTERM
    followed by SIGCONT, for a stopped process); none is left behind."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs if p.returncode is None]
        if not alive:
            break
        for p in alive:
            p.signal(sig)
        end = time.monotonic() + wait
        for p in alive:
            assert p.proc is not None
            try:
                p.proc.wait(max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for p in procs:  # the process group may hold children (run_node.sh -> python)
        if p.proc is not None:
            try:
                os.killpg(p.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if p.log is not None:
            p.log.close()


def _python_node(module: str, params_file: str, overrides: dict[str, Any], extra: list[str] | None = None) -> list[str]:
    argv = [sys.executable, "-m", f"nmpc_formation.ros.{module}", "--ros-args",
            "--params-file", str(ROOT / "config" / "ros" / params_file)]
    argv += list(extra or [])
    for k, v in overrides.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif isinstance(v, float):
            v = (".inf" if v > 0 else "-.inf") if math.isinf(v) else repr(v)
        argv += ["-p", f"{k}:={v}"]
    return argv


def node_commands(sc_path: str, sc: Scenario, mode: str, realtime: bool, no_intent: bool,
                  comm_failure_at: float | None, run_dir: Path,
                  also_wait_for: tuple[str, ...] = (), trigger: str = "arrival") -> list[tuple[str, list[str]]]:
    """(name, argv) of every node of a run, simulator last (it waits for the others and ``also_wait_for``)."""
    timing = "realtime" if realtime else "lockstep"
    common: dict[str, Any] = {"scenario": sc_path, "timing": timing}
    fail: dict[str, Any] = {} if comm_failure_at is None else {"comm_failure_at_s": comm_failure_at}
    out = [("sensor_emulator", _python_node("sensor_emulator_node", "sensor_emulator.yaml",
                                            {**common, "report_path": str(run_dir / NODE_REPORTS["sensor_emulator"])})),
           ("leader", _python_node("leader_node", "leader.yaml",
                                   {**common, "intent_enabled": not no_intent, **fail,
                                    "report_path": str(run_dir / NODE_REPORTS["leader"])}))]
    for f in sc.followers:
        out.append((f"follower {f.name}", _python_node(
            "follower_node", "follower.yaml",
            {**common, "name": f.name, "mode": mode, "communication": not no_intent, **fail,
             **({} if trigger == "arrival" else {"trigger": trigger}),  # arrival: follower.yaml's default
             "report_path": str(run_dir / f"follower_{f.name}.json")},
            ["-r", f"__ns:=/{f.name}"])))
    sim: dict[str, Any] = {**common, "report_path": str(run_dir / "simulator.npz")}
    if also_wait_for:
        from .simulator_node import default_wait_set

        names = default_wait_set(tuple(f.name for f in sc.followers)) + tuple(also_wait_for)
        sim["wait_for"] = "[" + ",".join(f"'{n}'" for n in names) + "]"
    out.append(("simulator", _python_node("simulator_node", "simulator.yaml", sim)))
    return out


class _Monitor:
    """A small rclpy node of the launcher: progress from /clock, readiness and switches from /diagnostics."""

    def __init__(self, dt: float) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock

        from ..interfaces import topics
        from . import convert, qos
        from .common import is_ready_status, sequence_number

        self._rclpy = rclpy
        self._convert, self._seq = convert, sequence_number
        self._is_ready = is_ready_status
        from rclpy.signals import SignalHandlerOptions

        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)  # our handler stops the run
        self.node = rclpy.create_node("run_formation")
        self.clock = StepClock("/clock")
        self.dt = dt
        self.t = -1.0
        self.ready: dict[str, float] = {}
        self.modes: dict[str, str] = {}
        self.events: list[str] = []
        self.refusals: dict[str, dict[str, str]] = {}
        """Per node status name, its latest refusal counters (keys rejected_* / refused_*) other than 0."""
        self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.DIAGNOSTICS)

    def _on_clock(self, msg: Any, info: Any) -> None:
        """Progress and --kill times from the /clock steps the core StepClock believes, as every node does
        (a forged stamp printed "t = 149.9 s / 40 s" and would have fired a kill early)."""
        try:
            k = self._convert.step_of(msg.clock, self.dt, "/clock")
            self.clock.offer(k, self._seq(info))
        except MeasurementError:
            return
        self.t = k * self.dt

    def _on_diag(self, msg: Any) -> None:
        for st in msg.status:
            if st.name not in self.ready and self._is_ready(st):
                self.ready[st.name] = time.monotonic()
            vals = {kv.key: kv.value for kv in st.values}
            counts = {k: v for k, v in vals.items() if k.startswith(("rejected", "refused")) and v not in ("0", "")}
            if counts:
                self.refusals[st.name] = counts
            mode = vals.get("active_mode")
            if mode:
                prev = self.modes.get(st.name)
                if prev is not None and prev != mode:
                    self.events.append(f"t = {_float_text(vals.get('t_s', ''))} s: {st.name} {prev} -> {mode}"
                                       f" (link {vals.get('link', '?')})")
                self.modes[st.name] = mode

    def spin(self, timeout: float) -> None:
        self._rclpy.spin_once(self.node, timeout_sec=timeout)

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.try_shutdown()


def _float_text(text: str) -> str:
    """A /diagnostics value shown as a time with one decimal; '?' when it is not a number (anyone can publish
    on /diagnostics: a forged status must not end the launcher with a ValueError)."""
    try:
        t = float(text)
    except ValueError:
        return "?"
    return f"{t:.1f}" if 0.0 <= t <= MAX_DURATION_S else "?"


def _series_from_reports(sc: Scenario, run_dir: Path, mode: str) -> tuple[Series, dict[str, Any]]:
    """The core Series of the run (truth and applied commands from the simulator, solver stats from
    each follower's report) and the followers' summaries."""
    rep = np.load(run_dir / "simulator.npz")
    states, commands = rep["states"], rep["commands"]
    steps, nf = commands.shape[0], len(sc.followers)
    iters = np.zeros((steps, nf), dtype=np.int64)
    solve = np.zeros((steps, nf))
    summaries: dict[str, Any] = {}
    for i, f in enumerate(sc.followers):
        path = run_dir / f"follower_{f.name}.json"
        if not path.exists():
            summaries[f.name] = {"missing": True}
            continue
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            it = np.array(doc.pop("iterations"), dtype=np.int64)
            st = np.array([np.nan if x is None else x for x in doc.pop("solve_time_s")], dtype=np.float64)
            iters[: min(steps, it.size), i] = np.where(it >= 0, it, 0)[:steps]
            solve[: min(steps, st.size), i] = np.nan_to_num(st, nan=0.0)[:steps]
        except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
            summaries[f.name] = {"unreadable": f"{type(exc).__name__}: {exc}"}
            continue
        summaries[f.name] = doc
    series = Series(names=sc.names, dt=sc.controller.dt, t=sc.controller.dt * np.arange(steps + 1), states=states,
                    commands=commands, iterations=iters, solve_time=solve, cost=np.zeros((steps, nf)),
                    estimate=np.zeros((steps, nf, nf, 2)), intent_used=np.zeros((steps, nf), dtype=bool),
                    meta={"mode": mode, "scenario": sc.name, "wall_time_s": float(rep["wall_time_s"])})
    series.meta["command_source"] = rep["command_source"]
    return series, summaries


def _paper_mode(sc: Scenario, mode: str, intents: bool) -> str:
    """Which of the scenario's reference columns to print beside ``mode`` (auto flies NMPCF with intents)."""
    if mode == "auto":
        return "nmpcf" if intents else "nmpcf-m"
    return mode


def _parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="run_formation.sh", description="Fly a scenario with every node in its own "
                                 "ROS 2 process and print the per-mission table beside the paper's values.")
    ap.add_argument("--scenario", default="config/scenarios/paper.yaml", help="scenario YAML file")
    ap.add_argument("--mode", default="auto", choices=MODES, help="information mode of every follower")
    ap.add_argument("--no-intent", action="store_true", help="no radio: no vehicle sends or uses intents")
    ap.add_argument("--comm-failure-at", type=float, default=None, metavar="T",
                    help="radio failure at T s (default: the scenario's communication.failure_at_s)")
    ap.add_argument("--realtime", action="store_true", help="wall-clock timers at dt instead of lockstep")
    ap.add_argument("--trigger", default="arrival", choices=("arrival", "timer"),
                    help="realtime: followers solve when their sensors arrive, or on a wall timer at dt")
    ap.add_argument("--domain-id", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID (default: a free one)")
    ap.add_argument("--record", default=None, metavar="PATH", help="record a bag here (scripts/run_node.sh recorder)")
    ap.add_argument("--json", default=None, metavar="PATH", help="write the metrics as JSON here")
    ap.add_argument("--collision-radius", type=float, default=None, metavar="M",
                    help="separation below which the run fails (default: the scenario's R_c)")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="fly only the first S seconds (a truncated copy of the scenario)")
    ap.add_argument("--log-dir", default=None, metavar="DIR", help="node logs and reports (default: a temp dir)")
    ap.add_argument("--realtime-factor", type=float, default=None, metavar="F",
                    help="realtime: simulated s per wall s (default: config/ros/simulator.yaml, 1)")
    ap.add_argument("--keep-going", action="store_true",
                    help="a leader or follower node that dies does not end the run (its vehicle holds, then "
                         "flies straight)")
    ap.add_argument("--restart-after", type=float, default=None, metavar="S",
                    help="restart a dead leader or follower node S s (wall) after it died (implies --keep-going)")
    ap.add_argument("--kill", action="append", default=[], metavar="VEHICLE@T",
                    help="fault injection: SIGKILL the node of VEHICLE once simulated time reaches T s "
                         "(repeatable; add --keep-going or --restart-after to fly on)")
    args = ap.parse_args(argv)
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
    if args.restart_after is not None and not 0 <= args.restart_after <= MAX_RESTART_AFTER_S:
        ap.error(f"--restart-after {args.restart_after}: must be a wall time in [0, {MAX_RESTART_AFTER_S:g}] s")
    if args.collision_radius is not None and not 0 <= args.collision_radius <= MAX_COLLISION_RADIUS_M:
        ap.error(f"--collision-radius {args.collision_radius}: must be a distance in [0, {MAX_COLLISION_RADIUS_M:g}] m")
    return args


def _env_domain() -> int | None:
    """ROS_DOMAIN_ID from the environment (None: unset or empty); ValueError with one line if invalid."""
    raw = os.environ.get("ROS_DOMAIN_ID", "")
    if not raw.strip():
        return None
    try:
        dom = int(raw)
    except ValueError:
        dom = -1
    if not 0 <= dom <= MAX_DOMAIN_ID:
        msg = (f"environment ROS_DOMAIN_ID = {raw!r}: must be an integer in 0..{MAX_DOMAIN_ID} "
               "(or unset: the launcher reserves a free one)")
        raise ValueError(msg)
    return dom


def _check_outputs(args: argparse.Namespace) -> str | None:
    """Why --log-dir or --json cannot be written (checked before the flight, not after it), or None."""
    from ..cli.sim import unwritable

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


def main(argv: list[str] | None = None) -> int:  # noqa: C901 - one linear launcher
    args = _parse(argv)
    t0 = time.monotonic()
    try:
        env_domain = _env_domain()
    except ValueError as exc:
        print(f"run_formation: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        sc = load_scenario(args.scenario)
    except FormationError as exc:
        print(f"run_formation: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.duration is not None and args.duration < sc.duration:
        steps = args.duration / sc.controller.dt
        if round(steps) < 1 or abs(steps - round(steps)) > 1e-6:
            print(f"run_formation: --duration {args.duration:g}: must be a whole number >= 1 of sampling times "
                  f"(controller.dt_s = {sc.controller.dt:g} s)", file=sys.stderr)
            return EXIT_USAGE
    why = _check_outputs(args)
    if why is not None:
        print(f"run_formation: {why}", file=sys.stderr)
        return EXIT_USAGE
    try:
        kills = [parse_kill(k, sc.names) for k in args.kill]
    except ValueError as exc:
        print(f"run_formation: {exc}", file=sys.stderr)
        return EXIT_USAGE
    run_dir = Path(args.log_dir) if args.log_dir else Path(tempfile.mkdtemp(prefix="run_formation_"))
    run_dir.mkdir(parents=True, exist_ok=True)
    sc_path = str(Path(args.scenario).resolve())
    if args.duration is not None and args.duration < sc.duration:
        try:
            sc_path = truncate_scenario(sc_path, args.duration, run_dir / "scenario.yaml")
            sc = load_scenario(sc_path)
        except FormationError as exc:
            print(f"run_formation: --duration {args.duration:g}: {exc}", file=sys.stderr)
            return EXIT_USAGE
    lock = None
    if args.domain_id is not None:
        domain = args.domain_id
    elif env_domain is not None:
        domain = env_domain
    else:
        domain, lock = reserve_domain()
    os.environ.update({"ROS_DOMAIN_ID": str(domain)})
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env = ros_env(domain)
    r_c = sc.controller.collision_radius if args.collision_radius is None else args.collision_radius
    fail = args.comm_failure_at if args.comm_failure_at is not None else sc.comm_failure_at
    timing = "realtime" if args.realtime else "lockstep"
    print(f"run_formation: scenario {sc.name} ({len(sc.names)} vehicles, {sc.duration:g} s), mode {args.mode}, "
          f"{timing}, intents {'off' if args.no_intent else 'on'}"
          f"{'' if fail is None else f', radio failure at {fail:g} s'}, ROS_DOMAIN_ID={domain}", flush=True)
    for stale in ("simulator.npz", *NODE_REPORTS.values(), *(f"follower_{f.name}.json" for f in sc.followers)):
        (run_dir / stale).unlink(missing_ok=True)

    stop = {"sig": 0}

    def _on_signal(signum: int, _frame: Any) -> None:
        stop["sig"] = signum

    old = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    global _reaper
    _reaper = _Reaper()
    procs: list[NodeProcess] = []
    recorder: NodeProcess | None = None
    monitor: _Monitor | None = None
    supervisor: Supervisor | None = None
    code = EXIT_OK
    try:
        if args.record:
            recorder = NodeProcess("recorder", [str(ROOT / "scripts" / "run_node.sh"), "recorder", "--ros-args", "-p",
                                                f"path:={Path(args.record).resolve()}", "-p",
                                                "announce_ready:=true"], run_dir / "recorder.log")
            recorder.start(env)
        for name, cmd in node_commands(sc_path, sc, args.mode, args.realtime, args.no_intent,
                                       args.comm_failure_at, run_dir, ("/recorder",) if recorder else (),
                                       args.trigger):
            if name == "simulator" and args.realtime_factor is not None:
                cmd = [*cmd, "-p", f"realtime_factor:={args.realtime_factor!r}"]
            p = NodeProcess(name, cmd, run_dir / f"{name.replace(' ', '_')}.log")
            p.start(env)
            procs.append(p)
        supervisor = Supervisor(sc, procs, args.keep_going, args.restart_after, kills,
                                ROOT / "scripts" / "run_node.sh")
        monitor = _Monitor(sc.controller.dt)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _on_signal)
        sim = procs[-1]
        announced = False
        next_progress = 0.25
        while True:
            monitor.spin(0.1)
            for e in monitor.events:
                print(f"  {e}", flush=True)
            monitor.events.clear()
            if stop["sig"]:
                print(f"run_formation: interrupted (signal {stop['sig']}), stopping every node", file=sys.stderr)
                code = 128 + stop["sig"]
                break
            if not announced and (len(monitor.ready) >= len(procs) - 1 + (recorder is not None) or monitor.t >= 0):
                announced = True  # (the simulator steps only when every node is ready)
                started = {p.name: p.started for p in procs + ([recorder] if recorder else [])}
                seen = [monitor.ready[n] - started[_proc_name(n)] for n in monitor.ready if _proc_name(n) in started]
                worst = f", slowest {max(seen):.2f} s after its start" if len(seen) == len(started) else ""
                print(f"  every node ready ({len(started)} processes{worst})", flush=True)
            if monitor.t >= next_progress * sc.duration:
                print(f"  t = {monitor.t:.1f} s / {sc.duration:g} s  ({time.monotonic() - t0:.1f} s wall)", flush=True)
                next_progress += 0.25
            dead = supervisor.tick(monitor.t, env) + ([recorder] if recorder and recorder.returncode is not None else [])
            if dead:
                for p in dead:
                    print(f"run_formation: node '{p.name}' died (exit {p.returncode}); its log {p.log_path}:\n"
                          f"{p.tail()}", file=sys.stderr)
                code = EXIT_NODE
                break
            down = supervisor.down()
            if all(supervisor.node_of(v) in down for v in sc.names):
                print(f"run_formation: every vehicle's node is dead ({', '.join(sorted(down))}) and none is "
                      f"restarting: nothing is left to fly, ending the run at t = {max(monitor.t, 0.0):.1f} s "
                      f"(the simulator would fly them straight, one step per command_timeout_s)", file=sys.stderr)
                code = EXIT_NODE
                break
            if sim.returncode is not None:
                if sim.returncode != 0:
                    print(f"run_formation: simulator exited with {sim.returncode}; its log {sim.log_path}:\n"
                          f"{sim.tail()}", file=sys.stderr)
                    code = EXIT_NODE
                break
        if code == EXIT_OK:  # followers write their report when they solved the last step
            end = time.monotonic() + 5.0
            down = supervisor.down()
            want = [run_dir / f"follower_{f.name}.json" for f in sc.followers if f"follower {f.name}" not in down]
            while time.monotonic() < end and not all(w.exists() for w in want):
                monitor.spin(0.05)
    finally:
        if monitor is not None:
            monitor.close()
        if recorder is not None:
            recorder.signal(signal.SIGINT)
        stop_all(procs + (supervisor.retired if supervisor else []))
        if recorder is not None:
            try:
                assert recorder.proc is not None
                recorder.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                pass
            stop_all([recorder])
        _reaper.done()
        _reaper = None
        for s, h in old.items():
            signal.signal(s, h)
        if lock is not None:
            lock.close()
    if code != EXIT_OK:
        return code
    assert supervisor is not None
    return _report(sc, args, run_dir, r_c, fail, timing, time.monotonic() - t0, supervisor.events,
                   dict(monitor.refusals) if monitor is not None else {})


def _proc_name(diag_name: str) -> str:
    """Launcher name of the process behind a node's diagnostic status name."""
    parts = diag_name.strip("/").split("/")
    if len(parts) == 2 and parts[1] == "follower":
        return f"follower {parts[0]}"
    return parts[0]


def _report(sc: Scenario, args: argparse.Namespace, run_dir: Path, r_c: float, fail: float | None,
            timing: str, wall_s: float, node_events: list[dict[str, Any]],
            node_refusals: dict[str, dict[str, str]] | None = None) -> int:
    from ..cli.sim import results_json

    series, summaries = _series_from_reports(sc, run_dir, args.mode)
    doc = results_json(sc, series, args.mode)
    team_min = min(m["team_min_distance_m"] for m in doc["missions"])
    src = series.meta.pop("command_source")
    spells = outages(sc, series.states, src, SLOT_TOL_M)
    doc["ros"] = {"timing": timing, "intents": not args.no_intent, "comm_failure_at_s": fail,
                  "collision_radius_m": r_c, "team_min_distance_m": team_min, "collision": bool(team_min < r_c),
                  "held_commands": int((src == 1).sum()), "straight_commands": int((src == 2).sum()),
                  "run_wall_time_s": wall_s, "followers": summaries, "node_events": node_events,
                  "outages": spells}
    refusals = _refusals(run_dir, summaries, node_refusals or {})
    doc["ros"]["refusals"] = refusals
    ref = _paper_mode(sc, args.mode, not args.no_intent and fail is None)
    table = format_table(sc, doc["missions"], ref).splitlines()
    if ref != args.mode:
        table[0] = table[0].replace(f"mode {ref}", f"mode {args.mode} (paper column: {ref})", 1)
    print("\n".join(table))
    broken = []
    for f, s in summaries.items():
        if s.get("missing"):
            print(f"  {f}: no report", flush=True)
            continue
        lacks = _report_lacks(s)
        if lacks:
            broken.append(f"follower {f} {lacks} (its log: {run_dir / f'follower_{f}.log'})")
            continue
        line = (f"  {f}: {s['steps_solved']} steps, solve p50 {s['solve_time_p50_ms']:.2f} ms p99 "
                f"{s['solve_time_p99_ms']:.2f} ms, rejected inputs {s['rejected_inputs']}")
        if timing == "realtime":
            line += (f", latency p50 {_ms(s.get('latency_p50_ms'))} ms p99 {_ms(s.get('latency_p99_ms'))} ms, "
                     f"missed deadlines {s.get('missed_deadlines')}")
        print(line)
        # the follower's own record of its mode switches: complete, unlike the live /diagnostics lines
        # above, which the launcher's monitor can miss when its queue overflows on a busy machine
        for e in s.get("switches", []):
            if "mode_to" in e:
                print(f"    t = {e['t_s']:.1f} s (step {e['step']}): {f} {e['mode_from']} -> {e['mode_to']}")
    for line in _refusal_lines(refusals):
        print(line)
    for e in node_events:
        extra = f" (exit {e['exit']})" if "exit" in e else ""
        print(f"  t = {e['t_s']:.1f} s: node '{e['node']}' {e['event']}{extra}")
    for o in spells:
        back = "never" if o["end_s"] is None else f"at t = {o['end_s']:.1f} s"
        line = (f"  {o['vehicle']}: no fresh command from t = {o['start_s']:.1f} s, back {back} "
                f"(held {o['held_s']:.1f} s, straight {o['straight_s']:.1f} s)")
        if "back_in_slot_s" in o:
            slot = o["back_in_slot_s"]
            line += (f", not back within {SLOT_TOL_M:g} m of its slot" if slot is None else
                     f", within {SLOT_TOL_M:g} m of its slot at t = {slot:.1f} s")
        print(line)
    verdict = "COLLISION" if team_min < r_c else "no collision"
    print(f"minimum separation {team_min:.2f} m, collision radius R_c = {r_c:g} m: {verdict}; "
          f"wall time {wall_s:.1f} s (simulator {series.meta['wall_time_s']:.1f} s)", flush=True)
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    for b in broken:
        print(f"run_formation: {b}", file=sys.stderr, flush=True)
    if broken:
        return EXIT_NODE
    return EXIT_COLLISION if team_min < r_c or not math.isfinite(team_min) else EXIT_OK


def _refusals(run_dir: Path, summaries: dict[str, Any], live: dict[str, dict[str, str]]) -> dict[str, Any]:
    """Every refusal of every node: the simulator's commands per vehicle and reason (its report), each
    follower's inputs, polar rows and nav states per reason (its report), the leader's and the sensor
    emulator's inputs per reason (the counts they write at exit, ``NODE_REPORTS``); only for a node that left
    no such file (killed) the counters of its last /diagnostics (``live``)."""
    live = dict(live)
    out: dict[str, Any] = {}
    try:
        rep = np.load(run_dir / "simulator.npz")
        if "refused_commands" in rep.files:
            cmds = json.loads(str(rep["refused_commands"]))
            if cmds:
                out["simulator"] = {"commands": cmds}
        elif int(rep["rejected"]):
            out["simulator"] = {"commands": {"?": {"rejected": int(rep["rejected"])}}}
    except (OSError, ValueError, KeyError):
        pass
    for f, s in summaries.items():
        mine = {k: s[k] for k in ("rejected_by_input", "refused_rows_by_reason", "refused_nav_by_reason")
                if isinstance(s.get(k), dict) and s[k]}
        if mine:
            out[f] = mine
    for node, file in NODE_REPORTS.items():
        try:
            doc = json.loads((run_dir / file).read_text(encoding="utf-8"))
            per = doc["refused_by_input"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if isinstance(per, dict):
            if per:
                out[node] = {"refused_by_input": per}
            live.pop(f"/{node}", None)  # its own final counts say it all
    for name, counts in sorted(live.items()):
        if name.endswith("/follower") or name.strip("/") == "simulator":
            continue  # their reports above are complete; /diagnostics is the latest status only
        out[name.strip("/")] = {"diagnostics": counts}
    return out


def _refusal_lines(refusals: dict[str, Any]) -> list[str]:
    """The refusals, one line per node and kind: '  refused by simulator: commands of F1: future_step 40, ...'."""
    def counts(d: dict[str, Any]) -> str:
        return ", ".join(f"{k} {v}" for k, v in sorted(d.items()))

    lines = []
    for vehicle, per in sorted(refusals.get("simulator", {}).get("commands", {}).items()):
        lines.append(f"  refused by simulator: commands of {vehicle}: {counts(per)}")
    for name, kinds in sorted(refusals.items()):
        if name == "simulator":
            continue
        for kind, per in kinds.items():
            if kind == "refused_by_input":  # per input and reason: one line per input
                for what, why in sorted(per.items()):
                    lines.append(f"  refused by {name}: {what}: {counts(why)}")
                continue
            what = {"rejected_by_input": "inputs", "refused_rows_by_reason": "polar rows",
                    "refused_nav_by_reason": "nav states", "diagnostics": "counters"}.get(kind, kind)
            lines.append(f"  refused by {name}: {what}: {counts(per)}")
    if not lines:
        lines.append("  refused: nothing (no node refused an input)")
    return lines


def _ms(v: Any) -> str:
    return f"{v:.2f}" if isinstance(v, (int, float)) and not isinstance(v, bool) else "n/a"


_SUMMARY_NUMBERS = ("steps_solved", "solve_time_p50_ms", "solve_time_p99_ms", "rejected_inputs")


def _report_lacks(s: dict[str, Any]) -> str:
    """'' when a follower's report has what the launcher prints, else what is wrong with it (a few words)."""
    if "unreadable" in s:
        return f"left an unreadable report ({s['unreadable']})"
    if isinstance(s.get("steps_solved"), int) and s["steps_solved"] == 0:
        return "never solved a step"
    gaps = [k for k in _SUMMARY_NUMBERS if not isinstance(s.get(k), (int, float)) or isinstance(s.get(k), bool)]
    if gaps:
        return f"left a report without {', '.join(gaps)}"
    return ""


if __name__ == "__main__":
    sys.exit(main())
