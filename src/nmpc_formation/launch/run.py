"""The launcher of scripts/run_formation.sh: every node in its own process, the run to its end, the table.

It starts simulator, sensor emulator, leader and one follower per scenario follower (plus the
recorder with --record), watches them, prints the per-mission table (core ``format_table``) from the
simulator's final report, writes the JSON of ``formation-sim`` (plus a "ros" section) and stops every
process it started, also on Ctrl-C / SIGTERM.

A node that dies ends the run, unless it guides a vehicle and --keep-going / --restart-after say
otherwise (``supervisor``); --kill VEHICLE@T injects that fault. Spells without fresh commands and the
time back in the slot are printed after the table (core ``outages``). --slot-change T:MISSION starts a ground
station (``formation-slots``) with the nodes that asks the leader for that mission's slots from T s.

Exit status: 0 ok; 1 a node died or the run did not finish (also: the truth could not go on, an aircraft that
stalled or hit the ground, its line on stdout); 2 bad arguments; 3 collision (two vehicles
closer than the collision radius R_c, the scenario's controller.collision_radius_m unless
--collision-radius); 130 / 143 interrupted.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.errors import FLIGHT_FAILED, FormationError
from ..core.scenario import Scenario, load_scenario
from ..core.slot_changes import parse_slot_change
from .args import check_outputs, parse_args
from .commands import NODE_REPORTS, node_commands, recorder_command, truncate_scenario
from .domain import env_domain, reserve_domain, ros_env
from .monitor import BEACON_NAME, Monitor, proc_name
from .paths import ConfigNotFoundError, config_dir, default_scenario
from .process import NodeProcess, Reaper, stop_all
from .report import EXIT_NODE, EXIT_OK, EXIT_USAGE, report
from .supervisor import Kill, Supervisor, parse_kill
from .usage import Usage

__all__ = ["main"]


def _say(msg: str) -> None:
    print(f"run_formation: {msg}", file=sys.stderr)


@dataclass
class _Plan:
    """What the checks before the flight settled: the scenario (file and parsed), the run folder, the kills."""

    sc: Scenario
    sc_path: str
    run_dir: Path
    config: Path
    kills: list[Kill]


def _plan(args: argparse.Namespace) -> _Plan | str:
    """The run's plan, or why it cannot be flown (one line, exit 2), before any node or folder is made."""
    try:
        config = config_dir(None if args.config_dir is None else Path(args.config_dir))
    except ConfigNotFoundError as exc:
        return str(exc)
    scenario = args.scenario if args.scenario is not None else str(default_scenario(config))
    try:
        sc = load_scenario(scenario)
    except FormationError as exc:
        return str(exc)
    if args.duration is not None and args.duration < sc.duration:
        steps = args.duration / sc.controller.dt
        if round(steps) < 1 or abs(steps - round(steps)) > 1e-6:
            return (f"--duration {args.duration:g}: must be a whole number >= 1 of sampling times "
                    f"(controller.dt_s = {sc.controller.dt:g} s)")
    why = check_outputs(args)
    if why is not None:
        return why
    try:
        kills = [parse_kill(k, sc.names) for k in args.kill]
    except ValueError as exc:
        return str(exc)
    run_dir = Path(args.log_dir) if args.log_dir else Path(tempfile.mkdtemp(prefix="run_formation_"))
    run_dir = run_dir.resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    sc_path = str(Path(scenario).resolve())
    if args.duration is not None and args.duration < sc.duration:
        try:
            sc_path = truncate_scenario(sc_path, args.duration, run_dir / "scenario.yaml")
            sc = load_scenario(sc_path)
        except FormationError as exc:
            return f"--duration {args.duration:g}: {exc}"
    for text in args.slot_change:  # refused here, before any node (of the scenario flown: --duration cuts missions)
        try:
            parse_slot_change(sc, text)
        except ValueError as exc:
            return str(exc)
    return _Plan(sc, sc_path, run_dir, config, kills)


def main(argv: list[str] | None = None) -> int:
    """Fly one run (``scripts/run_formation.sh ARGS``); the exit status of the module docstring."""
    args = parse_args(argv)
    t0 = time.monotonic()
    try:
        dom_env = env_domain()
    except ValueError as exc:
        _say(str(exc))
        return EXIT_USAGE
    plan = _plan(args)
    if isinstance(plan, str):
        _say(plan)
        return EXIT_USAGE
    sc, run_dir = plan.sc, plan.run_dir
    lock = None
    if args.domain_id is not None:
        domain = args.domain_id
    elif dom_env is not None:
        domain = dom_env
    else:
        domain, lock = reserve_domain()
    os.environ.update({"ROS_DOMAIN_ID": str(domain)})
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env = ros_env(domain)
    r_c = sc.controller.collision_radius if args.collision_radius is None else args.collision_radius
    fail = args.comm_failure_at if args.comm_failure_at is not None else sc.comm_failure_at
    timing = "realtime" if args.realtime else "lockstep"
    extra = f" + {len(sc.intruders)} intruders" if sc.intruders else ""  # flown by the simulator (issue 27)
    print(f"run_formation: scenario {sc.name} ({len(sc.names)} vehicles{extra}, {sc.duration:g} s), mode {args.mode}, "
          f"{timing}, intents {'off' if args.no_intent else 'on'}"
          f"{'' if fail is None else f', radio failure at {fail:g} s'}, ROS_DOMAIN_ID={domain}", flush=True)
    for stale in ("simulator.npz", "processes.json", *NODE_REPORTS.values(),
                  *(f"follower_{f.name}.json" for f in sc.followers)):
        (run_dir / stale).unlink(missing_ok=True)
    try:
        code, supervisor, monitor = _fly(args, plan, env, t0)
    finally:
        if lock is not None:
            lock.close()
    if code == EXIT_OK:
        assert supervisor is not None and monitor is not None  # (both made before a run can end well)
        code = report(sc, args, run_dir, r_c, fail, timing, time.monotonic() - t0, supervisor.events,
                      dict(monitor.refusals))
    if args.record:
        _say_bag(Path(args.record).resolve(), args.storage)
    return code


def _say_bag(path: Path, storage: str) -> None:
    """The recorded bag's path on stdout (and whether it is closed: a killed recorder leaves no metadata.yaml)."""
    if (path / "metadata.yaml").is_file():
        print(f"run_formation: bag {path} ({storage})", flush=True)
        missed = _bag_missed(path)
        if missed:
            _say(f"the recorder missed messages that the writers numbered (the bag lacks them): {missed}")
    elif path.is_dir():
        _say(f"bag {path} ({storage}) was not closed (the recorder died): formation-bag reindex {path} "
             "makes it readable")


def _bag_missed(path: Path) -> str:
    """What the recorder wrote into metadata.yaml of the messages it can prove it missed ('' for none or unknown)."""
    import yaml

    from ..core.recording import MISSED_KEY, MISSED_TOPICS_KEY

    try:
        doc = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf-8"))
        custom = doc["rosbag2_bagfile_information"].get("custom_data") or {}
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError):
        return ""
    if str(custom.get(MISSED_KEY, "0")) == "0":
        return ""
    return f"{custom.get(MISSED_KEY)} ({custom.get(MISSED_TOPICS_KEY, '')})"


def _fly(args: argparse.Namespace, plan: _Plan, env: dict[str, str],
         t0: float) -> tuple[int, Supervisor | None, Monitor | None]:
    """Start every node, watch the run to its end (or a death, or a signal), stop every process it started."""
    sc, run_dir = plan.sc, plan.run_dir
    stop = {"sig": 0}

    def _on_signal(signum: int, _frame: Any) -> None:
        stop["sig"] = signum

    old = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    reaper = Reaper()
    usage = Usage()
    procs: list[NodeProcess] = []
    recorder: NodeProcess | None = None
    monitor: Monitor | None = None
    supervisor: Supervisor | None = None
    stations: list[NodeProcess] = []
    code = EXIT_OK
    try:
        if args.record:
            recorder = NodeProcess("recorder", recorder_command(Path(args.record).resolve(), args.storage,
                                                                args.overwrite, args.compression),
                                   run_dir / "recorder.log", reaper)
            recorder.start(env)
        for name, cmd in node_commands(plan.sc_path, sc, args.mode, args.realtime, args.no_intent,
                                       args.comm_failure_at, run_dir, _waited_observers(args, recorder is not None),
                                       args.trigger, plan.config, args.namespace, args.viz, args.foxglove,
                                       args.foxglove_port, args.followers_per_process):
            if name == "simulator" and args.realtime_factor is not None:
                cmd = [*cmd, "-p", f"realtime_factor:={args.realtime_factor!r}"]
            if name == "simulator" and args.pace is not None:
                cmd = [*cmd, "-p", f"lockstep_pace:={args.pace!r}"]
            p = NodeProcess(name, cmd, run_dir / f"{name.replace(' ', '_')}.log", reaper)
            p.start(env)
            procs.append(p)
        stations = _ground_stations(args, plan, reaper, env)
        supervisor = Supervisor(sc, procs, args.keep_going, args.restart_after, plan.kills)
        monitor = Monitor(sc.controller.dt, args.namespace, _monitor_watch(sc, args.namespace))
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _on_signal)
        code = _watch(sc, procs, recorder, supervisor, monitor, env, stop, t0, usage)
        if code == EXIT_OK:  # followers write their report when they solved the last step
            end = time.monotonic() + 5.0
            down = supervisor.down()
            want = [run_dir / f"follower_{f.name}.json" for f in sc.followers if f"follower {f.name}" not in down]
            while time.monotonic() < end and not all(w.exists() for w in want):
                monitor.spin(0.05)
        usage.sample(procs + ([recorder] if recorder else []), force=True)
        usage.write(run_dir / "processes.json")
    finally:
        if monitor is not None:
            monitor.close()
        if recorder is not None:
            recorder.signal(signal.SIGINT)
        stop_all(procs + (supervisor.retired if supervisor else []) + stations)
        if recorder is not None:
            try:
                assert recorder.proc is not None
                recorder.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                pass
            stop_all([recorder])
        reaper.done()
        for s, h in old.items():
            signal.signal(s, h)
    return code, supervisor, monitor


def _flight_failure(log_path: Path) -> str:
    """The simulator's line of a truth that could not go on (core TruthError), from ``FLIGHT_FAILED`` on; ''
    when its log has none."""
    try:
        lines = log_path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return ""
    found = [line[line.index(FLIGHT_FAILED):] for line in lines if FLIGHT_FAILED in line]
    return found[-1] if found else ""


def _waited_observers(args: argparse.Namespace, recording: bool) -> tuple[str, ...]:
    """Who the simulator waits for besides the team's nodes: the recorder, the launcher's monitor (which must
    see every step: its progress, kills and mode switches) and every ``--wait-for`` node."""
    return (*(("/recorder",) if recording else ()), f"{args.namespace}/{BEACON_NAME}", *args.wait_for)


def _monitor_watch(sc: Scenario, team: str) -> tuple[str, ...]:
    """The nodes the monitor must hear from before it says it is ready: the team's and the simulator."""
    from ..ros.simulator_node import observed_names  # (rclpy: the monitor has it imported by now)

    return observed_names(tuple(f.name for f in sc.followers), team)


def _ground_stations(args: argparse.Namespace, plan: _Plan, reaper: Reaper, env: dict[str, str]) -> list[NodeProcess]:
    """One ``formation-slots`` per ``--slot-change T:MISSION``, started with the nodes (logs ground_station_<i>.log;
    not supervised: each ends once the leader relayed or refused it, and is stopped with the nodes)."""
    out = []
    for i, text in enumerate(args.slot_change, start=1):
        t, mission, _ = parse_slot_change(plan.sc, text)
        cmd = [sys.executable, "-m", "nmpc_formation.cli.slots", "--scenario", plan.sc_path, "--mission", mission,
               "--at", repr(t), "--timeout", "86400", *(["--namespace", args.namespace] if args.namespace else [])]
        p = NodeProcess(f"ground_station_{i}", cmd, plan.run_dir / f"ground_station_{i}.log", reaper)
        p.start(env)
        print(f"run_formation: ground station {i}: the slots of {mission!r} from t = {t:g} s requested", flush=True)
        out.append(p)
    return out


def _watch(sc: Scenario, procs: list[NodeProcess], recorder: NodeProcess | None, supervisor: Supervisor,
           monitor: Monitor, env: dict[str, str], stop: dict[str, int], t0: float, usage: Usage) -> int:
    """The main loop: progress lines, kills, deaths and restarts, until the simulator exits; the exit status."""
    sim = procs[-1]
    announced = False
    next_progress = 0.25
    while True:
        monitor.spin(0.1)
        usage.sample(procs + ([recorder] if recorder else []))
        for e in monitor.events:
            print(f"  {e}", flush=True)
        monitor.events.clear()
        if stop["sig"]:
            _say(f"interrupted (signal {stop['sig']}), stopping every node")
            return 128 + stop["sig"]
        if not announced and (len(monitor.ready) >= len(procs) - 1 + (recorder is not None) or monitor.t >= 0):
            announced = True  # (the simulator steps only when every node is ready)
            started = {p.name: p.started for p in procs + ([recorder] if recorder else [])}
            seen = [monitor.ready[n] - started[proc_name(n, monitor.team)] for n in monitor.ready
                    if proc_name(n, monitor.team) in started]
            worst = f", slowest {max(seen):.2f} s after its start" if len(seen) == len(started) else ""
            print(f"  every node ready ({len(started)} processes{worst})", flush=True)
        if monitor.t >= next_progress * sc.duration:
            print(f"  t = {monitor.t:.1f} s / {sc.duration:g} s  ({time.monotonic() - t0:.1f} s wall)", flush=True)
            next_progress += 0.25
        dead = supervisor.tick(monitor.t, env) + ([recorder] if recorder and recorder.returncode is not None else [])
        if dead:
            for p in dead:
                _say(f"node '{p.name}' died (exit {p.returncode}); its log {p.log_path}:\n{p.tail()}")
            return EXIT_NODE
        down = supervisor.down()
        if all(supervisor.node_of(v) in down for v in sc.names):
            _say(f"every vehicle's node is dead ({', '.join(sorted(down))}) and none is "
                 f"restarting: nothing is left to fly, ending the run at t = {max(monitor.t, 0.0):.1f} s "
                 f"(the simulator would fly them straight, one step per command_timeout_s)")
            return EXIT_NODE
        if sim.returncode is not None:
            if sim.returncode != 0:
                failed = _flight_failure(sim.log_path)
                if failed:  # the truth could not go on (an aircraft on the ground): what happened, on stdout
                    print(f"run_formation: {failed}", flush=True)
                _say(f"simulator exited with {sim.returncode}; its log {sim.log_path}:\n{sim.tail()}")
                return EXIT_NODE
            return EXIT_OK
