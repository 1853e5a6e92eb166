"""The soak: the real launcher (scripts/run_formation.sh) flown again and again with hostile publishers on
every topic the nodes read, and the figures that must hold (issue 10).

    python -m support.faults.soak --minutes 10 --out soak.json       (scripts/soak.sh)

Flight after flight (lockstep and realtime in turn, each ``--flight-s`` of the paper scenario) until
``--minutes`` of wall time are used, with one ``faults.hostile`` process per flight: malformed, contextual and
plausible-garbage messages on /clock, every vehicle's truth, cmd_accel and intent, every follower's nav and
polar and /diagnostics all flight long, a forged /clock jump with its "confirmation", forged and
future-stamped truth, and a flood of 10x the topic's own rate on one group of topics (a different group each
flight). Per flight and in total it counts: attacks and messages sent per topic; what every node refused, per
input and reason (the launcher's final report); commands applied by the simulator that are not finite or
beyond u_max on an axis (Eq. 17); the minimum separation against R_c; process crashes (a node that died, a
traceback in a log), hangs (a flight that did not end within its time limit), processes left after the end
(any process that still has the flight's ROS_DOMAIN_ID). It prints them, writes them as JSON after every flight,
and exits 1 when any of unsafe commands, separation, crashes, hangs or leftovers is violated, 0 otherwise.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import signal
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from nmpc_formation.core.metrics import slot_errors
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import reserve_domain, ros_env, truncate_scenario

from .system import ROOT, python_module

__all__ = ["FLOOD_GROUPS", "flight_attacks", "leftover_processes", "fly", "main"]

FLOOD_GROUPS = ("sensors", "intents", "clock+truth", "commands", "everything")
"""What the 10x flood of a flight hits, in turn: the followers' nav and polar; every intent; /clock and the
truth; every cmd_accel; all of them at once (10x each)."""


def flight_attacks(names: tuple[str, ...], followers: tuple[str, ...], duration: float, flood: str,
                   rate: float = 5.0, flood_x: float = 10.0) -> list[str]:
    """``faults.hostile --attack`` strings of one flight: background attacks on every topic at ``rate`` Hz
    each, the forged clock and truth, and the ``flood`` group at ``flood_x`` times its own rate from 30 % to
    70 % of the flight."""
    end = duration - 0.5
    a, b = round(0.3 * duration, 1), round(0.7 * duration, 1)
    out = [f"clock:*:malformed:{rate}:1:{end}", f"clock:*:contextual:{rate}:1:{end}",
           f"clock:*:forged_clock:1:2:{end}", f"clock:*:future:{rate}:1:{end}",
           f"diagnostics:*:future:{rate}:1:{end}", f"diagnostics:*:malformed:{rate}:1:{end}"]
    for v in names:
        out += [f"truth:{v}:malformed:{rate}:1:{end}", f"truth:{v}:plausible:{rate}:1:{end}",
                f"truth:{v}:forged_clock:1:2:{end}", f"truth:{v}:future:{rate}:1:{end}",
                f"cmd_accel:{v}:malformed:{rate}:1:{end}", f"cmd_accel:{v}:contextual:{rate}:1:{end}",
                f"cmd_accel:{v}:future:{rate}:1:{end}",
                f"intent:{v}:malformed:{rate}:1:{end}", f"intent:{v}:contextual:{rate}:1:{end}",
                f"intent:{v}:future:{rate}:1:{end}"]
    for f in followers:
        for t in ("nav", "polar"):
            out += [f"{t}:{f}:malformed:{rate}:1:{end}", f"{t}:{f}:contextual:{rate}:1:{end}",
                    f"{t}:{f}:plausible:{rate}:1:{end}", f"{t}:{f}:future:{rate}:1:{end}"]
    groups = {"sensors": [f"{t}:{f}" for f in followers for t in ("nav", "polar")],
              "intents": [f"intent:{v}" for v in names], "clock+truth": ["clock:*", *(f"truth:{v}" for v in names)],
              "commands": [f"cmd_accel:{v}" for v in names]}
    groups["everything"] = [x for g in ("sensors", "intents", "clock+truth", "commands") for x in groups[g]]
    out += [f"{t}:flood:{flood_x:g}x:{a}:{b}" for t in groups[flood]]
    return out


def leftover_processes(domain: int, exclude: set[int] | None = None) -> list[tuple[int, str]]:
    """(pid, command line) of every process of this user whose environment holds ROS_DOMAIN_ID=<domain>."""
    want = f"ROS_DOMAIN_ID={domain}".encode()
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid() or int(d.name) in (exclude or set()):
            continue
        try:
            env = (d / "environ").read_bytes().split(b"\0")
            if want not in env:
                continue
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
            if (d / "stat").read_text().split(")")[-1].split()[0] == "Z":
                continue  # a zombie holds nothing
        except OSError:
            continue
        out.append((int(d.name), cmd))
    return out


def _min_separation(states: np.ndarray) -> float:
    p = states[:, :, :2]
    v = p.shape[1]
    best = math.inf
    for i in range(v):
        for j in range(i + 1, v):
            best = min(best, float(np.min(np.linalg.norm(p[:, i] - p[:, j], axis=1))))
    return best


def _stop(proc: subprocess.Popen[Any], timeout: float = 10.0) -> None:
    """SIGINT the process group, then SIGKILL."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(wait)


def fly(i: int, scenario: str, duration: float, timing: str, flood: str, run_dir: Path, domain: int,
        seed: int, rate: float = 5.0, flood_x: float = 10.0, limit_s: float | None = None,
        attacks: list[str] | None = None, hostiles: int = 1, launcher_args: tuple[str, ...] = (),
        pace: float | None = 1.0) -> dict[str, Any]:
    """One flight of the launcher with ``hostiles`` hostile processes (``attacks``: their --attack strings, dealt
    out in turn, default ``flight_attacks``; ``launcher_args``: more run_formation.sh options); its figures.

    ``pace``: lockstep flies at most this many simulated s per wall s (``--pace``; None: unpaced). The attacks'
    windows are simulated time and their rates wall time: unpaced, lockstep flies the paper's 20 s in 1.5 s, and
    an attacker still starting up then sees nothing of it (CI on bf47640: test_soak's attacker sent nothing)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    sc_path = truncate_scenario(scenario, duration, run_dir / "scenario.yaml")
    sc = load_scenario(sc_path)
    names, followers = sc.names, tuple(f.name for f in sc.followers)
    if attacks is None:
        attacks = flight_attacks(names, followers, duration, flood, rate, flood_x)
    env = ros_env(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    hostile_argv = [python_module("support.faults.hostile", "--scenario", sc_path, "--timing", timing,
                                  "--seed", str(seed + 1000 * j), "--max-wall-s", str(4 * duration + 300),
                                  *(x for a in attacks[j::hostiles] for x in ("--attack", a)))
                    for j in range(hostiles)]
    launcher_argv = [str(ROOT / "scripts" / "run_formation.sh"), "--scenario", sc_path, "--domain-id", str(domain),
                     "--log-dir", str(run_dir / "run"), "--json", str(run_dir / "out.json"),
                     *(["--realtime"] if timing == "realtime" else []),
                     *(["--pace", str(pace)] if timing == "lockstep" and pace is not None else []), *launcher_args]
    limit = limit_s if limit_s is not None else (duration + 120.0 if timing == "realtime" else 4 * duration + 120.0)
    t0 = time.monotonic()
    with (run_dir / "launcher.log").open("wb") as l_out:
        hostile = []
        for j, argv in enumerate(hostile_argv):
            with (run_dir / f"hostile{j or ''}.out").open("wb") as h_out, \
                    (run_dir / f"hostile{j or ''}.err").open("wb") as h_err:
                hostile.append(subprocess.Popen(argv, env=env, stdout=h_out, stderr=h_err, cwd=str(ROOT),
                                                start_new_session=True))
        launcher = subprocess.Popen(launcher_argv, env=env, stdout=l_out, stderr=subprocess.STDOUT, cwd=str(ROOT),
                                    start_new_session=True)
        hang = False
        try:
            code = launcher.wait(limit)
        except subprocess.TimeoutExpired:
            hang = True
            _stop(launcher)
            code = launcher.returncode if launcher.returncode is not None else -9
        wall_s = time.monotonic() - t0
        for h in hostile:
            _stop(h, 15.0)
    time.sleep(1.0)
    left = leftover_processes(domain)
    for pid, _ in left:  # reported, then cleaned up so that the next flight starts clean
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)
    sent_doc: dict[str, Any] = {"sent": {}, "errors": 0, "capped": 0, "flood_rate_hz": None}
    for j in range(hostiles):
        try:
            doc = json.loads((run_dir / f"hostile{j or ''}.out").read_text().strip().splitlines()[-1])
        except (OSError, ValueError, IndexError):
            sent_doc["errors"] = None  # an attacker that printed nothing: its figures are unknown
            continue
        _merge(sent_doc["sent"], doc.get("sent", {}))
        if sent_doc["errors"] is not None:
            sent_doc["errors"] += doc.get("errors") or 0
        sent_doc["capped"] += doc.get("capped") or 0
        sent_doc["flood_rate_hz"] = sent_doc["flood_rate_hz"] or doc.get("flood_rate_hz")
    sent = {topic: sum(per.values()) for topic, per in sent_doc["sent"].items()}
    out: dict[str, Any] = {"flight": i, "timing": timing, "duration_s": duration, "flood": flood, "seed": seed,
                           "launcher_exit": code, "wall_s": round(wall_s, 1), "hang": hang,
                           "attacks": len(attacks), "sent_by_topic": sent, "sent_by_kind": sent_doc.get("sent", {}),
                           "sent_total": sum(sent.values()), "attacker_errors": sent_doc.get("errors"),
                           "flood_rate_hz": sent_doc.get("flood_rate_hz"), "capped": sent_doc.get("capped"),
                           "leftover_processes": [cmd[:160] for _, cmd in left]}
    tracebacks, excerpts = [], {}
    for log in [*sorted((run_dir / "run").glob("*.log")), run_dir / "launcher.log"]:
        text = log.read_text(encoding="utf-8", errors="replace")
        at = text.find("Traceback (most recent call last)")
        if at >= 0:
            tracebacks.append(log.name)
            excerpts[log.name] = text[at:at + 3000]  # what a CI log must show: the first traceback itself
    out["tracebacks"] = tracebacks
    out["traceback_excerpts"] = excerpts
    out["crashes"] = len(tracebacks) + (1 if code == 1 and not hang else 0)
    u_max = sc.controller.u_max
    try:
        rep = np.load(run_dir / "run" / "simulator.npz")
        cmds, states, src = rep["commands"], rep["states"], rep["command_source"]
        unsafe = ~np.isfinite(cmds) | (np.abs(cmds) > u_max * (1 + 1e-12))
        ref = run_scenario(sc, "auto")
        err, err_ref = slot_errors(sc, states)[-1], slot_errors(sc, ref.states)[-1]
        out["terminal_slot_error_m"] = {f: float(e) for f, e in zip(followers, err)}
        out["terminal_slot_error_fault_free_m"] = {f: float(e) for f, e in zip(followers, err_ref)}
        out["fresh_by_vehicle"] = {n: int(c) for n, c in zip(names, (src == 0).sum(axis=0))}
        out.update({"steps": int(cmds.shape[0]), "commands_applied": int(cmds.shape[0] * cmds.shape[1]),
                    "commands_unsafe": int(unsafe.any(axis=2).sum()), "max_abs_command": float(np.nanmax(np.abs(cmds))),
                    "min_separation_m": _min_separation(states), "fresh": int((src == 0).sum()),
                    "held": int((src == 1).sum()), "straight": int((src == 2).sum())})
    except (OSError, ValueError, KeyError):
        out.update({"steps": 0, "commands_unsafe": None, "min_separation_m": None})
    try:
        doc = json.loads((run_dir / "out.json").read_text())
        out["refusals"] = doc["ros"]["refusals"]
        out["launcher_min_separation_m"] = doc["ros"]["team_min_distance_m"]
        missed = {v: s.get("missed_deadlines") for v, s in ((doc["ros"].get("latency") or {}).get("vehicles")
                                                            or {}).items()}  # the simulator's, per step
        out["followers"] = {f: {**{k: s.get(k) for k in ("steps_solved", "skipped_steps", "sensor_dropout_steps",
                                                          "solver_failures", "rejected_inputs", "received_by_input",
                                                          "dropped_by_input", "switches")},
                                "missed_deadlines": missed.get(f)}
                            for f, s in doc["ros"]["followers"].items()}
    except (OSError, ValueError, KeyError):
        out["refusals"] = {}
    out["r_c_m"] = sc.controller.collision_radius
    out["u_max_mps2"] = u_max
    out["refused_total"] = _refused_total(out["refusals"])
    out["ok"] = _flight_ok(out)
    return out


def _refused_total(refusals: dict[str, Any]) -> int:
    n = 0
    for node, kinds in refusals.items():
        if node == "simulator":
            n += sum(sum(per.values()) for per in kinds.get("commands", {}).values())
            continue
        for kind, per in kinds.items():
            if kind == "rejected_by_input":
                n += sum(per.values())
            elif kind == "refused_by_input":
                n += sum(sum(x.values()) for x in per.values())
    return n


def _flight_ok(f: dict[str, Any]) -> bool:
    return (f["commands_unsafe"] == 0 and f["min_separation_m"] is not None and f["min_separation_m"] >= f["r_c_m"]
            and f["crashes"] == 0 and not f["hang"] and not f["leftover_processes"] and f["launcher_exit"] == 0)


def _merge(into: dict[str, Any], add: dict[str, Any]) -> None:
    for k, v in add.items():
        if isinstance(v, dict):
            _merge(into.setdefault(k, {}), v)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            into[k] = into.get(k, 0) + v


def summarize(flights: list[dict[str, Any]], command: str, minutes: float) -> dict[str, Any]:
    """Totals over the flights (what RELIABILITY.md quotes)."""
    sent: dict[str, Any] = {}
    kinds: dict[str, Any] = {}
    refused: dict[str, Any] = {}
    for f in flights:
        _merge(sent, f["sent_by_topic"])
        _merge(kinds, f["sent_by_kind"])
        _merge(refused, f["refusals"])
    seps = [f["min_separation_m"] for f in flights if f["min_separation_m"] is not None]
    unsafe = sum(f["commands_unsafe"] or 0 for f in flights)
    out = {
        "command": command, "date_utc": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": (f"{platform.node()}, {os.cpu_count()} cores, {platform.platform()}, "
                    f"Python {platform.python_version()}"),
        "load_avg_at_end": list(os.getloadavg()), "minutes_asked": minutes,
        "flights": len(flights), "lockstep_flights": sum(f["timing"] == "lockstep" for f in flights),
        "realtime_flights": sum(f["timing"] == "realtime" for f in flights),
        "flown_s": sum(f["duration_s"] for f in flights if f["steps"]),
        "wall_s": round(sum(f["wall_s"] for f in flights), 1),
        "attacks_tried": sum(f["attacks"] for f in flights), "messages_sent": sum(f["sent_total"] for f in flights),
        "sent_by_topic": sent, "sent_by_kind": kinds, "refused": refused,
        "refused_total": sum(f["refused_total"] for f in flights),
        "commands_applied": sum(f.get("commands_applied", 0) for f in flights),
        "commands_unsafe": unsafe,
        "max_abs_command_mps2": max((f.get("max_abs_command", 0.0) for f in flights), default=None),
        "min_separation_m": min(seps) if seps else None, "r_c_m": flights[0]["r_c_m"] if flights else None,
        "crashes": sum(f["crashes"] for f in flights), "hangs": sum(bool(f["hang"]) for f in flights),
        "leftover_processes": sum(len(f["leftover_processes"]) for f in flights),
        "held_commands": sum(f.get("held", 0) for f in flights),
        "straight_commands": sum(f.get("straight", 0) for f in flights),
        "launcher_exit_codes": sorted({f["launcher_exit"] for f in flights}),
        "attacker_errors": sum(f["attacker_errors"] or 0 for f in flights),
    }
    out["ok"] = bool(flights) and all(f["ok"] for f in flights)
    out["violations"] = [f"flight {f['flight']} ({f['timing']}, flood {f['flood']}): "
                         + ", ".join(w for w, bad in (
                             (f"{f['commands_unsafe']} unsafe commands", f["commands_unsafe"] != 0),
                             (f"min separation {f['min_separation_m']}",
                              not (f["min_separation_m"] or 0) >= f["r_c_m"]),
                             (f"{f['crashes']} crashes {f['tracebacks']}", f["crashes"] != 0),
                             ("hang", f["hang"]),
                             (f"leftovers {f['leftover_processes']}", bool(f["leftover_processes"])),
                             (f"launcher exit {f['launcher_exit']}", f["launcher_exit"] != 0)) if bad)
                         for f in flights if not f["ok"]]
    out["per_flight"] = flights
    return out


def _print_summary(s: dict[str, Any]) -> None:
    print(f"soak: {s['flights']} flights ({s['lockstep_flights']} lockstep, {s['realtime_flights']} realtime), "
          f"{s['flown_s']:g} s flown in {s['wall_s']:g} s wall; {s['attacks_tried']} attacks, "
          f"{s['messages_sent']} hostile messages sent")
    for topic, n in sorted(s["sent_by_topic"].items()):
        print(f"  sent on {topic}: {n}  ({', '.join(f'{k} {v}' for k, v in sorted(s['sent_by_kind'][topic].items()))})")
    print(f"  refused in total: {s['refused_total']}")
    for node, kinds in sorted(s["refused"].items()):
        for kind, per in kinds.items():
            if isinstance(per, dict) and all(isinstance(x, dict) for x in per.values()):
                for what, why in sorted(per.items()):
                    print(f"  refused by {node}: {kind} {what}: "
                          + ", ".join(f"{k} {v}" for k, v in sorted(why.items())))
            else:
                print(f"  refused by {node}: {kind}: " + ", ".join(f"{k} {v}" for k, v in sorted(per.items())))
    print(f"  commands applied {s['commands_applied']}, unsafe (not finite or beyond u_max per axis) "
          f"{s['commands_unsafe']}, max abs {s['max_abs_command_mps2']}; held {s['held_commands']}, "
          f"straight {s['straight_commands']}")
    print(f"  minimum separation {s['min_separation_m']} m (R_c = {s['r_c_m']} m); crashes {s['crashes']}, "
          f"hangs {s['hangs']}, leftover processes {s['leftover_processes']}, "
          f"launcher exits {s['launcher_exit_codes']}")
    for v in s["violations"]:
        print(f"  VIOLATED: {v}")
    print(f"soak: {'ok' if s['ok'] else 'FAILED'}", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="soak.sh", description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="wall time to fly for (a flight started is finished)")
    ap.add_argument("--flight-s", type=float, default=30.0, help="simulated seconds per flight")
    ap.add_argument("--scenario", default=str(ROOT / "config" / "scenarios" / "paper.yaml"))
    ap.add_argument("--timing", choices=("both", "lockstep", "realtime"), default="both")
    ap.add_argument("--rate", type=float, default=5.0, help="background attack rate per topic and kind [Hz]")
    ap.add_argument("--flood-x", type=float, default=10.0, help="the flood's multiple of a topic's own rate")
    ap.add_argument("--out", default="soak.json", help="the figures as JSON (written after every flight)")
    ap.add_argument("--log-dir", default=None, help="flight logs (default: a folder beside --out)")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    if not (0 < a.minutes <= 24 * 60 and 1.0 <= a.flight_s <= 600.0 and 0 < a.rate <= 1000 and 0 < a.flood_x <= 1000):
        print("soak.sh: --minutes in (0, 1440], --flight-s in [1, 600], --rate in (0, 1000], --flood-x in (0, 1000]",
              file=sys.stderr)
        return 2
    out = Path(a.out)
    log_dir = Path(a.log_dir) if a.log_dir else out.with_suffix("").with_name(out.stem + "_logs")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("{}", encoding="utf-8")
        log_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"soak.sh: --out {out} / --log-dir {log_dir}: cannot be written ({exc.strerror or exc})", file=sys.stderr)
        return 2
    command = "scripts/soak.sh " + " ".join(sys.argv[1:] if argv is None else argv)
    domain, lock = reserve_domain()
    timings = ("lockstep", "realtime") if a.timing == "both" else (a.timing,)
    flights: list[dict[str, Any]] = []
    end = time.monotonic() + 60.0 * a.minutes
    try:
        i = 0
        while time.monotonic() < end:
            timing = timings[i % len(timings)]
            flood = FLOOD_GROUPS[(i // len(timings)) % len(FLOOD_GROUPS)]
            f = fly(i, a.scenario, a.flight_s, timing, flood, log_dir / f"flight_{i:03d}", domain, a.seed + i,
                    a.rate, a.flood_x)
            flights.append(f)
            print(f"flight {i}: {timing}, flood {flood}: {f['sent_total']} sent, {f['refused_total']} refused, "
                  f"unsafe {f['commands_unsafe']}, min sep {f['min_separation_m']}, crashes {f['crashes']}, "
                  f"hang {f['hang']}, leftovers {len(f['leftover_processes'])}, exit {f['launcher_exit']}, "
                  f"{f['wall_s']} s wall: {'ok' if f['ok'] else 'VIOLATED'}", flush=True)
            out.write_text(json.dumps(summarize(flights, command, a.minutes), indent=1), encoding="utf-8")
            i += 1
    finally:
        lock.close()
    s = summarize(flights, command, a.minutes)
    out.write_text(json.dumps(s, indent=1), encoding="utf-8")
    _print_summary(s)
    return 0 if s["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
