"""Recorder node: every topic of a run (or a chosen set) into a rosbag2 bag, CDR bytes as received.

Topics are discovered while recording (a new publisher's topic is subscribed within one discovery
period), each with a QoS that matches all its publishers (RELIABLE when they are) and a deep
history; the offered QoS of every publisher goes into metadata.yaml. SIGINT or SIGTERM stops
taking new samples only after the queues are drained, then closes the bag so that it is readable.
Every 0.5 s it reports on /diagnostics (status '/recorder', key 'subscribed' = every wanted topic
that has a publisher is subscribed and matched; key 'ready' instead with -p announce_ready:=true,
so that a lockstep start can wait for it).

    scripts/run_node.sh recorder --ros-args -p path:=runs/paper_nmpcf [-p storage:=sqlite3]
        [-p topics:="['/leader/truth/odom', '/clock']"] [-p overwrite:=true]
"""

from __future__ import annotations

import importlib
import signal
import sys
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from ..bag.errors import BagError
from ..bag.rosqos import subscription_qos, to_bag_qos
from ..bag.sink import STORAGES, BagSink
from . import qos, topics
from .common import OK, READY_KEY, diagnostic, status

__all__ = ["RecorderNode", "main", "message_class"]

DEFAULT_EXCLUDE = [""]


def message_class(msgtype: str) -> Any:
    """The rclpy message class of 'pkg/msg/Name' (ImportError/AttributeError when not installed)."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _scenario_topics(sink: BagSink, data: bytes) -> tuple[str, ...]:
    """Truth and commands of every vehicle, sensors of every follower, of the scenario in a /scenario
    message: what ``ready`` waits for besides what it has seen (an unreadable scenario: nothing)."""
    import yaml

    try:
        doc = yaml.safe_load(sink.typestore.deserialize_cdr(data, "std_msgs/msg/String").data)
        leader = str(doc.get("leader", {}).get("name", "leader"))
        followers = [str(f) for f in doc.get("followers", {})]
    except Exception:  # not our scenario format: readiness stays generic
        return ()
    out = [topics.truth(v) for v in [leader, *followers]] + [topics.cmd_accel(v) for v in [leader, *followers]]
    out += [topics.nav(f) for f in followers] + [topics.polar(f) for f in followers]
    return tuple(out)


class RecorderNode(Node):
    """Subscribes to the selected topics as they appear and writes what arrives to a ``BagSink``."""

    def __init__(self) -> None:
        super().__init__("recorder")
        path = self.declare_parameter("path", "").value
        storage = self.declare_parameter("storage", "mcap").value
        self.selected = [t for t in self.declare_parameter("topics", Parameter.Type.STRING_ARRAY).value or [] if t]
        self.exclude = set(self.declare_parameter("exclude", DEFAULT_EXCLUDE).value or [])
        overwrite = bool(self.declare_parameter("overwrite", False).value)
        self.depth = int(self.declare_parameter("depth", 1000).value)
        period = float(self.declare_parameter("discovery_period_s", 0.1).value)
        stamp = self.declare_parameter("timestamp", "receive").value
        # key of the readiness value in its /diagnostics status: READY_KEY makes a lockstep start wait for it
        # (simulator wait_for); off by default, where launchers count every ready status as one of theirs
        self._ready_key = READY_KEY if self.declare_parameter("announce_ready", False).value else "subscribed"
        if not path:
            raise BagError("recorder: parameter 'path' is empty: give -p path:=FOLDER for the new bag")
        if storage not in STORAGES:
            msg = f"recorder: parameter 'storage' = {storage!r}: must be one of {', '.join(STORAGES)}"
            raise BagError(msg)
        if stamp not in ("receive", "publish"):
            msg = f"recorder: parameter 'timestamp' = {stamp!r}: must be receive or publish"
            raise BagError(msg)
        self._stamp_key = "received_timestamp" if stamp == "receive" else "source_timestamp"
        if self.depth < 1 or period <= 0:
            raise BagError("recorder: parameters 'depth' must be >= 1 and 'discovery_period_s' > 0")
        self.sink = BagSink(path, storage, overwrite)
        self._subs: dict[str, Any] = {}
        self._gids: dict[str, set[Any]] = {}
        self._warned: set[str] = set()
        self._expected: tuple[str, ...] = ()  # from /scenario: topics every formation run has
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        self.discover()
        self.timer = self.create_timer(period, self.discover)
        self.diag_timer = self.create_timer(0.5, self.publish_status)
        what = ", ".join(self.selected) if self.selected else "all topics"
        self.get_logger().info(f"recording {what} to {path} ({storage})")

    def _wanted(self, topic: str) -> bool:
        if self.selected:
            return topic in self.selected
        return topic not in self.exclude

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher; note the QoS of new publishers."""
        for topic, types in self.get_topic_names_and_types():
            if not self._wanted(topic):
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            if topic in self._subs:
                for p in pubs:
                    gid = bytes(p.endpoint_gid)
                    if gid not in self._gids[topic]:
                        self._gids[topic].add(gid)
                        self.sink.add_offered_qos(topic, to_bag_qos(p.qos_profile))
                continue
            msgtype = types[0]
            if len(types) > 1:
                self._warn_once(topic, f"topic {topic} has several types {types}: recording {msgtype}")
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                self._warn_once(topic, f"topic {topic}: type {msgtype} is not installed here: not recorded")
                continue
            offered = [to_bag_qos(p.qos_profile) for p in pubs if p.topic_type == msgtype]
            rihs = str(pubs[0].topic_type_hash) if pubs[0].topic_type_hash is not None else ""
            self.sink.add_topic(topic, msgtype, offered, rihs)
            self._gids[topic] = {bytes(p.endpoint_gid) for p in pubs}
            self._subs[topic] = self.create_subscription(
                cls, topic, lambda data, info, t=topic: self._on_message(t, data, info),
                subscription_qos(offered, self.depth), raw=True)
            self.get_logger().debug(f"recording {topic} [{msgtype}]")

    def ready(self) -> bool:
        """Every wanted topic that has a publisher is subscribed and matched, and once a /scenario arrived
        also every truth, command and sensor topic of its vehicles (the lockstep start may go)."""
        if self.selected and any(t not in self._subs for t in self.selected):
            return False
        if any(t not in self._subs for t in self._expected if self._wanted(t)):
            return False
        for topic, _ in self.get_topic_names_and_types():
            if self._wanted(topic) and self.count_publishers(topic) > 0:
                sub = self._subs.get(topic)
                if sub is None and topic not in self._warned:
                    return False
                if sub is not None and sub.get_publisher_count() == 0:
                    return False
        return True

    def publish_status(self) -> None:
        """/diagnostics status '<fqn>' with ready, topics and messages (the run launcher may wait for it)."""
        n = sum(self.sink.counts.values())
        st = status(self.get_fully_qualified_name(), "recorder", OK, f"recording {len(self._subs)} topics",
                    {self._ready_key: self.ready(), "topics": len(self._subs), "messages": n, "path": str(self.sink.path)})
        self.pub_diag.publish(diagnostic(-1, 1.0, [st]))

    def _on_message(self, topic: str, data: bytes, info: dict[str, int]) -> None:
        """Bag time = when the middleware received the sample (or when it was published), not when the
        executor got round to it: across topics that keeps the causal order of a lockstep run."""
        ts = int(info.get(self._stamp_key, 0) or 0) if isinstance(info, dict) else 0
        self.sink.write(topic, ts if ts > 0 else time.time_ns(), data)
        if topic == topics.SCENARIO and not self._expected:
            self._expected = _scenario_topics(self.sink, data)

    def close(self) -> None:
        self.sink.close()
        n = sum(self.sink.counts.values())
        self.get_logger().info(f"wrote {n} messages on {len(self.sink.counts)} topics to {self.sink.path}")


def main(args: list[str] | None = None) -> None:
    """Entry point ``recorder``: record until SIGINT/SIGTERM, drain, close the bag."""
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl refuses the command line (RCLError): one line, not a traceback
        print(f"recorder: bad ROS arguments: {str(exc).splitlines()[0]}", file=sys.stderr)
        sys.exit(2)
    stop = {"signal": 0}

    def on_signal(signum: int, _frame: Any) -> None:
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node: RecorderNode | None = None
    code = 0
    try:
        node = RecorderNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop["signal"] and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        # drain: take whatever the middleware still holds, until nothing arrived for 0.2 s
        before, idle_since = -1, time.monotonic()
        while rclpy.ok() and time.monotonic() - idle_since < 0.2:
            executor.spin_once(timeout_sec=0.02)
            n = sum(node.sink.counts.values())
            if n != before:
                before, idle_since = n, time.monotonic()
    except BagError as exc:
        print(f"recorder: {exc}" if not str(exc).startswith("recorder:") else str(exc), file=sys.stderr)
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.close()
            except BagError as exc:
                print(f"recorder: {exc}", file=sys.stderr)
                code = 1
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)


if __name__ == "__main__":
    main()
