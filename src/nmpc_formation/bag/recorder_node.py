"""Recorder node: every topic of a run (or a chosen set) into a rosbag2 bag, CDR bytes as received.

Topics are discovered while recording (a new publisher's topic is subscribed within one discovery
period), each with a QoS that matches all its publishers (RELIABLE when they are) and a deep
history; the offered QoS of every publisher goes into metadata.yaml. SIGINT or SIGTERM stops
taking new samples only after the queues are drained, then closes the bag so that it is readable.
Every 0.5 s it reports on /diagnostics (status '/recorder', key 'subscribed' = every wanted topic
that has a publisher is subscribed and matched; key 'ready' instead with -p announce_ready:=true,
so that a lockstep start can wait for it). Every flush_period_s (0.5 s) what was written is flushed, so
a SIGKILL loses at most that (``formation-bag reindex`` makes the rest readable); max_bag_duration_s /
max_bag_size_mib split the bag into several data files; compression:=zstd compresses it (``bag.sink``).

    scripts/run_node.sh recorder --ros-args -p path:=runs/paper_nmpcf [-p storage:=sqlite3]
        [-p topics:="['/leader/truth/odom', '/clock']"] [-p overwrite:=true] [-p compression:=zstd]
        [-p max_bag_duration_s:=60.0] [-p max_bag_size_mib:=100.0] [-p flush_period_s:=0.5]
"""

from __future__ import annotations

import signal
import sys
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ..interfaces import codec, qos, topics
from ..interfaces.codec import READY_KEY
from ..interfaces.qos import subscription_spec
from ..interfaces.rclpy_adapter import RCLPY, message_class, qos_profile, qos_spec
from ..interfaces.rosbags_adapter import bag_qos
from .errors import BagError
from .recorder_params import RecorderParams, read_recorder_params
from .sink import BagSink

__all__ = ["RecorderNode", "RecorderParams", "read_recorder_params", "main"]

def _scenario_topics(sink: BagSink, data: bytes) -> tuple[str, ...]:
    """Truth and commands of every vehicle, sensors of every follower, of the scenario in a /scenario
    message, and the truth of every intruder (no command: no node flies one): what ``ready`` waits for besides
    what it has seen (an unreadable scenario: nothing)."""
    import yaml

    try:
        msg: Any = sink.typestore.deserialize_cdr(data, "std_msgs/msg/String")
        doc = yaml.safe_load(msg.data)
        leader = str(doc.get("leader", {}).get("name", "leader"))
        followers = [str(f) for f in doc.get("followers", {})]
        intruders = [str(x) for x in (doc.get("intruders") or {})]
    except Exception:  # not our scenario format: readiness stays generic
        return ()
    out = [topics.truth(v) for v in [leader, *followers]] + [topics.cmd_accel(v) for v in [leader, *followers]]
    out += [topics.nav(f) for f in followers] + [topics.polar(f) for f in followers]
    out += [topics.truth(x) for x in intruders]
    return tuple(out)


class RecorderNode(Node):
    """Subscribes to the selected topics as they appear and writes what arrives to a ``BagSink``."""

    def __init__(self) -> None:
        super().__init__("recorder")
        p = read_recorder_params(self)
        path, storage, overwrite, period = p.path, p.storage, p.overwrite, p.discovery_period_s
        self.selected, self.exclude, self.depth = list(p.topics), set(p.exclude), p.depth
        self._stamp_key = "received_timestamp" if p.timestamp == "receive" else "source_timestamp"
        # key of the readiness value in its /diagnostics status: READY_KEY makes a lockstep start wait for it
        # (simulator wait_for); off by default, where launchers count every ready status as one of theirs
        self._ready_key = READY_KEY if p.announce_ready else "subscribed"
        try:
            self.sink = BagSink(path, storage, overwrite, options=p.writing)
        except BagError as exc:  # name the parameter: "recorder: parameter 'path' = '...': exists already; ..."
            why = str(exc).split(": ", 1)[1] if str(exc).startswith("bag ") else str(exc)
            raise BagError(f"recorder: parameter 'path' = {path!r}: {why}") from None
        self._subs: dict[str, Any] = {}
        self._gids: dict[str, set[Any]] = {}
        self._warned: set[str] = set()
        self._expected: tuple[str, ...] = ()  # from /scenario: topics every formation run has
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos_profile(qos.DIAGNOSTICS))
        self.discover()
        self.timer = self.create_timer(period, self.discover)
        self.diag_timer = self.create_timer(0.5, self.publish_status)
        # bounded loss: the sink flushes on writes when due; this timer covers a quiet spell after the last write
        if p.writing.flush_period_s > 0:
            self.flush_timer = self.create_timer(p.writing.flush_period_s, self.sink.flush)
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
                        if not self.sink.offers(topic, bag_qos(qos_spec(p.qos_profile))):
                            self._warn_once(f"qos {topic}", f"topic {topic}: a later publisher offers another QoS "
                                            "than the bag records (offered_qos_profiles are those of the "
                                            "publishers when the topic was first recorded, as rosbag2 does)")
                continue
            msgtype = types[0]
            if len(types) > 1:
                self._warn_once(topic, f"topic {topic} has several types {types}: recording {msgtype}")
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                self._warn_once(topic, f"topic {topic}: type {msgtype} is not installed here: not recorded")
                continue
            offered = [qos_spec(p.qos_profile) for p in pubs if p.topic_type == msgtype]
            rihs = str(pubs[0].topic_type_hash) if pubs[0].topic_type_hash is not None else ""
            self.sink.add_topic(topic, msgtype, [bag_qos(q) for q in offered], rihs)
            self._gids[topic] = {bytes(p.endpoint_gid) for p in pubs}
            self._subs[topic] = self.create_subscription(
                cls, topic, lambda data, info, t=topic: self._on_message(t, data, info),
                qos_profile(subscription_spec(offered, self.depth)), raw=True)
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
        st = codec.status(RCLPY, self.get_fully_qualified_name(), "recorder", DiagnosticStatus.OK,
                          f"recording {len(self._subs)} topics",
                          {self._ready_key: self.ready(), "topics": len(self._subs), "messages": n,
                           "path": str(self.sink.path)})
        self.pub_diag.publish(codec.diagnostic(RCLPY, -1, 1.0, [st]))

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
        self.get_logger().info(f"wrote {n} messages on {len(self.sink.counts)} topics to {self.sink.path} "
                               f"({len(self.sink.files)} data file{'s' if len(self.sink.files) != 1 else ''})")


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
