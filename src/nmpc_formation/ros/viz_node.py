"""Viz node: the live view of a run for RViz and Foxglove (``run_formation.sh --viz``; docs/live_view.md).

It only listens to what the system already publishes - every vehicle's truth, the followers' plans (their
intents, read raw), ``/diagnostics`` (read raw) - with best-effort readers, so that no guidance writer ever
waits for it. The readers sit on a second node, ``/viz_readers``, that is never spun: a 0.1 s timer takes what
they hold, so the executor does not wake for every message (one paper run: about 3 s of CPU instead of 9.4 s).
It publishes:

- per complete truth step k: ``/viz/<F>/output_error`` (rho_d - rho, theta_d - theta, slot error) and, per
  follower status, ``/viz/<F>/leader_accel_estimate`` (what the follower estimates the leader's a_T, a_N to be);
- at ``rate_hz`` (wall): ``/viz/markers`` (visualization_msgs/MarkerArray: vehicles, slots labelled with their
  follower, R_c circles, predicted paths, radio links by colour), ``/viz/<v>/path`` (nav_msgs/Path: the
  trail, one pose every ``trail_every`` steps) and ``/tf`` (world -> <v>/base_link; only where tf2_msgs is
  installed: there is no PyPI wheel of it, so not in this project's .venv);
- with ``foxglove: true``, the same scene on the Foxglove WebSocket protocol (``interfaces.foxglove_scene``).

The scene is computed by core ``scene`` from arrays; messages are built by ``interfaces.scene_msgs``.
"""

from __future__ import annotations

import importlib
import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from numpy.typing import NDArray
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from ..core.errors import FormationError, MeasurementError
from ..core.scene import build_scene, output_errors, parse_link
from ..interfaces import scene_msgs, topics
from ..interfaces.diagnostics_cdr import statuses_from_cdr
from ..interfaces.rclpy_adapter import RCLPY
from . import convert, qos
from .common import OK, WARN, LogThrottle, diagnostic, status
from .params import read_viz
from .run import run_node

__all__ = ["VizNode", "main", "HISTORY_STEPS", "POLL_S"]

POLL_S = 0.1
"""The readers are emptied every this many wall seconds (they keep interfaces.qos.VIZ_READER's depth, 500: a
lockstep run flies up to ~150 steps/s)."""

HISTORY_STEPS = 200
"""Complete truth steps kept (a plan is drawn from its follower's true state at the plan's step)."""

_DIAG_KEYS = ("active_mode", "link", "mode", "est_leader_a_T_mps2", "est_leader_a_N_mps2", "step")


def _tf_class() -> Any | None:
    """tf2_msgs/TFMessage's rclpy class, or None when tf2_msgs is not installed."""
    try:
        return importlib.import_module("tf2_msgs.msg").TFMessage
    except ImportError:
        return None


class VizNode(Node):
    def __init__(self) -> None:
        # no parameter services and no default QoS-event handlers: every entity is walked at every executor wake-up
        super().__init__("viz", start_parameter_services=False)
        p = self.p = read_viz(self)
        sc = self.sc = p.scenario
        self.dt = sc.controller.dt
        self.names = sc.all_names  # the team, then any intruders (their truth shown, another colour)
        self.followers = tuple(f.name for f in sc.followers)
        self.horizon = sc.controller.horizon
        self.partial: dict[int, tuple[NDArray[np.float64], set[int]]] = {}
        self.history: dict[int, NDArray[np.float64]] = {}
        self.newest = -1
        self.shown = -1
        self.trails = [bytearray() for _ in self.names]  # serialized PoseStamped, appended (scene_msgs.pose_cdr)
        self.trail_t = -1
        self.plans: dict[str, bytes] = {}  # the newest intent's CDR per follower, decoded only when drawn
        self.status: dict[str, dict[str, str]] = {}
        self.scenes = 0
        self.cpu0 = time.process_time()
        self.refused = 0
        self.log_throttle = LogThrottle(5.0)
        # the readers live on a node that is never spun: the poll timer takes what they hold, so the executor
        # does not wake for each of the ~8 messages a step sends (that cost 2-3 s of CPU per 60 s flown)
        self.inputs = Node("viz_readers", context=self.context, start_parameter_services=False, enable_rosout=False,
                           use_global_arguments=False)
        self.readers: list[tuple[Any, Any]] = []
        ns = self.get_namespace()

        def team(name: str) -> str:  # the readers' node ignores remaps (__ns): the team's names, resolved
            return topics.in_team(ns, name)

        def rel(name: str) -> str:  # what this node publishes: relative to its namespace (the team's)
            return topics.relative(name)

        self.subs = [self._sub(Odometry, team(topics.truth(n)), lambda m, i=i: self._on_truth(i, m), qos.VIZ_READER)
                     for i, n in enumerate(self.names)]
        # the followers' plans (publish_plan, set by --viz): the intent's content, also without radio
        self.sub_intents = [self._sub(MultiDOFJointTrajectory, team(topics.plan(f)),
                                      lambda m, f=f: self._on_intent(f, m), qos.VIZ_READER, raw=True)
                            for f in self.followers]
        self.status_names = {topics.in_team(ns, f"/{f}/follower"): f for f in self.followers}  # its team's
        # ready only once the simulator's status came in on a reader made after the truth readers: the simulator's
        # participant then knows them too, and its truth reaches them (the recorder's proof, core.recording; a
        # publisher count above 0 is a graph fact that came 0.9 s before the first truth in one CI run)
        self.simulator = topics.in_team(ns, "/simulator")
        self.simulator_heard = False
        self.diag_names = {*self.status_names, self.simulator}
        self.sub_diag = self._sub(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.VIZ_READER, raw=True)
        self.pub_markers = self._pub(MarkerArray, rel(topics.VIZ_MARKERS), qos.VIZ)
        self.pub_paths = [self._pub(Path, rel(topics.viz_path(n)), qos.VIZ) for n in self.names]
        self.pub_err = {f: self._pub(Vector3Stamped, rel(topics.viz_output_error(f)), qos.VIZ)
                        for f in self.followers}
        self.pub_est = {f: self._pub(AccelStamped, rel(topics.viz_leader_estimate(f)), qos.VIZ)
                        for f in self.followers}
        self.pub_diag = self._pub(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        tf_cls = _tf_class() if p.tf else None
        self.pub_tf = self._pub(tf_cls, topics.TF, qos.TF) if tf_cls is not None else None
        if p.tf and tf_cls is None:
            self.get_logger().info("tf2_msgs is not installed (no ros-jazzy-tf2-msgs wheel on PyPI): /tf is not "
                                   "published; every marker and path is in the 'world' frame")
        self.fox = None
        if p.foxglove:
            self.fox = self._start_foxglove()
            self.sub_lead = self._sub(AccelStamped, team(topics.cmd_accel(self.names[0])), self._on_lead_cmd,
                                      qos.VIZ_READER)
        self.poll = self.create_timer(POLL_S, self._drain)
        self.timer = self.create_timer(1.0 / p.rate_hz, self._on_timer)
        self.diag_timer = self.create_timer(0.5, self._publish_diag)

    def _sub(self, msg_type: Any, topic: str, callback: Any, qos_profile: Any, raw: bool = False) -> Any:
        """A reader on the unspun ``inputs`` node; ``_drain`` hands what it holds to ``callback``."""
        sub = self.inputs.create_subscription(msg_type, topic, callback, qos_profile, raw=raw,
                                              event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.readers.append((sub, callback))
        return sub

    def _drain(self) -> None:
        """Take every message the readers hold (truth first), oldest first, and handle it."""
        for sub, callback in self.readers:
            while True:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is None:
                    break
                callback(got[0])

    def _pub(self, msg_type: Any, topic: str, qos_profile: Any) -> Any:
        return self.create_publisher(msg_type, topic, qos_profile,
                                     event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))

    def _start_foxglove(self) -> Any:
        try:
            from ..interfaces.foxglove_scene import FoxgloveScene
        except ImportError as exc:
            msg = f"foxglove: the foxglove-sdk package is not installed ({exc}); pip install -r requirements.txt"
            raise FormationError(msg) from None
        try:
            fox = FoxgloveScene(self.p.foxglove_host, self.p.foxglove_port, self.followers, self.names[0], self.dt)
        except RuntimeError as exc:  # the SDK's FoxgloveError, e.g. "Failed to bind port: Address already in use"
            msg = (f"foxglove: cannot serve on {self.p.foxglove_host}:{self.p.foxglove_port} ({exc}); "
                   "choose another -p foxglove_port:=N (0: any free port)")
            raise FormationError(msg) from None
        self.get_logger().info(f"Foxglove WebSocket server on ws://{self.p.foxglove_host}:{fox.port}")
        return fox

    # --- inputs --------------------------------------------------------------------------------------
    def _refuse(self, what: str, exc: Exception) -> None:
        self.refused += 1
        if self.log_throttle.due(what):
            self.get_logger().warning(f"refused {what} ({self.refused} so far): {exc}")

    def _on_truth(self, i: int, msg: Odometry) -> None:
        try:
            k, state = convert.truth_from_msg(msg, self.names[i], self.dt, self.sc.truth.model != "point_mass")
        except MeasurementError as exc:
            self._refuse(f"truth of {self.names[i]}", exc)
            return
        if k <= self.newest:
            return
        states, seen = self.partial.setdefault(k, (np.full((len(self.names), 4), np.nan), set()))
        states[i] = state
        seen.add(i)
        if len(seen) == len(self.names):
            self._complete(k, states)

    def _complete(self, k: int, states: NDArray[np.float64]) -> None:
        """Every vehicle's truth of step k is in: keep it, extend the trails, publish the output errors."""
        for old in [j for j in self.partial if j <= k]:
            del self.partial[old]
        self.newest = k
        self.history[k] = states
        for old in [j for j in self.history if j < k - HISTORY_STEPS]:
            del self.history[old]
        if k % self.p.trail_every == 0:
            self.trail_t = k * convert.dt_ns(self.dt)
            for i, trail in enumerate(self.trails):
                trail += scene_msgs.pose_cdr(self.trail_t, states[i, 0], states[i, 1], states[i, 3])
        slots = self.sc.mission_at(k * self.dt).slots
        errors = output_errors(states, slots, self.followers)
        for j, f in enumerate(self.followers):
            self.pub_err[f].publish(scene_msgs.output_error_to_msg(RCLPY, k, self.dt, errors[j]))
            if self.fox is not None:
                self.fox.publish_output_error(f, k, errors[j])

    def _on_intent(self, follower: str, data: bytes) -> None:
        self.plans[follower] = data  # (the writer sends them in step order: the newest is the last)

    def _plan(self, follower: str) -> tuple[int, NDArray[np.float64]] | None:
        """(step, planned accelerations (n, 2)) of the follower's newest intent, None when refused or none."""
        data = self.plans.get(follower)
        if data is None:
            return None
        try:
            k, intent = convert.intent_from_cdr(data, follower, self.dt, math.inf, self.horizon)
        except MeasurementError as exc:
            del self.plans[follower]
            self._refuse(f"intent of {follower}", exc)
            return None
        return k, intent.accel

    def _on_diag(self, data: bytes) -> None:
        try:
            _, statuses = statuses_from_cdr(data, self.diag_names)
        except ValueError as exc:
            self._refuse("/diagnostics", exc)
            return
        for name, values in statuses:
            if name == self.simulator:
                self.simulator_heard = True
                continue
            f = self.status_names[name]
            vals = {key: v for key, v in values.items() if key in _DIAG_KEYS}
            self.status[f] = vals
            try:
                k = int(vals.get("step", "-1"))
                a_t, a_n = float(vals["est_leader_a_T_mps2"]), float(vals["est_leader_a_N_mps2"])
            except (KeyError, ValueError):
                continue  # no solve yet (step -1), or a status without the estimate
            if k < 0:
                continue
            self.pub_est[f].publish(scene_msgs.estimate_to_msg(RCLPY, self.names[0], k, self.dt, a_t, a_n))
            if self.fox is not None:
                self.fox.publish_accel(topics.viz_leader_estimate(f), topics.body_frame(self.names[0]), k, a_t, a_n)
                self.fox.publish_status(k, name, vals)

    def _on_lead_cmd(self, msg: AccelStamped) -> None:
        try:
            k, a = convert.accel_from_msg(msg, self.names[0], self.dt)
        except MeasurementError as exc:
            self._refuse("leader cmd_accel", exc)
            return
        if self.fox is not None:
            self.fox.publish_accel(topics.cmd_accel(self.names[0]), topics.body_frame(self.names[0]), k,
                                   float(a[0]), float(a[1]))

    # --- the scene -----------------------------------------------------------------------------------
    def scene(self) -> Any:
        """The core Scene of the newest complete step (None before the first)."""
        k = self.newest
        if k < 0:
            return None
        plans = {}
        for f in list(self.plans):
            plan = self._plan(f)
            start = None if plan is None else self.history.get(plan[0])
            if plan is not None and start is not None:
                plans[f] = (start[self.names.index(f)], plan[1])
        links = {}
        for f in self.followers:
            link = self.status.get(f, {}).get("link")
            if link is not None:
                links[f] = parse_link(link, [n for n in self.sc.names if n != f])  # the team's radio only
        modes = {f: s.get("active_mode", "") for f, s in self.status.items()}
        return build_scene(k, self.dt, self.names, self.history[k], self.sc.mission_at(k * self.dt).slots,
                           self.p.collision_radius_m, plans=plans, links=links, modes=modes,
                           intruders=tuple(x.name for x in self.sc.intruders))

    def _on_timer(self) -> None:
        if self.newest <= self.shown:
            return
        scene = self.scene()
        self.shown = scene.k
        self.pub_markers.publish(scene_msgs.markers_to_msg(RCLPY, scene, self.dt))
        for i, pub in enumerate(self.pub_paths):
            if self.trails[i]:  # raw CDR: the trail is never converted from Python messages again
                pub.publish(scene_msgs.path_cdr(self.trail_t, bytes(self.trails[i]), len(self.trails[i]) // 80))
        if self.pub_tf is not None:
            self.pub_tf.publish(scene_msgs.tf_to_msg(RCLPY, scene, self.dt))
        if self.fox is not None:
            self.fox.publish_scene(scene)
        self.scenes += 1

    def _publish_diag(self) -> None:
        ready = self.simulator_heard and all(s.get_publisher_count() > 0 for s in self.subs)
        vals: dict[str, Any] = {"ready": ready, "step": self.newest, "scenes": self.scenes, "refused": self.refused,
                                "tf": self.pub_tf is not None, "cpu_s": time.process_time() - self.cpu0}
        if self.fox is not None:
            vals["foxglove_port"] = self.fox.port
        self.pub_diag.publish(diagnostic(self.newest, self.dt, [status(
            self.get_fully_qualified_name(), "viz", OK if ready else WARN,
            f"step {self.newest}, {self.scenes} scenes", vals)]))

    def close(self) -> None:
        """Say what the view cost (CPU seconds of this process), stop the Foxglove server, drop the readers."""
        self.inputs.destroy_node()
        self.get_logger().info(f"{self.scenes} scenes of {self.newest + 1} steps, "
                               f"{time.process_time() - self.cpu0:.2f} s CPU")
        if self.fox is not None:
            self.fox.close()
            self.fox = None


def main(args: list[str] | None = None) -> None:
    run_node("viz", VizNode, args, at_exit=VizNode.close)


if __name__ == "__main__":
    main()
