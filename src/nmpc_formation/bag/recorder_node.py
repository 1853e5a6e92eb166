"""Recorder node: every topic of a run (or a chosen set) into a rosbag2 bag, CDR bytes as received.

Topics are discovered while recording (a new publisher's topic is subscribed within one discovery
period), each with a QoS that matches all its publishers (RELIABLE when they are) and a deep
history; the offered QoS of every publisher goes into metadata.yaml. SIGINT or SIGTERM stops
taking new samples only after the queues are drained, then closes the bag so that it is readable.
Every 0.5 s it reports on /diagnostics (status '/recorder', key 'subscribed' = every wanted topic
that has a publisher is subscribed and matched, on the writers' side too (``core.recording.WriterProof``: every
writer's node heard on a reader made after the others); key 'ready' instead with -p announce_ready:=true, so that a
lockstep start can wait for it; 'readers' = its own side of that, 'unproven' = the writers' nodes it still waits
for; 'missed' = the messages it can prove it did not get, from the writers' sequence numbers, also in metadata.yaml's
custom_data and said when it closes). Every flush_period_s (0.5 s) what was written is flushed, so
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

from ..core.recording import MISSED_KEY, MISSED_TOPICS_KEY, SequenceGaps, WriterProof, format_missed
from ..interfaces import codec, qos, topics
from ..interfaces.codec import READY_KEY
from ..interfaces.diagnostics_cdr import statuses_from_cdr
from ..interfaces.qos import subscription_spec
from ..interfaces.rclpy_adapter import RCLPY, message_class, qos_profile, qos_spec, sequence_number
from ..interfaces.rosbags_adapter import bag_qos
from .errors import BagError
from .recorder_params import RecorderParams, read_recorder_params
from .sink import BagSink

__all__ = ["RecorderNode", "RecorderParams", "read_recorder_params", "main", "MISSED_KEY", "MISSED_TOPICS_KEY"]


def _scenario_topics(sink: BagSink, data: bytes, team: str = "") -> tuple[str, ...]:
    """Truth and commands of every vehicle, sensors of every follower, of the scenario in a /scenario
    message, and the truth of every intruder (no command: no node flies one), of namespace ``team`` ('' = root): what
    ``ready`` waits for besides what it has seen (an unreadable scenario: nothing)."""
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
    return tuple(team + t for t in out)


def _scenario_nodes(sink: BagSink, data: bytes, team: str = "") -> tuple[str, ...]:
    """The run's own nodes (fully qualified names) of the scenario in a /scenario message: the simulator, the leader,
    the sensor emulator and every follower, of namespace ``team`` ('' = root; unreadable: none)."""
    import yaml

    try:
        msg: Any = sink.typestore.deserialize_cdr(data, "std_msgs/msg/String")
        followers = tuple(str(f) for f in yaml.safe_load(msg.data).get("followers", {}))
    except Exception:  # not our scenario format: only the nodes that speak are waited for
        return ()
    return topics.observed_names(followers, team)


def _team_of_scenario(topic: str) -> str | None:
    """The team's namespace ('' = root) of a team's /scenario topic ('/team2/scenario' -> '/team2'), else None."""
    if topic == topics.SCENARIO or topic.endswith(topics.SCENARIO):
        return topic[: -len(topics.SCENARIO)]
    return None


def _fqn(info: Any) -> str:
    """Fully qualified node name of an endpoint info of the ROS graph."""
    return f"{info.node_namespace.rstrip('/')}/{info.node_name}"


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
        self._formation: tuple[str, ...] = ()  # from /scenario: the run's own nodes, which must prove their writers
        self._writer_nodes: dict[str, set[str]] = {}  # recorded topic -> nodes of its writers (the ROS graph)
        self.proof = WriterProof()
        self.gaps = SequenceGaps()
        self._probe: Any = None  # the /diagnostics reader made after every recorded reader (WriterProof)
        self._said_ready = False  # ready was said once (then /diagnostics is no longer read for speakers)
        self._scenario_topic = ""  # the /scenario topic (of a team's namespace) whose scenario arrived
        self._t0 = time.monotonic()  # wall time [s] of the start
        self._readers_at: float | None = None  # wall time [s] the readers' side of ready held since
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
        """Subscribe to every wanted topic that has a publisher; note the QoS and the nodes of new publishers; after
        new readers, a new probe (``WriterProof``)."""
        made = False
        for topic, types in self.get_topic_names_and_types():
            if not self._wanted(topic):
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            self._writer_nodes[topic] = {_fqn(p) for p in pubs}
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
            made = True
            self.get_logger().debug(f"recording {topic} [{msgtype}]")
        if made:
            self._new_probe()
        if not self._said_ready and self.ready():
            self.publish_status()  # now, not at the next period: the start waits for it

    def _new_probe(self) -> None:
        """A /diagnostics reader made after every recorded reader: a status heard on it proves that its node's
        process has matched its writers to all of them (``core.recording.WriterProof``)."""
        if self._probe is not None:
            self.destroy_subscription(self._probe)
        g = self.proof.new_probe()
        self._probe = self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                                               lambda data, g=g: self._on_probe(data, g),
                                               qos_profile(qos.DIAGNOSTICS), raw=True)

    def _status_names(self, data: bytes) -> list[str]:
        """Names of the statuses in a /diagnostics message that are writers' nodes ([] for bytes that are not a
        DiagnosticArray)."""
        names = set().union(*self._writer_nodes.values(), self._formation)
        try:
            return [name for name, _ in statuses_from_cdr(data, names)[1]]
        except (ValueError, IndexError, UnicodeDecodeError):
            return []

    def _on_probe(self, data: bytes, generation: int) -> None:
        for name in self._status_names(data):
            self.proof.heard(name, generation)

    def unproven(self) -> list[str]:
        """Nodes of writers of recorded topics not yet proven to reach the recorder (``WriterProof.unproven``)."""
        me = self.get_fully_qualified_name()
        writers = {n for t, nodes in self._writer_nodes.items() if t in self._subs for n in nodes} - {me}
        return self.proof.unproven(writers, self._formation)

    def ready(self) -> bool:
        """Every wanted topic that has a publisher is subscribed and matched, and once a /scenario arrived
        also every truth, command and sensor topic of its vehicles; matched on the writers' side too: every writer's
        node heard on the probe (``unproven``). With announce_ready and /scenario recorded, not before a scenario
        came (the lockstep start may go)."""
        if not self._readers_ready():
            self._readers_at = None
            return False
        if self._readers_at is None:
            self._readers_at = time.monotonic()
        if self.unproven():
            return False
        if not self._said_ready:
            self._said_ready = True
            now = time.monotonic()
            self.get_logger().info(f"ready {now - self._t0:.2f} s after start: every writer's node proven "
                                   f"{now - self._readers_at:.2f} s after the readers were matched")
        return True

    def _readers_ready(self) -> bool:
        """The readers' side of ``ready``: subscribed and matched (and with announce_ready a scenario came)."""
        if self._ready_key == READY_KEY and self._wanted(topics.SCENARIO) and not self._scenario_topic:
            return False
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
        missed = self.missed()
        ready = self.ready()
        text = f"recording {len(self._subs)} topics" + (f", missed {sum(missed.values())}" if missed else "")
        st = codec.status(RCLPY, self.get_fully_qualified_name(), "recorder",
                          DiagnosticStatus.WARN if missed else DiagnosticStatus.OK, text,
                          {self._ready_key: ready, "readers": self._readers_at is not None,
                           "topics": len(self._subs), "messages": n,
                           "path": str(self.sink.path), "unproven": "" if ready else ",".join(self.unproven()),
                           "missed": sum(missed.values()), "missed_topics": format_missed(missed)})
        self.pub_diag.publish(codec.diagnostic(RCLPY, -1, 1.0, [st]))

    def _on_message(self, topic: str, data: bytes, info: dict[str, int]) -> None:
        """Bag time = when the middleware received the sample (or when it was published), not when the
        executor got round to it: across topics that keeps the causal order of a lockstep run."""
        ts = int(info.get(self._stamp_key, 0) or 0) if isinstance(info, dict) else 0
        self.sink.write(topic, ts if ts > 0 else time.time_ns(), data)
        sub = self._subs.get(topic)
        lost = self.gaps.seen(topic, sequence_number(info), sub.get_publisher_count() if sub is not None else 0)
        if lost and (topic in self._expected or self.gaps.topics[topic].skipped):
            self._warn_once(f"missed {topic}", f"topic {topic}: missed {lost} messages (by the writer's sequence "
                            "numbers; counted in /diagnostics 'missed' and in the bag's metadata)")
        if topic == topics.DIAGNOSTICS and not self._said_ready:
            for name in self._status_names(data):
                self.proof.spoke(name)
        team = _team_of_scenario(topic) if not self._scenario_topic else None
        if team is not None:
            self._scenario_topic = topic
            self._expected = _scenario_topics(self.sink, data, team)
            self._formation = _scenario_nodes(self.sink, data, team)

    def missed(self) -> dict[str, int]:
        """Messages the recorder can prove it missed, per topic (``SequenceGaps.missed``; the numbers before the
        first recorded message count on the run's truth, command and sensor topics, where nothing comes before)."""
        return self.gaps.missed(self._expected)

    def close(self) -> None:
        missed = self.missed()
        self.sink.custom_data[MISSED_KEY] = str(sum(missed.values()))
        if missed:
            self.sink.custom_data[MISSED_TOPICS_KEY] = format_missed(missed)
        self.sink.close()
        n = sum(self.sink.counts.values())
        self.get_logger().info(f"wrote {n} messages on {len(self.sink.counts)} topics to {self.sink.path} "
                               f"({len(self.sink.files)} data file{'s' if len(self.sink.files) != 1 else ''})")
        if missed:
            self.get_logger().warning(f"missed {sum(missed.values())} messages (the writers' sequence numbers skip "
                                      f"them): {format_missed(missed)}")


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
