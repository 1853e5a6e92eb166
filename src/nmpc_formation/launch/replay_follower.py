"""``scripts/replay_follower.sh BAG FOLLOWER [--tolerance X] [--domain-id N]``: fly one recorded follower again.

A fresh follower node (the run's own command line, ``launch.node_commands``, with the scenario
taken from the bag's /scenario and the mode and timing from the follower's /diagnostics) gets the
recorded inputs of FOLLOWER: its nav and polar sensors, the others' intents, /clock and /scenario,
in a DDS domain of its own (``--domain-id N``, else ROS_DOMAIN_ID, else a free one reserved on this
machine, as run_formation.sh chooses). Its commands are compared with the recorded /FOLLOWER/cmd_accel by stamp
(what the bag holds and the order: ``bag.replay_follower``).

Lockstep recordings are replayed step by step like the simulator does: the sensors of step k+1 go
out only once the follower answered step k, so that nothing is overtaken and the commands must be
identical (tolerance 0). Realtime recordings are replayed with their recorded timing.
Exit: 0 within tolerance, 1 a difference above it or commands missing, 2 bad bag or arguments.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from ..bag.errors import BagError
from ..bag.reader import BagReader
from ..bag.replay_follower import RecordedFollower, compare, recorded_follower, step_order
from ..bag.series import stamp_ns
from ..core.follower import MODES
from ..core.step_inputs import listens
from ..interfaces import topics
from .commands import node_commands
from .domain import MAX_DOMAIN_ID, env_domain, reserve_domain, ros_env
from .process import NodeProcess, stop_all

__all__ = ["main"]


def _replay(reader: BagReader, rec: RecordedFollower, domain_id: int, sc_path: Path, run_dir: Path,
            answer_timeout: float, ready_timeout: float) -> dict[int, tuple[float, float]]:
    import os

    import rclpy
    from geometry_msgs.msg import AccelStamped
    from rclpy.executors import SingleThreadedExecutor

    from ..bag.player_node import PlayerNode, PlayOptions
    from ..core.scenario import load_scenario
    from ..interfaces import qos
    from ..interfaces.rclpy_adapter import qos_profile

    sc = load_scenario(sc_path)
    dt_ns = int(round(sc.controller.dt * 1e9))
    cmds = [c for n, c in node_commands(str(sc_path), sc, rec.mode, rec.timing == "realtime", not rec.communication,
                                        None, run_dir) if n == f"follower {rec.name}"]
    env = ros_env(domain_id)
    proc = NodeProcess(f"follower {rec.name}", cmds[0], run_dir / f"follower_{rec.name}.log")
    os.environ.update({"ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE":
                       env["ROS_AUTOMATIC_DISCOVERY_RANGE"]})
    got: dict[int, tuple[float, float]] = {}
    cond = threading.Condition()

    def on_cmd(m: Any) -> None:
        with cond:
            got[stamp_ns(m.header.stamp)] = (float(m.accel.linear.x), float(m.accel.linear.y))
            cond.notify_all()

    rclpy.init(args=[])
    node = None
    executor = None
    spin = None
    try:
        opts = PlayOptions(bag=str(reader.path), topics=list(rec.inputs), clock=topics.CLOCK in rec.inputs)
        node = PlayerNode(reader, opts, name="replay_follower")
        node.create_subscription(AccelStamped, topics.cmd_accel(rec.name), on_cmd, qos_profile(qos.COMMAND))
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin = threading.Thread(target=executor.spin, daemon=True)
        spin.start()
        proc.start(env)
        radio = listens(rec.communication, rec.mode)  # as the follower node decides
        need = [t for t in rec.inputs if t != topics.SCENARIO and (radio or not t.endswith("/intent"))]
        end = time.monotonic() + ready_timeout
        pubs = {p.topic_name: p for p in node.pubs.values()}
        while any(pubs[t].get_subscription_count() == 0 for t in need if t in pubs):
            if proc.returncode is not None:
                msg = f"follower {rec.name} exited with {proc.returncode} before it subscribed; log {proc.log_path}"
                raise BagError(msg)
            if time.monotonic() > end:
                lonely = [t for t in need if t in pubs and pubs[t].get_subscription_count() == 0]
                msg = f"follower {rec.name} did not subscribe to {', '.join(lonely)} within {ready_timeout:g} s"
                raise BagError(msg)
            time.sleep(0.05)
        time.sleep(0.5)
        if rec.timing == "lockstep":
            last_key = 0
            for key, _, _, cid, raw in step_order(reader, rec, dt_ns):
                if key > last_key and key >= 1:
                    last_key = key
                    prev = (key - 1) * dt_ns
                    if prev in rec.commands:
                        def answered(k: int = prev) -> bool:
                            return k in got or proc.returncode is not None

                        with cond:
                            ok = cond.wait_for(answered, answer_timeout)
                        if proc.returncode is not None:
                            msg = f"follower {rec.name} exited with {proc.returncode} at t = {prev * 1e-9:g} s"
                            raise BagError(msg)
                        if not ok:
                            print(f"replay_follower: warning: no command for t = {prev * 1e-9:g} s within "
                                  f"{answer_timeout:g} s; going on", file=sys.stderr)
                node.pubs[cid].publish(raw)
        else:
            node.play(lambda: proc.returncode is not None)
        last = max(rec.commands)
        with cond:
            cond.wait_for(lambda: last in got, answer_timeout)
        time.sleep(0.2)
    finally:
        stop_all([proc])
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if spin is not None:
            spin.join(timeout=2.0)
    with cond:
        return dict(got)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="replay_follower.sh", description=__doc__.splitlines()[0])
    ap.add_argument("bag", type=Path)
    ap.add_argument("follower", help="follower name, e.g. F1")
    ap.add_argument("--tolerance", type=float, default=0.0, help="largest allowed difference [m/s^2] (default 0)")
    ap.add_argument("--mode", default=None, choices=MODES,
                    help="fly the fresh follower in this information mode instead of the recorded one (default: "
                         "the mode its /diagnostics status in the bag reports, else the one in the bag's folder "
                         "name); a mode other than the recorded one flies other commands, so expect differences")
    ap.add_argument("--domain-id", type=int, default=None, metavar="N",
                    help="ROS_DOMAIN_ID of the replay (default: $ROS_DOMAIN_ID, else a free one reserved on this "
                         "machine); no live system may use it: the replay publishes the bag's topics there")
    ap.add_argument("--answer-timeout", type=float, default=10.0, help="wall wait for one command [s]")
    ap.add_argument("--ready-timeout", type=float, default=60.0, help="wall wait for the follower to subscribe [s]")
    ap.add_argument("--keep", type=Path, default=None, help="keep the follower's log and scenario in this folder")
    a = ap.parse_args(argv)
    if not a.tolerance >= 0:
        ap.error(f"--tolerance {a.tolerance}: must be >= 0")
    if a.domain_id is not None and not 0 <= a.domain_id <= MAX_DOMAIN_ID:
        ap.error(f"--domain-id {a.domain_id}: must be in 0..{MAX_DOMAIN_ID}")
    try:
        chosen = a.domain_id if a.domain_id is not None else env_domain()
    except ValueError as exc:
        ap.error(str(exc))
    try:
        with BagReader(a.bag) as reader:
            rec = recorded_follower(reader, a.follower)
            if a.mode:
                rec = RecordedFollower(rec.name, rec.leader, a.mode, rec.timing, rec.communication, rec.scenario_text,
                                       rec.commands, rec.inputs)
            work = Path(tempfile.mkdtemp(prefix="replay_follower_")) if a.keep is None else a.keep
            work.mkdir(parents=True, exist_ok=True)
            sc_path = work / "scenario.yaml"
            sc_path.write_text(rec.scenario_text, encoding="utf-8")
            domain, lock = (chosen, None) if chosen is not None else reserve_domain()
            try:
                t0 = time.monotonic()
                got = _replay(reader, rec, domain, sc_path, work, a.answer_timeout, a.ready_timeout)
            finally:
                if lock is not None:
                    lock.close()
    except BagError as exc:
        print(f"replay_follower: {exc}", file=sys.stderr)
        return 2
    worst, at, n, missing = compare(rec.commands, got)
    where = f" at t = {at * 1e-9:.1f} s" if at is not None else ""
    print(f"replay_follower: {rec.name} (mode {rec.mode}, {rec.timing}, intents "
          f"{'on' if rec.communication else 'off'}): {n} of {len(rec.commands)} recorded commands compared, "
          f"largest difference {worst:.3g} m/s^2{where}; tolerance {a.tolerance:g} m/s^2; "
          f"{time.monotonic() - t0:.1f} s wall")
    if missing:
        print(f"replay_follower: {len(missing)} recorded commands got no replayed command (first at t = "
              f"{missing[0] * 1e-9:.1f} s); follower log {work}", file=sys.stderr)
        return 1
    if worst > a.tolerance:
        print(f"replay_follower: difference {worst:.3g} m/s^2 above the tolerance {a.tolerance:g} m/s^2",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
