"""Bags a ROS user trusts (issue 13), with real processes in a reserved DDS domain: a recorder SIGKILLed in a real
run loses at most 1 s of messages and ``formation-bag reindex`` makes the rest readable; ``--record`` with
``--storage sqlite3 --overwrite`` prints the bag; ``--clock-from header`` plays at the flight's own speed from a
bare .mcap; a late /clock subscriber of a replay gets the live depth, not hundreds of stale messages."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from nmpc_formation.bag import open_bag
from nmpc_formation.bag.sink import BagSink
from nmpc_formation.interfaces import qos
from nmpc_formation.interfaces.rosbags_adapter import bag_qos
from support.paths import ROOT

pytestmark = pytest.mark.ros

PY = sys.executable
WATCHED = ("/clock", "/leader/truth/odom", "/F1/sensors/polar", "/F2/cmd_accel", "/leader/intent")

COUNTER = textwrap.dedent('''
    import json, sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, DurabilityPolicy
    from rosgraph_msgs.msg import Clock
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from geometry_msgs.msg import AccelStamped
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    types = {"/clock": Clock, "/leader/truth/odom": Odometry, "/F1/sensors/polar": JointState,
             "/F2/cmd_accel": AccelStamped, "/leader/intent": MultiDOFJointTrajectory}
    rclpy.init()
    node = Node("test_counter")
    got = {t: [] for t in types}
    def on(t):
        return lambda _m: got[t].append(time.time_ns())
    for t, cls in types.items():
        latched = t in ("/clock", "/leader/intent")
        node.create_subscription(cls, t, on(t), QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL
                                                           if latched else DurabilityPolicy.VOLATILE))
    print("up", flush=True)
    last, end = time.monotonic(), time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end:
        n = sum(map(len, got.values()))
        rclpy.spin_once(node, timeout_sec=0.05)
        if sum(map(len, got.values())) != n:
            last = time.monotonic()
        elif n and time.monotonic() - last > 3.0:
            break
    print(json.dumps(got), flush=True)
''')


def _env(domain) -> dict[str, str]:
    env = dict(domain.env)
    env.pop("ROS_STATIC_PEERS", None)
    return env


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out += [int(x) for x in (task / "children").read_text().split()]
    return out


def _recorder_pid(launcher: int, timeout: float = 60.0) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for c in _children(launcher):
            try:
                if b"nmpc_formation.bag.recorder_node" in Path(f"/proc/{c}/cmdline").read_bytes():
                    return c
            except OSError:
                continue
        time.sleep(0.1)
    raise AssertionError("the launcher started no recorder")


def test_recorder_sigkilled_in_a_real_run_loses_at_most_one_second(tmp_path, domain_id):
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    env.update({"ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    env.pop("ROS_STATIC_PEERS", None)
    counter = subprocess.Popen([PY, "-c", COUNTER, "180"], env=env, stdout=subprocess.PIPE, text=True)
    assert counter.stdout is not None and counter.stdout.readline().strip() == "up"
    bag = tmp_path / "killed"
    # 120 s: lockstep flies ~150 steps/s now, and a quarter of 60 s (150 steps) left fewer than the 100 messages a
    # topic the test needs before the kill (CI on 6173c42: 92 /clock messages)
    run = subprocess.Popen([str(ROOT / "scripts/run_formation.sh"), "--mode", "nmpcf", "--duration", "120",
                            "--domain-id", str(domain_id), "--record", str(bag), "--log-dir", str(tmp_path / "logs")],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        rec = _recorder_pid(run.pid)
        assert run.stdout is not None
        for line in run.stdout:  # kill it in full flight: a quarter of the way
            if line.strip().startswith("t = 30"):
                break
        os.kill(rec, signal.SIGKILL)
        killed_at = time.time_ns()
        out, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 1, err  # the recorder's death ends the run
    assert f"formation-bag reindex {bag}" in err, err
    got = json.loads(counter.communicate(timeout=60)[0].strip().splitlines()[-1])
    res = subprocess.run([PY, "-m", "nmpc_formation.cli.bag", "reindex", str(bag)], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert "repaired" in res.stdout
    with Reader(bag) as r:
        in_bag = {t: 0 for t in WATCHED}
        for c, _, _ in r.messages([c for c in r.connections if c.topic in WATCHED]):
            in_bag[c.topic] += 1
        total = r.message_count
    n_mcap = 0
    with next(bag.glob("*.mcap")).open("rb") as f:
        n_mcap = sum(1 for _ in make_reader(f).iter_messages())
    assert n_mcap == total
    report = {}
    for t in WATCHED:
        stamps = got[t]
        before = sum(1 for s in stamps if s <= killed_at)
        rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
        lost = before - in_bag[t]
        report[t] = (before, in_bag[t], round(rate, 1))
        assert before > 100, report
        assert lost <= rate * 1.0 + 1, f"{t}: lost {lost} of {before} (rate {rate:.1f}/s): {report}"
    print("published before the kill, in the bag, rate [1/s]:", report)


def test_record_sqlite3_over_an_existing_bag_prints_its_path(tmp_path):
    sc = tmp_path / "short.yaml"
    data = yaml.safe_load((ROOT / "config/scenarios/paper.yaml").read_text(encoding="utf-8"))
    data["duration_s"], data["controller"]["horizon_steps"] = 3.0, 20
    for i, m in enumerate(data["missions"]):
        m["start_s"], m["end_s"] = 1.0 * i, 1.0 * (i + 1)
    sc.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    bag = tmp_path / "run"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("an old bag")
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    cmd = [str(ROOT / "scripts/run_formation.sh"), "--scenario", str(sc), "--mode", "nmpcf", "--record", str(bag),
           "--storage", "sqlite3"]
    refused = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1, refused.stderr
    assert f"--record {bag}: exists already" in refused.stderr and "--overwrite" in refused.stderr
    assert (bag / "metadata.yaml").read_text() == "an old bag"
    res = subprocess.run([*cmd, "--overwrite"], env=env, capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stdout + res.stderr
    assert f"run_formation: bag {bag} (sqlite3)" in res.stdout
    with open_bag(bag) as r:
        assert r.info.storage == "sqlite3" and [f.name for f in r.info.files] == ["run_0.db3"]
        assert r.info.topics["/leader/truth/odom"].count == 31 and r.info.topics["/clock"].count == 31
    assert not list(bag.glob("*-wal"))


SUB = textwrap.dedent('''
    import json, sys, time
    import rclpy
    from rclpy.node import Node
    from nav_msgs.msg import Odometry
    rclpy.init()
    node = Node("test_sim_time_subscriber")
    got = []
    node.create_subscription(Odometry, "/t/truth/odom", lambda m: got.append((m.header.stamp.sec * 10**9
                             + m.header.stamp.nanosec, time.monotonic())), 1000)
    end = time.monotonic() + 30
    while time.monotonic() < end and (not got or time.monotonic() - got[-1][1] < 2.0):
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(got), flush=True)
''')


def _lockstep_like_bag(path: Path) -> Path:
    """100 truth messages 0.1 s apart in header (sim) time but 0.02 s apart in bag time, as in a lockstep run."""
    from nmpc_formation.bag.reader import jazzy_typestore
    from nmpc_formation.interfaces import codec
    from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory

    ts = jazzy_typestore()
    new = TypestoreFactory(ts)
    sink = BagSink(path)
    sink.add_topic("/t/truth/odom", "nav_msgs/msg/Odometry", [bag_qos(qos.STATE)])
    for k in range(100):
        m = codec.truth_to_msg(new, "t", k, 0.1, [float(k), 0.0, 30.0, 0.0])
        sink.write("/t/truth/odom", 1_700_000_000 * 10**9 + k * 20_000_000, ts.serialize_cdr(m, m.__msgtype__))
    sink.close()
    return next(path.glob("*.mcap"))


def test_clock_from_header_plays_flight_seconds_from_a_bare_mcap(tmp_path, domain):
    bare = _lockstep_like_bag(tmp_path / "lockstep")
    sub = subprocess.Popen([PY, "-c", SUB], env=_env(domain), stdout=subprocess.PIPE, text=True)
    res = subprocess.run([str(ROOT / "scripts/replay.sh"), str(bare), "--clock-from", "header", "--start-offset", "2",
                          "--duration", "3", "--wait-subscribers", "20"], env=_env(domain), capture_output=True,
                         text=True, timeout=90)
    assert res.returncode == 0, res.stderr
    got = json.loads(sub.communicate(timeout=60)[0].strip().splitlines()[-1])
    assert [s for s, _ in got] == [k * 100_000_000 for k in range(20, 50)]  # flight seconds [2, 5)
    span = got[-1][1] - got[0][1]
    assert span >= 2.8, f"played 2.9 s of flight in {span:.2f} s of wall time (by bag time it would be 0.58 s)"


def test_a_late_clock_subscriber_of_a_replay_gets_the_live_depth(tmp_path, domain):
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock

    from nmpc_formation.bag.player_node import PlayerNode, PlayOptions
    from nmpc_formation.bag.reader import BagReader
    from nmpc_formation.interfaces.qos import Durability, History, QosSpec, Reliability

    seen = QosSpec(History.UNKNOWN, 0, Reliability.RELIABLE, Durability.TRANSIENT_LOCAL)  # what discovery reports
    sink = BagSink(tmp_path / "clock")
    sink.add_topic("/clock", "rosgraph_msgs/msg/Clock", [bag_qos(seen)])
    for k in range(300):
        raw = bytes.fromhex("00010000") + k.to_bytes(4, "little") + (0).to_bytes(4, "little")
        sink.write("/clock", k * 1_000_000, raw)
    sink.close()
    rclpy.init()
    try:
        with BagReader(tmp_path / "clock") as reader:
            player = PlayerNode(reader, PlayOptions(bag=str(tmp_path / "clock"), clock=True, rate=10.0))
            assert player.play(lambda: False) == 300
            late = Node("late_clock_subscriber")
            got: list[int] = []
            late.create_subscription(Clock, "/clock", lambda m: got.append(m.clock.sec),
                                     QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL))
            end = time.monotonic() + 3.0
            while time.monotonic() < end:
                rclpy.spin_once(late, timeout_sec=0.05)
                rclpy.spin_once(player, timeout_sec=0.0)
            late.destroy_node()
            player.destroy_node()
    finally:
        rclpy.try_shutdown()
    assert got == list(range(290, 300)), got  # the live /clock depth (10), the newest, not 300 stale ones


@pytest.mark.parametrize(("params", "key", "shown"), [
    (["compression:=lz4"], "compression", "'lz4'"), (["flush_period_s:=-1.0"], "flush_period_s", "-1.0"),
    (["max_bag_duration_s:=abc"], "max_bag_duration_s", "'abc'"),
    (["max_bag_size_mib:=-2.0"], "max_bag_size_mib", "-2.0"),
    (["storage:=sqlite3", "compression:=zstd"], "compression", "'zstd'")])
def test_bad_writing_parameter_of_the_recorder_is_one_line(tmp_path, domain, params, key, shown):
    import rclpy

    from nmpc_formation.bag.errors import BagError
    from nmpc_formation.bag.recorder_node import RecorderNode

    args = ["recorder", "--ros-args", "-p", f"path:={tmp_path / 'bag'}"]
    for p in params:
        args += ["-p", p]
    rclpy.init(args=args)
    try:
        with pytest.raises(BagError) as e:
            RecorderNode()
    finally:
        rclpy.try_shutdown()
    line = str(e.value)
    assert "\n" not in line and f"parameter '{key}' = {shown}: must be" in line, line
    assert not (tmp_path / "bag").exists()
