"""What a bag holds of one follower, in the order a replay feeds it back, and the comparison of its commands.

The replay itself (a fresh follower process fed from the bag) is ``launch.replay_follower``,
``scripts/replay_follower.sh BAG FOLLOWER [--tolerance X]``: a fresh follower node (the run's own command line,
``launch.node_commands``, with the scenario
taken from the bag's /scenario and the mode and timing from the follower's /diagnostics) gets the
recorded inputs of FOLLOWER: its nav and polar sensors, the others' intents, /clock and /scenario,
in an isolated DDS domain. Its commands are compared with the recorded /FOLLOWER/cmd_accel by stamp.

Lockstep recordings are replayed step by step like the simulator does: the sensors of step k+1 go
out only once the follower answered step k, so that nothing is overtaken and the commands must be
identical (tolerance 0). Realtime recordings are replayed with their recorded timing.
Exit: 0 within tolerance, 1 a difference above it or commands missing, 2 bad bag or arguments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.step_inputs import step_using
from ..interfaces import topics
from .errors import BagContentError
from .reader import BagReader
from .series import guess_mode, stamp_ns

__all__ = ["RecordedFollower", "recorded_follower", "compare", "step_order"]


@dataclass(frozen=True)
class RecordedFollower:
    name: str
    leader: str
    mode: str
    timing: str
    communication: bool
    scenario_text: str
    commands: dict[int, tuple[float, float]]
    """Stamp [ns] -> recorded (a_T, a_N) [m/s^2]."""
    inputs: tuple[str, ...]
    """Topics to replay into the fresh follower."""


def recorded_follower(reader: BagReader, follower: str) -> RecordedFollower:
    """What the bag says about one follower: its parameters, its inputs, its commands."""
    import yaml

    info = reader.info
    text = None
    for c, _, raw in reader.messages([topics.SCENARIO]):
        text = reader.decode(raw, c.msgtype).data
    if text is None:
        msg = f"bag {reader.path}: no message on {topics.SCENARIO}: cannot start a follower without its scenario"
        raise BagContentError(msg)
    from ..core.scenario import parse_scenario

    sc = parse_scenario(yaml.safe_load(text), f"{reader.path}:{topics.SCENARIO}")
    names = [f.name for f in sc.followers]
    if follower not in names:
        msg = f"bag {reader.path}: follower {follower!r} is not in its scenario (followers: {', '.join(names)})"
        raise BagContentError(msg)
    cmd_topic = topics.cmd_accel(follower)
    if cmd_topic not in info.topics:
        msg = f"bag {reader.path}: no topic {cmd_topic}: nothing to compare with"
        raise BagContentError(msg)
    mode, timing = "", ""
    status_name = f"/{follower}/follower"
    for c, _, raw in reader.messages([topics.DIAGNOSTICS]):
        for st in reader.decode(raw, c.msgtype).status:
            if st.name == status_name:
                vals = {kv.key: kv.value for kv in st.values}
                mode, timing = vals.get("mode", mode), vals.get("timing", timing)
        if mode and timing:
            break
    mode = mode or guess_mode(reader.path, info)
    if mode == "unknown":
        msg = (f"bag {reader.path}: the mode of {follower} is unknown (no {status_name} status on "
               f"{topics.DIAGNOSTICS}, none in the folder name): give --mode")
        raise BagContentError(msg)
    commands = {}
    for c, _, raw in reader.messages([cmd_topic]):
        m = reader.decode(raw, c.msgtype)
        commands[stamp_ns(m.header.stamp)] = (float(m.accel.linear.x), float(m.accel.linear.y))
    others = [n for n in sc.names if n != follower]
    wanted = [topics.nav(follower), topics.polar(follower), topics.CLOCK, topics.SCENARIO]
    wanted += [topics.intent(o) for o in others]
    inputs = tuple(t for t in wanted if t in info.topics)
    for need in (topics.nav(follower), topics.polar(follower)):
        if need not in info.topics:
            msg = f"bag {reader.path}: no topic {need}: the follower's sensors were not recorded"
            raise BagContentError(msg)
    radio = topics.intent(follower) in info.topics
    return RecordedFollower(follower, sc.leader.name, mode, timing or "lockstep", radio, text, commands, inputs)


def compare(recorded: dict[int, tuple[float, float]],
            replayed: dict[int, tuple[float, float]]) -> tuple[float, int | None, int, list[int]]:
    """(largest |difference| [m/s^2], its stamp, commands compared, recorded stamps with no replayed command)."""
    worst, at, n, missing = 0.0, None, 0, []
    for ts, a in sorted(recorded.items()):
        b = replayed.get(ts)
        if b is None:
            missing.append(ts)
            continue
        n += 1
        d = max(abs(a[0] - b[0]), abs(a[1] - b[1]))
        d = math.inf if math.isnan(d) else d
        if at is None or d > worst:
            worst, at = d, ts
    return worst, at, n, missing


def step_order(reader: BagReader, rec: RecordedFollower, dt_ns: int) -> list[tuple[int, int, int, int, bytes]]:
    """The inputs as the lockstep simulator hands them out: (step that needs it, order, seq, connection id, bytes).

    Step k needs the leader's intent of k, the other followers' intents of k-1, /clock and the sensors
    of k; the sensors go last. The bag's own order across topics is kept only within that.
    """
    nav, polar, leader = topics.nav(rec.name), topics.polar(rec.name), topics.intent(rec.leader)
    out = []
    for seq, (c, _, raw) in enumerate(reader.messages(list(rec.inputs))):
        if c.topic == topics.SCENARIO:
            out.append((-1, 0, seq, c.id, raw))
            continue
        m = reader.decode(raw, c.msgtype)
        stamp = m.clock if c.topic == topics.CLOCK else m.header.stamp
        k = int(round(stamp_ns(stamp) / dt_ns))
        if c.topic == topics.CLOCK:
            out.append((k, 0, seq, c.id, raw))
        elif c.topic == polar:
            out.append((k, 2, seq, c.id, raw))
        elif c.topic == nav:
            out.append((k, 3, seq, c.id, raw))
        else:  # an intent: the leader's is used at its own step, a follower's at the next one
            out.append((step_using(k, c.topic == leader), 1, seq, c.id, raw))
    out.sort(key=lambda x: (x[0], x[1], x[2]))
    return out
