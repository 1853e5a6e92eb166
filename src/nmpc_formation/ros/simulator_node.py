"""Simulator node: owns the truth (core ``truth.make_truth``: the scenario's point mass or JSBSim aircraft), flies
the commands, publishes truth and /clock.

Lockstep (default): step k is published, then the truth advances to k+1 only when the command of
step k of every vehicle arrived (or, for a silent vehicle, after ``command_timeout_s`` of wall time).
Realtime: a wall timer at dt applies whatever each vehicle commanded last. Either way a vehicle whose
commands stop keeps its last one for ``command_hold_s`` of simulated time, then flies straight. Which
command is taken and which is refused (beyond u_max per axis, not finite, stamped for another step, a
second one for a step) is core ``command_check.CommandInbox``'s rule; refusals are counted per vehicle.
Latency is measured here, where both ends are on one clock (core ``step_latency``): from the wall time step k's
truth was published to the arrival of each vehicle's command stamped k; late and missing commands are counted
per vehicle (/diagnostics, the report). At the end it writes the report (states, applied commands, the
latency record) and exits 0. A truth that cannot go on (core TruthError: an aircraft that stalls, hits the ground)
ends the run: one line in the log (``FLIGHT_FAILED``), exit 1, no report.
Intruders (``intruders:``) are flown here, after the team, by their profiles, and a follower past its ``fails_at_s``
flies straight on whatever it sends: core ``noncooperative.uncommanded``, the rule ``run_scenario`` flies. Their truth
is published like every vehicle's; only the team's commands are read and waited for.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from ..core.command_check import CommandInbox, Silence
from ..core.dynamics import warm_up_geometry
from ..core.errors import FLIGHT_FAILED, MeasurementError, TruthError
from ..core.hold import FRESH
from ..core.noncooperative import uncommanded
from ..core.step_latency import StepLatency
from ..core.truth import make_truth
from ..interfaces import topics
from ..interfaces.diagnostics_cdr import statuses_from_cdr
from ..interfaces.topics import default_wait_set, observed_names  # (the nodes' names: spelled in topics)
from . import convert, qos
from .common import ERROR, OK, READY_KEY, WARN, LogThrottle, diagnostic, sequence_number, status, wall, while_up
from .node_log import NodeLog
from .params import read_simulator
from .polled_reader import PolledNode, PolledReader
from .run import run_node, spin_events

__all__ = ["SimulatorNode", "main", "default_wait_set", "observed_names", "DIAG_MAX_BYTES"]

DIAG_MAX_BYTES = 1 << 20
"""/diagnostics messages longer than this [bytes] are refused before they are read (a follower's status is ~2 KB)."""


class _Writers:
    """What the simulator knows of one vehicle's command writers (``SimulatorNode._sole``)."""

    def __init__(self) -> None:
        self.count = -1  # DDS-matched writers when last read
        self.graph_count = -1  # writers in the ROS graph then
        self.sole = False  # the vehicle's own node alone
        self.most = 0  # the most writers seen at once (report, /diagnostics)


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("simulator")
        self.log = NodeLog(self)  # (ros.node_log: rclpy's logger costs 1-2 ms a line)
        p = self.p = read_simulator(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.names = sc.names  # the team: the vehicles whose commands it reads
        self.all_names = sc.all_names  # the team, then the intruders: every truth it flies and publishes
        try:
            self.truth = make_truth(sc, with_intruders=True)
        except TruthError as exc:  # an aircraft that does not trim: the flight cannot start
            self.log.error(f"{FLIGHT_FAILED}{exc}")
            raise SystemExit(1) from None
        warm_up_geometry()  # the compiled RK4 loaded now, not in the first step
        self.steps = sc.steps
        self.lockstep = p.timing == "lockstep"
        self.done: Future = Future()
        v = len(self.all_names)
        self.states = np.empty((self.steps + 1, v, 4))
        self.commands = np.empty((self.steps, v, 2))
        self.cmd_source = np.zeros((self.steps, v), dtype=np.int8)  # 0 fresh, 1 held, 2 straight
        self.cmd_stamp = np.full((self.steps, v), -1, dtype=np.int64)  # step the fresh command was made for, -1 none
        self.latency = StepLatency(self.names, self.steps, p.deadline_s)
        self.inbox = CommandInbox(self.names, sc.controller.u_max, self.dt, p.command_hold_s, self.lockstep,
                                  sc.controller.envelope)
        # vehicles whose commands stopped (core rule); alive ones are waited for silent_wait_s per step
        self.silence = Silence(p.silent_wait_s if self.lockstep else 0.0, p.command_timeout_s)
        self.log_throttle = LogThrottle(5.0)
        self.ready_seen: set[str] = set()
        self.wait_set = set(p.wait_for or default_wait_set(tuple(f.name for f in sc.followers), self.get_namespace()))
        self.phase = "waiting"
        self.t_start = wall()
        self.t_ready = 0.0
        self.t_step = 0.0
        self.run_wall = 0.0

        rel = topics.relative  # the team's topics, relative to the node's namespace (root by default)
        self.pub_truth = {n: self.create_publisher(Odometry, rel(topics.truth(n)), qos.STATE) for n in self.all_names}
        self.pub_clock = self.create_publisher(Clock, rel(topics.CLOCK), qos.CLOCK)
        self.pub_scenario = self.create_publisher(String, rel(topics.SCENARIO), qos.SCENARIO)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        # each command with its writer's sequence number (core CommandWriter): EventsExecutor, read by hand behind a
        # doorbell (ros.polled_reader); single, a callback that takes the MessageInfo
        team = self.get_namespace().rstrip("/")
        self.own_node = {n: f"{team}/leader" if n == sc.leader.name else f"{team}/{n}/follower" for n in self.names}
        self.writers = {n: _Writers() for n in self.names}
        self.polled: PolledNode | None = None
        self.cmd_readers: dict[str, PolledReader] = {}
        if p.executor == "events":
            self.polled = PolledNode(self, "simulator_commands")
            self.cmd_readers = {n: self.polled.reader(AccelStamped, rel(topics.cmd_accel(n)), qos.COMMAND_READER,
                                                      raw=True) for n in self.names}
            self.subs = [self.create_subscription(AccelStamped, rel(topics.cmd_accel(n)),
                                                  lambda _m, n=n: self._on_bell(n), qos.COMMAND_READER, raw=True)
                         for n in self.names]
        else:
            self.subs = [self.create_subscription(AccelStamped, rel(topics.cmd_accel(n)),
                                                  lambda m, i, n=n: self._on_cmd(n, m, sequence_number(i)),
                                                  qos.COMMAND_READER, raw=True) for n in self.names]
        self.diag_refused = 0  # /diagnostics messages that were not a DiagnosticArray (readiness phase)
        self.sub_diag = self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag,
                                                 qos.DIAGNOSTICS, raw=True)
        self.pub_scenario.publish(String(data=Path(p.scenario_path).read_text(encoding="utf-8")))
        self.poll = self.create_timer(0.05, self._on_poll)
        self.rt_timer = None
        self.pace_timer = None  # lockstep_pace: the one-shot wait for the earliest wall time of the next step
        self.log.info(f"scenario {sc.name}: {len(self.all_names)} vehicles, {self.steps} steps of {self.dt} s, "
                      f"{p.timing}; waiting for {sorted(self.wait_set)}")

    def destroy_node(self) -> None:
        if self.polled is not None:
            self.polled.destroy()
        super().destroy_node()

    # --- readiness -----------------------------------------------------------------------------------
    def _connected(self) -> bool:
        return (all(pub.get_subscription_count() > 0 for pub in self.pub_truth.values())
                and all(s.get_publisher_count() > 0 for s in self.subs))

    def _on_diag(self, data: bytes) -> None:
        """The wait set's readiness statuses. Raw, read by the project's codec (``diagnostics_cdr``): bytes that are
        not a DiagnosticArray are refused and counted (rmw used to drop them uncounted, with a multi-line rcutils
        error on stderr for each); one log line per 5 s."""
        try:
            if len(data) > DIAG_MAX_BYTES:
                msg = f"{len(data)} bytes, more than {DIAG_MAX_BYTES}"
                raise ValueError(msg)
            _, statuses = statuses_from_cdr(data, self.wait_set)
        except ValueError as exc:
            self.diag_refused += 1
            if self.log_throttle.due("diagnostics"):
                self.log.warning(f"refused /diagnostics ({self.diag_refused} so far): {str(exc)[:120]}")
            return
        for name, values in statuses:
            if values.get(READY_KEY) == "true":
                self.ready_seen.add(name)

    def _on_poll(self) -> None:
        while_up(self, self._poll)

    def _poll(self) -> None:
        for n, reader in self.cmd_readers.items():  # (a command whose bell rang before its reader had it)
            for data, info in reader.take():
                self._on_cmd(n, data, sequence_number(info))
        now = wall()
        if self.phase == "waiting":
            if self.ready_seen >= self.wait_set and self._connected():
                self.phase, self.t_ready = "settling", now
                self.log.info(f"every node ready after {now - self.t_start:.2f} s")
            elif now - self.t_start > self.p.ready_timeout_s:
                missing = sorted(self.wait_set - self.ready_seen)
                self.log.error(f"nodes not ready after {self.p.ready_timeout_s} s: {missing}"
                               f"{'' if self._connected() else ' (topics not connected)'}")
                self.done.set_result(1)
            self._publish_diag(WARN, "waiting for nodes")
        elif self.phase == "settling" and now - self.t_ready >= self.p.settle_s:
            self.phase = "running"
            self.run_wall = now
            self.destroy_subscription(self.sub_diag)  # readiness only: not every follower's status per step
            self._publish_step()
            if not self.lockstep:
                self.rt_timer = self.create_timer(self.dt / self.p.realtime_factor, self._advance_realtime)
        elif self.phase == "running" and self.lockstep and now - self.t_step > self.p.command_timeout_s:
            k = self.truth.k
            missing = self.silence.timed_out(self.inbox, k)
            if missing:
                self.log.warning(f"t = {k * self.dt:.1f} s: no command from {missing} within "
                                 f"{self.p.command_timeout_s} s; holding their last one")
            self._advance()
        elif self.phase == "running" and self.lockstep and self.silence.vehicles:
            self._try_advance()  # a silent vehicle's wait of this step may be over

    # --- commands ------------------------------------------------------------------------------------
    @property
    def rejected(self) -> int:
        return self.inbox.refused_total + self.diag_refused

    def _on_bell(self, vehicle: str) -> None:
        """EventsExecutor: a command of ``vehicle`` came: take it (and what else arrived) with its MessageInfo."""
        reader = self.cmd_readers[vehicle]
        reader.ring()
        for data, info in reader.take():
            self._on_cmd(vehicle, data, sequence_number(info))

    def _sole(self, vehicle: str) -> bool:
        """Whether the vehicle's own node is the only writer of its command topic (the DDS match count and the ROS
        graph; the graph is read again whenever the count changed). A change is logged once per 5 s, counts only
        (node names are anyone's to choose)."""
        i = self.names.index(vehicle)
        w = self.writers[vehicle]
        count = self.subs[i].get_publisher_count()
        if count != w.count or w.graph_count != count:
            infos = self.get_publishers_info_by_topic(self.subs[i].topic_name)
            own = sum(1 for x in infos
                      if f"{x.node_namespace.rstrip('/')}/{x.node_name}" == self.own_node[vehicle])
            changed = count != w.count and count > 1
            w.count, w.graph_count, w.sole = count, len(infos), count == 1 and len(infos) == 1 and own == 1
            w.most = max(w.most, count)
            if changed and self.log_throttle.due(f"{vehicle}:writers"):
                self.log.warning(f"cmd_accel of {vehicle}: {count} writers, {own} of them its node "
                                 f"{self.own_node[vehicle]}: only commands that continue its numbers are flown")
        return w.sole

    def _on_cmd(self, vehicle: str, data: bytes, seq: int | None = None) -> None:
        now = wall()
        self.silence.sign_of_life(vehicle, now)
        try:
            k, cmd = convert.accel_from_msg(convert.accel_view(data, f"cmd_accel of {vehicle}"), vehicle, self.dt)
        except MeasurementError as exc:
            self.inbox.refuse(vehicle, "malformed")
            if self.log_throttle.due(f"{vehicle}:malformed"):
                self.log.warning(f"refused ({self._refused_of(vehicle)} from {vehicle} so far): {exc}")
            return
        why = self.inbox.offer(vehicle, k, cmd, self.truth.k, seq, self._sole(vehicle))
        if why in ("", "past_step"):  # a flyable command of a published step, in time or not: its latency
            self.latency.arrived(vehicle, k, now)
        if why:
            # lockstep: a late command after the hold, as ever
            if (why != "past_step" or not self.lockstep) and self.log_throttle.due(f"{vehicle}:refused"):
                self.log.warning(f"refused ({self._refused_of(vehicle)} from {vehicle} so far): "
                                 f"{self.inbox.describe(vehicle, k, cmd, self.truth.k, why)}")
            return
        if self.silence.heard(vehicle):
            self.log.info(f"commands from {vehicle} are back")
        if self.phase == "running" and self.lockstep:
            self._try_advance()

    def _refused_of(self, vehicle: str) -> int:
        return sum(self.inbox.refused[vehicle].values())

    def _try_advance(self) -> None:
        k = self.truth.k
        # a silent vehicle whose command topic still has a writer may be alive, only slow: waited for briefly
        connected = [n for n, s in zip(self.names, self.subs) if n in self.silence.vehicles
                     and s.get_publisher_count() > 0]
        if self.silence.lockstep_ready(self.inbox, k, wall(), self.t_step, connected):
            early = self._pace_wait()
            if early > 0.0:
                if self.pace_timer is None:
                    self.pace_timer = self.create_timer(early, self._on_pace)
                return
            self._advance()

    def _pace_wait(self) -> float:
        """Wall time [s] still to wait before the next lockstep step under ``lockstep_pace`` (0: none)."""
        if self.p.lockstep_pace <= 0.0:
            return 0.0
        return max(0.0, self.t_step + self.dt / self.p.lockstep_pace - wall())

    def _on_pace(self) -> None:
        while_up(self, self._pace)

    def _pace(self) -> None:
        if self.pace_timer is not None:
            self.destroy_timer(self.pace_timer)
            self.pace_timer = None
        self._try_advance()

    def _command_of(self, vehicle: str, k: int) -> tuple[np.ndarray, int]:
        """Command applied to ``vehicle`` at step k and its source: 0 fresh, 1 held last one, 2 straight
        (core ``CommandInbox.take``: lockstep the command made for step k, realtime the newest accepted; the
        hold, core ``CommandHold``, counts ``command_hold_s`` from the step the last fresh one was applied at)."""
        cmd, source = self.inbox.take(vehicle, k)
        change = "" if self.lockstep else self.silence.applied(vehicle, source)
        if change == "back":
            self.log.info(f"t = {k * self.dt:.1f} s: commands from {vehicle} are back")
        elif change == "straight":
            self.log.warning(f"t = {k * self.dt:.1f} s: no command from {vehicle} for more than "
                             f"{self.p.command_hold_s:g} s; flying it straight")
        return cmd, source

    def _advance(self) -> None:
        k = self.truth.k
        if self.phase != "running" or k >= self.steps:
            return
        self.latency.applied(k, wall())  # commands of step k arriving from now on missed it
        cmd = np.empty((len(self.all_names), 2))
        for i, n in enumerate(self.names):
            cmd[i], self.cmd_source[k, i] = self._command_of(n, k)
            if self.cmd_source[k, i] == FRESH:
                self.cmd_stamp[k, i] = self.inbox.last_stamp[n]
        uncommanded(self.sc, self.truth.t, cmd, self.truth.states)  # intruders, failed followers (as in-process)
        self.commands[k] = cmd
        try:
            self.truth.step(cmd)
        except TruthError as exc:
            self._fail(exc)
            return
        self._publish_step()

    def _fail(self, exc: TruthError) -> None:
        """The truth cannot go on: one line, no more steps, exit 1 (the launcher stops the other nodes)."""
        self.phase = "failed"
        if self.rt_timer is not None:
            self.rt_timer.cancel()
        self.log.error(f"{FLIGHT_FAILED}{exc}")
        self.done.set_result(1)

    def _advance_realtime(self) -> None:
        while_up(self, self._advance)

    # --- outputs -------------------------------------------------------------------------------------
    def _publish_step(self) -> None:
        k = self.truth.k
        self.states[k] = self.truth.states
        clock = convert.clock_cdr(k, self.dt)  # raw CDR: 5x cheaper than rclpy messages (interfaces.step_cdr)
        poses = self.truth.poses()  # None for the point mass: its messages are the ground track only
        msgs = [convert.truth_cdr(n, k, self.dt, self.truth.states[i], None if poses is None else poses[i])
                for i, n in enumerate(self.all_names)]
        self.t_step = wall()  # P(k): the truth of step k leaves now (messages built before, not timed)
        self.latency.published(k, self.t_step)
        self.pub_clock.publish(clock)
        for n, m in zip(self.all_names, msgs):
            self.pub_truth[n].publish(m)
        if k % 10 == 0 or k == self.steps:
            self._publish_diag(OK if not self.silence.vehicles else WARN, "running" if k < self.steps else "done")
        if k >= self.steps:
            self._finish()

    def _publish_diag(self, level: bytes, message: str) -> None:
        k = self.truth.k
        held = int((self.cmd_source[:k] == 1).sum())
        straight = int((self.cmd_source[:k] == 2).sum())
        vals = {"ready": self._connected(), "step": k, "t_s": k * self.dt, "timing": self.p.timing,
                "held_commands": held, "straight_commands": straight, "rejected_inputs": self.rejected,
                "rejected_diagnostics": self.diag_refused,
                "silent_vehicles": ",".join(sorted(self.silence.vehicles)),
                **{f"refused_commands_{n}": sum(r.values()) for n, r in self.inbox.refused.items() if r},
                **{f"command_writers_{n}": w.most for n, w in self.writers.items() if w.most > 1},
                **{f"refused_commands_{n}_{why}": c for n, r in self.inbox.refused.items() for why, c in sorted(r.items())},
                **self._latency_values()}
        self.pub_diag.publish(diagnostic(k, self.dt, [status(self.get_fully_qualified_name(), "simulator",
                                                             level if not straight else ERROR, message, vals)]))

    def _latency_values(self) -> dict[str, float | int]:
        """Per vehicle latency p50 / p99 / max [ms] and missed deadlines (late, missing) so far (/diagnostics)."""
        vals: dict[str, float | int] = {"deadline_ms": self.latency.deadline_s * 1e3}
        for n, s in self.latency.summary()["vehicles"].items():
            for key in ("latency_p50_ms", "latency_p99_ms", "latency_max_ms"):
                if s[key] is not None:
                    vals[f"{key}_{n}"] = s[key]
            for key in ("missed_deadlines", "late_commands", "missing_commands"):
                vals[f"{key}_{n}"] = s[key]
        return vals

    def _finish(self) -> None:
        run_wall = wall() - self.run_wall
        self.log.info(f"done: {self.steps} steps ({self.steps * self.dt:g} s simulated) in {run_wall:.2f} s")
        if self.p.report_path:
            path = Path(self.p.report_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp.npz")
            np.savez(tmp, names=np.array(self.all_names), dt=self.dt, states=self.states, commands=self.commands,
                     command_source=self.cmd_source, wall_time_s=run_wall, timing=self.p.timing,
                     scenario=self.sc.name, rejected=self.rejected,
                     refused_commands=json.dumps({n: r for n, r in self.inbox.refused.items() if r}),
                     command_stamp=self.cmd_stamp, latency=json.dumps(self.latency.summary()),
                     command_writers=json.dumps({n: w.most for n, w in self.writers.items()}),
                     run_start_wall_s=self.run_wall,  # time.monotonic() at step 0: the times below are after it
                     step_publish_wall_s=self.latency.publish_s - self.run_wall,
                     step_applied_wall_s=self.latency.applied_s - self.run_wall,
                     command_arrival_wall_s=self.latency.arrival_s - self.run_wall,
                     command_status=self.latency.status())
            tmp.replace(path)
        if self.rt_timer is not None:
            self.rt_timer.cancel()
        # leave time for the last messages to reach recorders, then stop spinning
        self.create_timer(0.5, lambda: None if self.done.done() else self.done.set_result(0))


def _fly(node: SimulatorNode) -> int:
    """Spin until the run is over; the simulator's exit status (non-zero: the run failed)."""
    if node.p.executor == "events":
        spin_events(node, node.done)
    else:
        rclpy.spin_until_future_complete(node, node.done)
    return int(node.done.result() or 0) if node.done.done() else 0


def main(args: list[str] | None = None) -> None:
    run_node("simulator", SimulatorNode, args, spin=_fly)


if __name__ == "__main__":
    main()
