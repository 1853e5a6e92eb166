"""A run as arrays from a bag (truth, commands, scenario), and a core ``Series`` written as a bag.

The topics are those of ``interfaces.topics`` and every message is read and written by the codecs of
``interfaces.codec``, the ones the nodes use: truth ``nav_msgs/Odometry`` per vehicle (position,
yaw = gamma, twist.linear.x = V with its sign), ``cmd_accel`` ``geometry_msgs/AccelStamped``
(linear.x = a_T, linear.y = a_N), ``/scenario`` ``std_msgs/String`` (the scenario YAML). Step k of a
run is the message whose header stamp is k * dt [s] of sim time.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from ..core.dynamics import relative_polar
from ..core.errors import MeasurementError, ScenarioError
from ..core.noncooperative import uncommanded
from ..core.scenario import Scenario, parse_scenario
from ..core.simulator import Series
from ..core.world import LeaderGuidance, yaw_to_quaternion
from ..interfaces import codec, topics
from ..interfaces.codec import dt_ns
from ..interfaces.rosbags_adapter import TypestoreFactory
from .errors import BagContentError, BagError
from .reader import BagInfo, BagReader, jazzy_typestore

__all__ = ["BagRun", "load_run", "series_to_bag", "guess_mode", "stamp_ns", "reliable_qos", "MODE_KEY"]

MODE_KEY = "nmpc_formation.mode"
"""Key of the follower mode in a bag's metadata custom_data (written by series_to_bag)."""

_MODES = ("nmpcf-zero", "nmpcf-m", "nmpcf", "auto")  # longest first: name matching


def reliable_qos(transient_local: bool = False, depth: int = 10) -> Qos:
    """The QoS profile a RELIABLE KEEP_LAST publisher offers (TRANSIENT_LOCAL for latched topics)."""
    inf = QosTime(2147483647, 4294967295)
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               inf, inf, QosLiveliness.AUTOMATIC, inf, False)


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def guess_mode(path: Path, info: BagInfo) -> str:
    """Follower mode of a bag: its custom_data, else a mode named in the folder name, else 'unknown'."""
    if info.custom_data.get(MODE_KEY):
        return info.custom_data[MODE_KEY]
    name = path.resolve().name.lower()
    for mode in _MODES:
        if re.search(rf"(^|[^a-z]){re.escape(mode)}($|[^a-z-])", name):
            return mode
    return "unknown"


@dataclass
class BagRun:
    """States and commands of one recorded run, indexed by step k (t = k dt)."""

    path: Path
    scenario: Scenario
    scenario_text: str
    mode: str
    t: NDArray[np.float64]
    """(K+1,) [s]."""
    states: NDArray[np.float64]
    """(K+1, V, 4) true [X (m), Y (m), V (m/s), gamma (rad)], NaN where no truth was recorded; V as
    ``names``: the leader, the followers, then any intruders (as ``core.simulator.Series``)."""
    commands: NDArray[np.float64]
    """(K, V, 2) commanded [a_T, a_N] [m/s^2]; a step without one holds the previous (as the simulator). The
    intruders' rows (no node commands them: no topic) and a follower's past its ``fails_at_s`` (whatever it sent)
    are what the simulator flew them by (core ``noncooperative.uncommanded``)."""
    counts: dict[str, int] = field(default_factory=dict)
    """Messages per topic in the bag."""
    missing: dict[str, int] = field(default_factory=dict)
    """Topic -> steps without a message (within the recorded span)."""
    refused: dict[str, int] = field(default_factory=dict)
    """Topic -> messages the codec refused (another frame, a stamp off the grid, non-finite values): not used."""
    poses: NDArray[np.float64] | None = None
    """(K+1, V, 10) a 6-DOF truth's pose (core ``truth.POSE_COLUMNS``), NaN where none was recorded; None for the
    point mass."""

    @property
    def names(self) -> tuple[str, ...]:
        """Every vehicle of ``states``: the team, then any intruders."""
        return self.scenario.all_names


def _scenario(reader: BagReader) -> tuple[Scenario, str]:
    text = None
    for conn, _, raw in reader.messages([topics.SCENARIO]):
        text = reader.decode(raw, conn.msgtype).data
    if text is None:
        msg = f"bag {reader.path}: no message on {topics.SCENARIO} (record the simulator's scenario topic)"
        raise BagContentError(msg)
    try:
        sc = parse_scenario(yaml.safe_load(text), f"{reader.path}:{topics.SCENARIO}")
    except (ScenarioError, yaml.YAMLError) as exc:
        msg = f"bag {reader.path}: {topics.SCENARIO} holds no valid scenario ({str(exc).splitlines()[0]})"
        raise BagContentError(msg) from None
    return sc, text


def _diagnostics_mode(reader: BagReader, sc: Scenario) -> str | None:
    """The 'mode' the followers' /diagnostics statuses report, when they all agree (None otherwise)."""
    names = {f"/{f.name}/follower" for f in sc.followers}
    seen: dict[str, str] = {}
    for conn, _, raw in reader.messages([topics.DIAGNOSTICS]):
        for st in reader.decode(raw, conn.msgtype).status:
            if st.name in names and st.name not in seen:
                for kv in st.values:
                    if kv.key == "mode":
                        seen[st.name] = kv.value
        if len(seen) == len(names):
            break
    modes = set(seen.values())
    return modes.pop() if len(modes) == 1 else None


def load_run(path: str | Path, mode: str | None = None) -> BagRun:
    """Read truth states, commands and the scenario of a bag into arrays (BagError when unusable)."""
    p = Path(path)
    with BagReader(p) as reader:
        info = reader.info
        sc, text = _scenario(reader)
        dt = sc.controller.dt
        k_max = sc.steps
        v = len(sc.all_names)  # the intruders' truth too (the simulator publishes it; no command topic)
        states = np.full((k_max + 1, v, 4), np.nan)
        poses = np.full((k_max + 1, v, 10), np.nan) if sc.truth.model != "point_mass" else None
        commands = np.full((k_max, v, 2), np.nan)
        truth_topic = {topics.truth(n): i for i, n in enumerate(sc.all_names)}
        six_dof = sc.truth.model != "point_mass"  # the ground track in the twist (codec.truth_from_msg)
        cmd_topic = {topics.cmd_accel(n): i for i, n in enumerate(sc.names)}
        have = [t for t in truth_topic if t in info.topics]
        if len(have) < v:
            lack = [t for t in truth_topic if t not in info.topics]
            msg = f"bag {p}: no truth topic {lack[0]} (needed for states; {len(lack)} of {v} missing)"
            raise BagContentError(msg)
        diag_mode = None if info.custom_data.get(MODE_KEY) else _diagnostics_mode(reader, sc)
        last = -1
        refused: dict[str, int] = {}
        for conn, _, raw in reader.messages(list(truth_topic) + list(cmd_topic)):
            m = reader.decode(raw, conn.msgtype)
            try:
                if conn.topic in truth_topic:
                    i = truth_topic[conn.topic]
                    k, state = codec.truth_from_msg(m, sc.all_names[i], dt, six_dof)
                    pose = codec.truth_pose_from_msg(m, sc.all_names[i], dt)[1] if poses is not None else None
                    if k <= k_max:
                        states[k, i] = state
                        if poses is not None:
                            poses[k, i] = pose
                        last = max(last, k)
                else:
                    i = cmd_topic[conn.topic]
                    k, command = codec.accel_from_msg(m, sc.names[i], dt)
                    if k < k_max:
                        commands[k, i] = command
            except MeasurementError:
                refused[conn.topic] = refused.get(conn.topic, 0) + 1
    if last < 1:
        msg = f"bag {p}: fewer than two steps of truth on {have[0]}"
        raise BagContentError(msg)
    states, commands = states[:last + 1], commands[:last]
    missing = {}
    for t, i in truth_topic.items():
        if n := int(np.isnan(states[:, i, 0]).sum()):
            missing[t] = n
    # what no node commands, as the simulator flew it: intruders by their profiles, failed followers straight on
    flown = np.full((commands.shape[0], v, 2), np.nan)
    uncommanded_rows = np.zeros((commands.shape[0], v), dtype=bool)
    for k in range(commands.shape[0]):
        failed = uncommanded(sc, k * dt, flown[k], states[k])  # (a pursuing intruder: of the recorded truth)
        uncommanded_rows[k, len(sc.names):] = True
        uncommanded_rows[k, list(failed)] = True
    commands[uncommanded_rows] = flown[uncommanded_rows]
    for t, i in cmd_topic.items():
        if n := int(np.isnan(commands[:, i, 0]).sum()):
            missing[t] = n
    for i in range(len(sc.names)):  # a step without a command: the simulator holds the last one (zero-order hold)
        for j in np.flatnonzero(np.isnan(commands[:, i, 0])):
            commands[j, i] = commands[j - 1, i] if j > 0 else 0.0
    counts = {name: s.count for name, s in info.topics.items()}
    return BagRun(path=p, scenario=sc, scenario_text=text, mode=mode or diag_mode or guess_mode(p, info),
                  t=dt * np.arange(last + 1, dtype=np.float64), states=states, commands=commands, counts=counts,
                  missing=missing, refused=refused, poses=None if poses is None else poses[:last + 1])


def series_to_bag(series: Series, scenario: Scenario, scenario_text: str, path: str | Path, *,
                  storage: str = "mcap", mode: str | None = None, sensors: bool = True) -> Path:
    """Write a core run as the ROS system would record it: /clock, /scenario, truth (intruders' too), cmd_accel of
    the team, the leader's intent and (``sensors``) every follower's
    noise-free nav and polar measurements (of every other vehicle, intruders included).

    Receive times are the sim times; messages are written in step order, /scenario first. A 6-DOF truth's
    messages carry its pose (codec.pose_fields): ``series.poses``, as ``run_scenario`` records them.
    """
    p = Path(path)
    poses = getattr(series, "poses", None)  # (a JSBSim scenario without them is refused before the series is read)
    if scenario.truth.model != "point_mass" and poses is None:
        msg = (f"bag {p}: scenario {scenario.name} flies truth.model {scenario.truth.model}: its truth messages "
               "carry the aircraft's pose, which this series does not hold (fly it with run_scenario)")
        raise BagError(msg)
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}.get(storage)
    if plugin is None:
        msg = f"bag {p}: storage {storage!r}: must be 'mcap' or 'sqlite3'"
        raise BagError(msg)
    ts = jazzy_typestore()
    new = TypestoreFactory(ts)
    names = series.names  # the team, then any intruders (truth only: no node commands or senses for them)
    team = len(scenario.names)
    dt = series.dt
    leader = LeaderGuidance(scenario.leader_profile, dt, scenario.controller.horizon)
    try:
        writer = Writer(p, version=9, storage_plugin=plugin)
        if mode or series.meta.get("mode"):
            writer.set_custom_data(MODE_KEY, str(mode or series.meta.get("mode")))
        writer.open()
    except WriterError as exc:
        msg = f"bag {p}: cannot be written ({exc})"
        raise BagError(msg) from None

    def conn(topic: str, msgtype: str, latched: bool = False) -> Any:
        return writer.add_connection(topic, msgtype, typestore=ts,
                                     offered_qos_profiles=[reliable_qos(latched, 1 if latched else 10)])

    def put(c: Any, k: int, msg: Any) -> None:  # receive time = sim time t_k, exact in ns
        writer.write(c, k * dt_ns(dt), ts.serialize_cdr(msg, c.msgtype))

    c_clock = conn(topics.CLOCK, "rosgraph_msgs/msg/Clock")
    c_sc = conn(topics.SCENARIO, "std_msgs/msg/String", latched=True)
    c_truth = [conn(topics.truth(n), "nav_msgs/msg/Odometry") for n in names]
    c_cmd = [conn(topics.cmd_accel(n), "geometry_msgs/msg/AccelStamped") for n in names[:team]]
    c_int = conn(topics.intent(names[0]), "trajectory_msgs/msg/MultiDOFJointTrajectory")
    c_nav = [conn(topics.nav(n), "nav_msgs/msg/Odometry") for n in names[1:team]] if sensors else []
    c_pol = [conn(topics.polar(n), "sensor_msgs/msg/JointState") for n in names[1:team]] if sensors else []

    try:
        put(c_sc, 0, codec.scenario_to_msg(new, scenario_text))
        k_end = series.states.shape[0] - 1
        for k in range(k_end + 1):
            put(c_clock, k, codec.clock_to_msg(new, k, dt))
            for i in range(len(names)):
                put(c_truth[i], k, codec.truth_to_msg(new, names[i], k, dt, series.states[k, i],
                                                      None if poses is None else poses[k, i]))
            for f in range(1, team) if sensors else ():
                s = series.states[k, f]
                put(c_nav[f - 1], k, codec.nav_to_msg(new, names[f], k, dt, float(s[2]),
                                                      yaw_to_quaternion(float(s[3]))))
                others = [j for j in range(len(names)) if j != f]
                pol = relative_polar(s, series.states[k, others])
                put(c_pol[f - 1], k, codec.polar_to_msg(new, k, dt, [names[j] for j in others], pol))
            if k == k_end:
                break
            put(c_int, k, codec.intent_to_msg(new, names[0], k, dt, leader.intent(float(series.t[k])).accel))
            for i in range(team):  # (a failed follower's node still sends its command 0 each step, as here)
                put(c_cmd[i], k, codec.accel_to_msg(new, names[i], k, dt, series.commands[k, i]))
        writer.close()
    except BaseException:
        writer.abort()
        raise
    return p
