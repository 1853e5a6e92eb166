"""Player node: publishes a bag's messages (serialized bytes as recorded) with the recorded timing.

    scripts/replay.sh BAG [--rate R] [--start-offset S] [--duration D] [--loop] [--topics T ...]
                          [--remap FROM:=TO ...] [--clock] [--wait-subscribers SECONDS]

/clock is played only with --clock (the recorded one; a bag without it gets one made from the
receive times), so that nodes on sim time follow the bag and not a live simulator. /rosout and
/parameter_events are played only when --topics names them. Latched (TRANSIENT_LOCAL) topics keep
their last message from before --start-offset, as a late joiner would have got it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import Connection, QosDurability

from ..interfaces import topics
from ..interfaces.qos import replay_spec
from ..interfaces.rclpy_adapter import message_class, qos_profile
from ..interfaces.rosbags_adapter import qos_spec
from .errors import BagError
from .reader import BagReader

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
    ap.add_argument("bag", help="bag folder")
    ap.add_argument("--rate", type=_positive, default=1.0, help="playback speed factor (2 = twice as fast)")
    ap.add_argument("--start-offset", type=_nonneg, default=0.0, help="skip the first S seconds of the bag")
    ap.add_argument("--duration", type=_positive, default=None, help="play D seconds of the bag, then stop")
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
                       wait_subscribers=a.wait_subscribers)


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
                by_topic[out] = self.create_publisher(
                    cls, out, qos_profile(replay_spec([qos_spec(q) for q in qos_list], opts.depth)))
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
        start = self.info.start_ns + int(round(self.opts.start_offset * 1e9))
        stop = None if self.opts.duration is None else start + int(round(self.opts.duration * 1e9))
        return start, stop

    def _latched_before(self, start: int) -> Iterator[tuple[Connection, int, bytes]]:
        last: dict[int, tuple[Connection, int, bytes]] = {}
        ids = [c.topic for c in self.conns if c.id in self.latched]
        if not ids or start <= self.info.start_ns:
            return iter(())
        for c, ts, raw in self.reader.messages(ids, stop_ns=start):
            if c.id in self.latched:
                last[c.id] = (c, ts, raw)
        return iter(sorted(last.values(), key=lambda x: x[1]))

    def play(self, stop: Callable[[], bool]) -> int:
        """Publish once (or until stop() with --loop); returns the number of messages published."""
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock

        start, end = self._window()
        names = [c.topic for c in self.conns]
        while True:
            for c, _, raw in self._latched_before(start):
                self.pubs[c.id].publish(raw)
                self.published += 1
            wall0 = time.monotonic()
            last_clock = -1
            for c, ts, raw in self.reader.messages(names, start_ns=start, stop_ns=end):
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
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        code = 1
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
