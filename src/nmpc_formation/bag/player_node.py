"""Player node: publishes a bag's messages (serialized bytes as recorded) with the recorded timing.

    scripts/replay.sh BAG [--rate R] [--start-offset S] [--duration D] [--loop] [--topics T ...]
                          [--remap FROM:=TO ...] [--clock] [--clock-from bag|header] [--wait-subscribers SECONDS]

BAG is a bag folder or one bare .mcap / .db3 file. /clock is played only with --clock (the recorded
one; a bag without it gets one made from the play times), so that nodes on sim time follow the bag
and not a live simulator. /rosout and /parameter_events are played only when --topics names them.
Latched (TRANSIENT_LOCAL) topics keep their last message from before --start-offset, as a late joiner
would have got it, and their live depth (``qos.replay_spec``). ``--clock-from header`` times the
messages by their own sim-time stamps (``bag.simtime``), so that --rate 1 is the flight's own speed and
--start-offset / --duration count flight seconds; the default, ``bag``, uses the bag (receive) times.
A message that does not decode as its topic's declared type (or whose stamp is no time; ``check.judge``)
is never published nor used for timing: it is counted, and the player ends with one line naming the
count and exit 1. Exit 2: a bad bag or argument.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import Connection, QosDurability

from ..interfaces import qos, topics
from ..interfaces.qos import QosSpec, replay_spec
from ..interfaces.rclpy_adapter import message_class, qos_profile
from ..interfaces.rosbags_adapter import qos_spec
from .check import judge
from .errors import BagError, short
from .reader import BagReader
from .simtime import first_sim_time, stamped_types, with_sim_time

__all__ = ["PlayOptions", "PlayerNode", "parse_args", "main"]

QUIET = {"/rosout", "/parameter_events"}


@dataclass
class PlayOptions:
    bag: str
    rate: float = 1.0
    start_offset: float = 0.0
    duration: float | None = None
    loop: bool = False
    topics: list[str] = field(default_factory=list)
    exclude: list[str] = field(default_factory=list)
    remap: dict[str, str] = field(default_factory=dict)
    clock: bool = False
    wait_subscribers: float = 0.0
    settle: float = 0.3
    depth: int = 1000
    clock_from: str = "bag"
    """'bag': play by the bag (receive) times; 'header': by the messages' sim-time stamps."""


def live_spec(topic: str) -> QosSpec | None:
    """The QoS our nodes publish a latched topic with (None: not one of ours)."""
    if topic == topics.CLOCK:
        return qos.CLOCK
    if topic == topics.SCENARIO:
        return qos.SCENARIO
    if topic.endswith("/intent"):
        return qos.INTENT
    return None


def _remap(text: str) -> tuple[str, str]:
    if ":=" not in text:
        msg = f"--remap {text!r}: must be FROM:=TO"
        raise argparse.ArgumentTypeError(msg)
    a, b = text.split(":=", 1)
    if not a.startswith("/") or not b.startswith("/"):
        msg = f"--remap {text!r}: both topics must be absolute (start with /)"
        raise argparse.ArgumentTypeError(msg)
    return a, b


def _positive(text: str) -> float:
    v = float(text)
    if not v > 0:
        msg = f"{text}: must be > 0"
        raise argparse.ArgumentTypeError(msg)
    return v


def _nonneg(text: str) -> float:
    v = float(text)
    if not v >= 0:
        msg = f"{text}: must be >= 0"
        raise argparse.ArgumentTypeError(msg)
    return v


def parse_args(argv: Sequence[str]) -> PlayOptions:
    ap = argparse.ArgumentParser(prog="replay.sh", description="Publish a rosbag2 bag with its recorded timing.")
    ap.add_argument("bag", help="bag folder, or one bare .mcap / .db3 file")
    ap.add_argument("--rate", type=_positive, default=1.0, help="playback speed factor (2 = twice as fast)")
    ap.add_argument("--start-offset", type=_nonneg, default=0.0,
                    help="skip the first S seconds (bag time, or flight time with --clock-from header)")
    ap.add_argument("--duration", type=_positive, default=None,
                    help="play D seconds (bag time, or flight time with --clock-from header), then stop")
    ap.add_argument("--clock-from", choices=("bag", "header"), default="bag",
                    help="time the messages by the bag (receive) times, or by their own sim-time header stamps: "
                         "a lockstep run then plays at the flight's own speed")
    ap.add_argument("--loop", action="store_true", help="start again at the end, until SIGINT")
    ap.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="play only these topics")
    ap.add_argument("--exclude", nargs="+", default=[], metavar="TOPIC", help="do not play these topics")
    ap.add_argument("--remap", type=_remap, action="append", default=[], metavar="FROM:=TO",
                    help="publish topic FROM as TO (repeatable)")
    ap.add_argument("--clock", action="store_true", help="publish the recorded /clock (sim time follows the bag)")
    ap.add_argument("--wait-subscribers", type=_nonneg, default=0.0, metavar="SECONDS",
                    help="before playing, wait up to SECONDS until every played topic has a subscriber")
    a = ap.parse_args(list(argv))
    return PlayOptions(bag=a.bag, rate=a.rate, start_offset=a.start_offset, duration=a.duration, loop=a.loop,
                       topics=a.topics, exclude=a.exclude, remap=dict(a.remap), clock=a.clock,
                       wait_subscribers=a.wait_subscribers, clock_from=a.clock_from)


def _rclpy_fault(msgtype: str, raw: bytes) -> str:
    """'' when rclpy deserialises ``raw`` as the installed ``msgtype`` (a type rosbags does not know), else why not."""
    from rclpy.serialization import deserialize_message

    try:
        deserialize_message(raw, message_class(msgtype))
    except Exception:  # rclpy / rmw: RMWError, TypeError, ImportError of a type not installed
        return "undecodable"
    return ""


class PlayerNode(Node):
    """Publishers for the chosen topics of an open bag; ``play`` sends them on the recorded schedule."""

    def __init__(self, reader: BagReader, opts: PlayOptions, name: str = "player") -> None:
        super().__init__(name)
        self.reader, self.opts = reader, opts
        self.info = reader.info
        chosen = set(opts.topics)
        unknown = sorted(chosen - set(self.info.topics) - {topics.CLOCK})
        if unknown:
            msg = f"bag {reader.path}: no topic {unknown[0]} (it has {', '.join(sorted(self.info.topics))})"
            raise BagError(msg)

        def wanted(t: str) -> bool:
            if t in opts.exclude:
                return False
            if t == topics.CLOCK:
                return opts.clock
            if chosen:
                return t in chosen
            return t not in QUIET

        self.conns: list[Connection] = [c for c in reader.connections if wanted(c.topic)]
        self.pubs: dict[int, Any] = {}
        self.latched: set[int] = set()
        by_topic: dict[str, Any] = {}
        for c in self.conns:
            out = opts.remap.get(c.topic, c.topic)
            if out not in by_topic:
                try:
                    cls = message_class(c.msgtype)
                except (ImportError, AttributeError, ValueError):
                    msg = f"bag {reader.path}: topic {c.topic}: type {c.msgtype} is not installed here"
                    raise BagError(msg) from None
                qos_list = list(getattr(c.ext, "offered_qos_profiles", []) or [])
                spec = replay_spec([qos_spec(q) for q in qos_list], opts.depth, live_spec(c.topic))
                by_topic[out] = self.create_publisher(cls, out, qos_profile(spec))
            self.pubs[c.id] = by_topic[out]
            qos_list = list(getattr(c.ext, "offered_qos_profiles", []) or [])
            if qos_list and qos_list[0].durability == QosDurability.TRANSIENT_LOCAL:
                self.latched.add(c.id)
        self.synth_clock = opts.clock and topics.CLOCK not in self.info.topics
        self.clock_pub = None
        if self.synth_clock:
            from rosgraph_msgs.msg import Clock

            from ..interfaces.qos import CLOCK as CLOCK_QOS

            self.clock_pub = self.create_publisher(Clock, topics.CLOCK, qos_profile(CLOCK_QOS))
        self.published = 0
        self.refused: Counter[str] = Counter()
        """Topic -> messages not published: they do not decode as the declared type or have no valid stamp."""
        self._store = reader.typestore()
        self._with_stamp = stamped_types(self._store, {c.msgtype for c in reader.connections})
        self.stamped: set[str] = set()
        self.sim_first = 0
        if opts.clock_from == "header":
            self.stamped = self._with_stamp
            first = first_sim_time(self._holding(reader.messages([c.topic for c in reader.connections
                                                                  if c.msgtype in self.stamped])), self.stamped)
            if first is None:
                msg = f"bag {reader.path}: no message with a header stamp: --clock-from header has no time to go by"
                raise BagError(msg)
            self.sim_first = first

    def _holding(self, messages: Iterable[tuple[Connection, int, bytes]],
                 count: Callable[[Connection], bool] = lambda _: False) -> Iterator[tuple[Connection, int, bytes]]:
        """The messages that hold (``check.judge``); the others are left out and, when ``count(connection)``,
        counted in ``refused``."""
        for c, ts, raw in messages:
            why = judge(self._store, self._with_stamp, c, raw)[0]
            if why == "unknown_type":
                why = _rclpy_fault(c.msgtype, raw)
            if not why:
                yield c, ts, raw
            elif count(c):
                self.refused[c.topic] += 1

    def refusal(self) -> str:
        """One line on the messages refused ('' when none)."""
        if not self.refused:
            return ""
        t, k = self.refused.most_common(1)[0]
        return (f"bag {self.reader.path}: refused {sum(self.refused.values())} messages that do not decode as their "
                f"declared type or have no valid stamp (not published; {short(t)}: {k})")

    def wait_for_subscribers(self, timeout: float, stop: Callable[[], bool]) -> list[str]:
        """Wait until every publisher has a subscriber (or timeout); returns the topics still without one."""
        end = time.monotonic() + timeout
        pubs = {p.topic_name: p for p in self.pubs.values()}
        while True:
            lonely = sorted(t for t, p in pubs.items() if p.get_subscription_count() == 0)
            if not lonely or time.monotonic() >= end or stop():
                return lonely
            time.sleep(0.05)

    def _window(self) -> tuple[int, int | None]:
        origin = self.sim_first if self.opts.clock_from == "header" else self.info.start_ns
        start = origin + int(round(self.opts.start_offset * 1e9))
        stop = None if self.opts.duration is None else start + int(round(self.opts.duration * 1e9))
        return start, stop

    def _latched_before(self, start: int) -> Iterator[tuple[Connection, int, bytes]]:
        last: dict[int, tuple[Connection, int, bytes]] = {}
        ids = [c.topic for c in self.conns if c.id in self.latched]
        if not ids or start <= self.info.start_ns:
            return iter(())
        for c, ts, raw in self._holding(self.reader.messages(ids, stop_ns=start), lambda c: c.id in self.latched):
            if c.id in self.latched:
                last[c.id] = (c, ts, raw)
        return iter(sorted(last.values(), key=lambda x: x[1]))

    def _by_bag_time(self, start: int, end: int | None) -> Iterator[tuple[Connection, bytes, int | None]]:
        """(connection, bytes, play time [ns]; None: a latched message from before the window, sent first)."""
        for c, _, raw in self._latched_before(start):
            yield c, raw, None
        played = {c.id for c in self.conns}
        for c, ts, raw in self._holding(self.reader.messages([c.topic for c in self.conns], start_ns=start,
                                                             stop_ns=end), lambda c: c.id in played):
            yield c, raw, ts

    def _by_sim_time(self, start: int, end: int | None) -> Iterator[tuple[Connection, bytes, int | None]]:
        """As ``_by_bag_time``, timed by the messages' sim-time stamps (the whole bag is read in bag order)."""
        ids = {c.id for c in self.conns}
        names = sorted({c.topic for c in self.reader.connections if c.id in ids or c.msgtype in self.stamped})
        held: dict[int, tuple[int, Connection, bytes]] = {}
        started = False
        messages = self._holding(self.reader.messages(names), lambda c: c.id in ids)
        for seq, (c, _, raw, t) in enumerate(with_sim_time(messages, self.stamped, self.sim_first)):
            if c.id not in ids:
                continue  # (a stamped topic not played: only its time counts)
            if t < start:
                if c.id in self.latched:
                    held[c.id] = (seq, c, raw)
                continue
            if end is not None and t >= end:
                return
            if not started:
                started = True
                for _, hc, hraw in sorted(held.values(), key=lambda x: x[0]):
                    yield hc, hraw, None
            yield c, raw, t

    def play(self, stop: Callable[[], bool]) -> int:
        """Publish once (or until stop() with --loop); returns the number of messages published."""
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock

        start, end = self._window()
        timeline = self._by_sim_time if self.opts.clock_from == "header" else self._by_bag_time
        while True:
            wall0 = time.monotonic()
            last_clock = -1
            for c, raw, ts in timeline(start, end):
                if ts is None:
                    self.pubs[c.id].publish(raw)
                    self.published += 1
                    wall0 = time.monotonic()
                    continue
                due = wall0 + (ts - start) * 1e-9 / self.opts.rate
                while (delay := due - time.monotonic()) > 0:
                    if stop():
                        return self.published
                    time.sleep(min(delay, 0.05))
                if stop():
                    return self.published
                if self.clock_pub is not None and ts - last_clock >= 10_000_000:
                    self.clock_pub.publish(Clock(clock=Time(sec=ts // 1_000_000_000, nanosec=ts % 1_000_000_000)))
                    last_clock = ts
                self.pubs[c.id].publish(raw)
                self.published += 1
            if not self.opts.loop or stop():
                return self.published


def main(args: list[str] | None = None) -> None:
    """Entry point ``player`` (scripts/replay.sh)."""
    argv = list(sys.argv if args is None else args)
    # our options come before --ros-args (rcl would take '--remap A:=B' for a deprecated remap rule)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    opts = parse_args(argv[1:cut])
    try:
        rclpy.init(args=argv[:1] + argv[cut:], signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl refuses the command line (RCLError): one line, not a traceback
        print(f"replay: bad ROS arguments: {str(exc).splitlines()[0]}", file=sys.stderr)
        sys.exit(2)
    flag = {"stop": False}

    def on_signal(_signum: int, _frame: Any) -> None:
        flag["stop"] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    code = 0
    node: PlayerNode | None = None
    reader: BagReader | None = None
    try:
        reader = BagReader(opts.bag).open()
        node = PlayerNode(reader, opts)
        if opts.wait_subscribers > 0:
            lonely = node.wait_for_subscribers(opts.wait_subscribers, lambda: flag["stop"])
            if lonely:
                node.get_logger().warning(f"no subscriber after {opts.wait_subscribers:g} s on {', '.join(lonely)}")
            time.sleep(opts.settle)
        n = node.play(lambda: flag["stop"])
        node.get_logger().info(f"published {n} messages from {opts.bag}")
        time.sleep(0.2)  # let reliable writers hand the last samples over before the node goes
        if node.refusal():
            print(f"replay: {node.refusal()}", file=sys.stderr)
            code = 1
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        if reader is not None:
            reader.close()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)


if __name__ == "__main__":
    main()
