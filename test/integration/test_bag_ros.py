"""Recorder and player as real processes in an isolated DDS domain: what crossed the wire is in the bag."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from nmpc_formation.bag import BagError, open_bag
from support.paths import ROOT

pytestmark = pytest.mark.ros

PY = sys.executable


@pytest.fixture(scope="module")
def ros_env(module_domain):
    """The environment of the module's reserved domain (localhost discovery only, no static peers)."""
    env = dict(module_domain.env)
    env.pop("ROS_STATIC_PEERS", None)
    return env


PUBLISHER = textwrap.dedent('''
    import json, sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from std_msgs.msg import String
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from geometry_msgs.msg import AccelStamped
    n_main, n_late, wait_all = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "all"
    rclpy.init()
    node = Node("test_publisher")
    counts = {}
    def wait(pub, what):
        if not wait_all and what != "odom":
            return
        end = time.monotonic() + 20
        while pub.get_subscription_count() < 1:
            if time.monotonic() > end:
                sys.exit("no subscriber on " + what)
            time.sleep(0.02)
    lat = node.create_publisher(String, "/scenario", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    lat.publish(String(data="name: test"))  # before anyone listens: the recorder must get it (latched)
    counts["/scenario"] = 1
    odo = node.create_publisher(Odometry, "/t/truth/odom", 10)
    pol = node.create_publisher(JointState, "/t/sensors/polar", QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    wait(odo, "odom"); wait(pol, "polar")
    time.sleep(0.3)
    for i in range(n_main):
        m = Odometry(); m.header.stamp.sec = i; m.pose.pose.position.x = float(i); odo.publish(m)
        j = JointState(); j.name = ["a/range"]; j.position = [float(i)]; pol.publish(j)
        time.sleep(0.002)
    counts["/t/truth/odom"] = counts["/t/sensors/polar"] = n_main
    late = node.create_publisher(AccelStamped, "/t/cmd_accel", 10)  # a topic that appears mid-recording
    wait(late, "late")
    time.sleep(0.3)
    for i in range(n_late):
        a = AccelStamped(); a.accel.linear.x = float(i); late.publish(a)
        time.sleep(0.002)
    counts["/t/cmd_accel"] = n_late
    time.sleep(0.5)
    print(json.dumps(counts), flush=True)
    node.destroy_node(); rclpy.try_shutdown()
''')

TYPES = {"/scenario": "std_msgs/msg/String", "/t/truth/odom": "nav_msgs/msg/Odometry",
         "/t/sensors/polar": "sensor_msgs/msg/JointState", "/t/cmd_accel": "geometry_msgs/msg/AccelStamped"}


def start_recorder(env, path, *params):
    args = [PY, "-m", "nmpc_formation.bag.recorder_node", "--ros-args", "-p", f"path:={path}"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop(proc, sig=signal.SIGINT, timeout=20):
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def publish(env, n_main, n_late, wait="all"):
    res = subprocess.run([PY, "-c", PUBLISHER, str(n_main), str(n_late), wait], env=env, capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def record(env, path, *params, n_main=400, n_late=60, sig=signal.SIGINT, wait="all"):
    rec = start_recorder(env, path, *params)
    try:
        published = publish(env, n_main, n_late, wait)
    except BaseException:
        rec.kill()
        raise
    rc, _, err = stop(rec, sig)
    assert rc == 0, err
    return published


@pytest.mark.parametrize("storage,sig", [("mcap", signal.SIGINT), ("sqlite3", signal.SIGTERM)])
def test_recorder_keeps_every_message_type_and_qos(tmp_path, ros_env, storage, sig):
    bag = tmp_path / f"rec_{storage}"
    published = record(ros_env, bag, f"storage:={storage}", sig=sig)
    assert published == {"/scenario": 1, "/t/truth/odom": 400, "/t/sensors/polar": 400, "/t/cmd_accel": 60}
    with open_bag(bag) as r:
        info = r.info
        assert info.storage == storage
        recorded = {t: s.count for t, s in info.topics.items() if t in TYPES}
        assert recorded == published
        for t, ty in TYPES.items():
            assert info.topics[t].msgtype == ty
        assert info.topics["/t/sensors/polar"].offered_qos[0].reliability.name == "BEST_EFFORT"
        assert info.topics["/t/truth/odom"].offered_qos[0].reliability.name == "RELIABLE"
        assert info.topics["/scenario"].offered_qos[0].durability.name == "TRANSIENT_LOCAL"
        xs = [r.decode(raw, c.msgtype).pose.pose.position.x for c, _, raw in r.messages(["/t/truth/odom"])]
        assert xs == [float(i) for i in range(400)]  # in order, none lost, none doubled
    meta = (bag / "metadata.yaml").read_text()
    assert "message_count: 400" in meta and "type_description_hash" in meta
    if storage == "mcap":
        from mcap.reader import make_reader

        with open(next(bag.glob("*.mcap")), "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            chans = {c.id: c for c in summary.channels.values()}
            schemas = {s.id: s.name for s in summary.schemas.values()}
            counts = {chans[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
            assert {t: counts[t] for t in TYPES} == published
            assert {chans[c].topic: schemas[chans[c].schema_id] for c in chans if chans[c].topic in TYPES} == TYPES
            assert all(chans[c].message_encoding == "cdr" for c in chans)
            n = sum(1 for _ in reader.iter_messages(topics=["/t/cmd_accel"]))
            assert n == 60


def test_recorder_chosen_topics_only(tmp_path, ros_env):
    bag = tmp_path / "chosen"
    record(ros_env, bag, "topics:=['/t/truth/odom', '/scenario']", n_main=100, n_late=10, wait="odom")
    with open_bag(bag) as r:
        assert {t: s.count for t, s in r.info.topics.items()} == {"/t/truth/odom": 100, "/scenario": 1}


def test_recorder_refuses_existing_bag(tmp_path, ros_env):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "metadata.yaml").write_text("keep me")
    proc = start_recorder(ros_env, tmp_path / "old")
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "overwrite:=true" in lines[0] and str(tmp_path / "old") in lines[0]
    assert (tmp_path / "old" / "metadata.yaml").read_text() == "keep me"


def test_killed_recorder_leaves_a_bag_that_says_truncated(tmp_path, ros_env):
    bag = tmp_path / "killed"
    rec = start_recorder(ros_env, bag)
    publish(ros_env, 100, 1)
    stop(rec, signal.SIGKILL)
    with pytest.raises(BagError, match="truncated"):
        open_bag(bag)
    res = subprocess.run([PY, "-m", "nmpc_formation.bag.report", str(bag), "--out", str(tmp_path / "o")],
                         env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "truncated" in res.stderr
    assert "Traceback" not in res.stderr


SUBSCRIBER = textwrap.dedent('''
    import json, sys, time
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from std_msgs.msg import String
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    rclpy.init()
    node = Node("test_subscriber")
    got = {"scenario": [], "odom": [], "clock": 0}
    node.create_subscription(String, "/scenario", lambda m: got["scenario"].append(m.data),
                             QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    node.create_subscription(Odometry, sys.argv[1], lambda m: got["odom"].append(m.pose.pose.position.x), 1000)
    node.create_subscription(Clock, "/clock", lambda m: got.__setitem__("clock", got["clock"] + 1), 1000)
    end = time.monotonic() + float(sys.argv[2])
    want = int(sys.argv[3])
    done_at = None
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if done_at is None and len(got["odom"]) >= want:
            done_at = time.monotonic()
        if done_at is not None and time.monotonic() - done_at > 0.5:  # anything beyond what we expect?
            break
    print(json.dumps(got), flush=True)
''')


def test_replay_with_remap_offset_and_rate(tmp_path, ros_env):
    bag = tmp_path / "src"
    record(ros_env, bag, n_main=200, n_late=5)
    with open_bag(bag) as r:
        t = [ts for _, ts, _ in r.messages(["/t/truth/odom"])]
        start = r.info.start_ns
    # the 101st odometry message on: the cut halfway between two receive times, not 0.1 ms before one (a loaded
    # machine records two messages closer than that, and the cut then let one more through)
    offset = ((t[99] + t[100]) / 2 - start) * 1e-9
    sub = subprocess.Popen([PY, "-c", SUBSCRIBER, "/moved/odom", "20", "100"], env=ros_env, stdout=subprocess.PIPE,
                           text=True)
    res = subprocess.run([str(ROOT / "scripts/replay.sh"), str(bag), "--remap", "/t/truth/odom:=/moved/odom",
                          "--start-offset", f"{offset:.9f}", "--rate", "4", "--topics", "/t/truth/odom", "/scenario",
                          "--wait-subscribers", "10"], env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert "published" in res.stderr
    out, _ = sub.communicate(timeout=30)
    got = json.loads(out.strip().splitlines()[-1])
    assert got["odom"] == [float(i) for i in range(100, 200)]
    assert got["scenario"] == ["name: test"]  # latched, recorded before the offset, still delivered
    assert got["clock"] == 0  # no --clock: no clock
    # no waiting out the subscriber timeout: every played topic had its subscriber (the player says so when it
    # gives up waiting; asserted on that line, not on wall time, which a loaded or fresh machine stretches)
    assert "no subscriber after" not in res.stderr, res.stderr
    # --clock on a bag without /clock: a clock from the bag times; --duration cuts the bag short
    span = (t[-1] - t[0]) * 1e-9
    sub = subprocess.Popen([PY, "-c", SUBSCRIBER, "/t/truth/odom", "20", "50"], env=ros_env, stdout=subprocess.PIPE,
                           text=True)
    res = subprocess.run([str(ROOT / "scripts/replay.sh"), str(bag), "--clock", "--duration", f"{((t[49] + t[50]) / 2 - start) * 1e-9:.9f}",
                          "--topics", "/t/truth/odom", "--wait-subscribers", "10"], env=ros_env, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    out, _ = sub.communicate(timeout=30)
    got = json.loads(out.strip().splitlines()[-1])
    assert got["odom"] == [float(i) for i in range(50)]
    assert 1 <= got["clock"] <= 50 and span > 0


@pytest.mark.parametrize("bad", ["missing", "not_a_bag", "truncated"])
def test_replay_of_a_bad_bag_is_one_line(tmp_path, ros_env, bad):
    p = tmp_path / bad
    if bad == "not_a_bag":
        p.mkdir()
        (p / "x.txt").write_text("x")
    elif bad == "truncated":
        p.mkdir()
        (p / "rec_0.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    res = subprocess.run([str(ROOT / "scripts/replay.sh"), str(p)], env=ros_env, capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(p) in lines[0] and "Traceback" not in res.stderr


def short_scenario(path: Path) -> Path:
    """The paper scenario cut to 6 s, three 2 s missions, a 2 s horizon."""
    import yaml

    data = yaml.safe_load((ROOT / "config/scenarios/paper.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 6.0
    data["controller"]["horizon_steps"] = 20
    for i, m in enumerate(data["missions"]):
        m["start_s"], m["end_s"] = 2.0 * i, 2.0 * (i + 1)
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_record_a_run_then_refly_a_follower_identically(tmp_path, ros_env, domain_id):
    from nmpc_formation.bag import load_run

    sc = short_scenario(tmp_path / "short.yaml")
    bag = tmp_path / "short_nmpcf"
    env = {k: v for k, v in ros_env.items() if k != "ROS_DOMAIN_ID"}  # the launcher reserves its own
    run = subprocess.run([str(ROOT / "scripts/run_formation.sh"), "--scenario", str(sc), "--mode", "nmpcf",
                          "--record", str(bag), "--log-dir", str(tmp_path / "logs")], env=env, capture_output=True,
                         text=True, timeout=180)
    assert run.returncode == 0, run.stdout + run.stderr
    with open_bag(bag) as r:
        counts = {t: s.count for t, s in r.info.topics.items()}
    for v in ("leader", "F1", "F2"):
        assert counts[f"/{v}/truth/odom"] == 61 and counts[f"/{v}/cmd_accel"] == 60
    for f in ("F1", "F2"):
        assert counts[f"/{f}/sensors/nav"] == 61 and counts[f"/{f}/sensors/polar"] == 61
    assert counts["/scenario"] == 1 and counts["/clock"] == 61
    # the table the launcher printed (from the simulator) is the one the bag gives
    from nmpc_formation.core.metrics import format_table, mission_metrics

    b = load_run(bag)
    assert b.mode == "nmpcf" and b.missing == {}
    table = format_table(b.scenario, mission_metrics(b.scenario, b.states, b.commands), "nmpcf")
    for line in table.splitlines()[2:]:
        assert line in run.stdout
    bad = subprocess.run([str(ROOT / "scripts/replay_follower.sh"), str(bag), "F2", "--domain-id", "999"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--domain-id 999: must be in 0..232" in bad.stderr.splitlines()[-1]
    # the replay in a domain of our choosing (--domain-id; ROS_DOMAIN_ID would be used the same way)
    res = subprocess.run([str(ROOT / "scripts/replay_follower.sh"), str(bag), "F2", "--domain-id", str(domain_id)],
                         env=env, capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "60 of 60 recorded commands compared, largest difference 0 m/s^2" in res.stdout


def test_replay_never_publishes_what_does_not_decode(tmp_path, ros_env):
    """Issue 25: half the /chatter messages are not Strings (a length of 2^31): they are counted, not published."""
    from nmpc_formation.bag.reader import jazzy_typestore
    from nmpc_formation.bag.sink import BagSink

    store = jazzy_typestore()
    sink = BagSink(tmp_path / "half")
    sink.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(100):
        raw = bytes(store.serialize_cdr(store.types["std_msgs/msg/String"](data=f"m {i:03d}"), "std_msgs/msg/String"))
        sink.write("/chatter", i * 10**7, raw if i % 2 == 0 else raw[:4] + b"\xff\xff\xff\x7f" + raw[8:])
    sink.close()
    res = subprocess.run([str(ROOT / "scripts/replay.sh"), str(tmp_path / "half"), "--rate", "10"], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1, res.stderr  # before the fix: 0, and all 100 published
    assert "published 50 messages" in res.stderr
    refusal = [ln for ln in res.stderr.splitlines() if ln.startswith("replay: ")]
    assert len(refusal) == 1 and "refused 50 messages" in refusal[0] and "/chatter: 50" in refusal[0]
