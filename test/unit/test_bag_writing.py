"""The recorder's writer (no ROS): split files, zstd, bounded loss when the writing process is SIGKILLed, and
``reindex`` making what is left readable by rosbags and by mcap's indexed reader."""

from __future__ import annotations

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
from test_bag_series import short_text

from nmpc_formation.bag import BagError, open_bag, series_to_bag
from nmpc_formation.bag.reindex import reindex
from nmpc_formation.bag.sink import BagSink, SinkOptions
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.interfaces.qos import CLOCK, SCENARIO
from nmpc_formation.interfaces.rosbags_adapter import bag_qos

RAW = bytes.fromhex("00010000") + (8).to_bytes(4, "little") + b"msg%04d\x00"  # a std_msgs/String, 'msgNNNN'


def string_msg(i: int) -> bytes:
    return RAW.replace(b"%04d", b"%04d" % i)


def mcap_indexed_count(bag: Path) -> int:
    """Messages of every .mcap of the bag by mcap's indexed (summary) reader."""
    n = 0
    for f in sorted(bag.glob("*.mcap")):
        with f.open("rb") as fh:
            r = make_reader(fh)
            assert r.get_summary() is not None, f
            n += sum(1 for _ in r.iter_messages())
    return n


def rosbags_messages(bag: Path) -> list[tuple[str, int, bytes]]:
    with Reader(bag) as r:
        return [(c.topic, t, bytes(d)) for c, t, d in r.messages()]


@pytest.mark.parametrize(("storage", "compression", "split"), [
    ("mcap", "none", {}), ("mcap", "zstd", {"max_bag_duration_s": 1.0}), ("mcap", "none", {"max_bag_size_mib": 0.01}),
    ("sqlite3", "none", {"max_bag_duration_s": 1.0}), ("sqlite3", "none", {})])
def test_split_files_are_one_bag_to_every_reader(tmp_path, storage, compression, split):
    bag = tmp_path / "b"
    sink = BagSink(bag, storage, options=SinkOptions(compression=compression, **split))
    sink.add_topic("/chatter", "std_msgs/msg/String", [bag_qos(SCENARIO)])
    sink.add_topic("/clock", "rosgraph_msgs/msg/Clock", [bag_qos(CLOCK)])
    for i in range(300):  # 3 s of bag time at 100 Hz
        sink.write("/chatter", 10**9 + i * 10**7, string_msg(i))
    sink.close()
    files = sorted(p.name for p in bag.iterdir() if p.suffix in (".mcap", ".db3"))
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == [f"b_{i}.{'mcap' if storage == 'mcap' else 'db3'}" for i in range(len(files))]
    assert sorted(meta["relative_file_paths"]) == files
    if "max_bag_duration_s" in split:
        assert [f["message_count"] for f in meta["files"]] == [100, 100, 100]
    elif "max_bag_size_mib" in split:
        assert len(files) > 1 and sum(f["message_count"] for f in meta["files"]) == 300
    else:
        assert len(files) == 1
    assert meta["message_count"] == 300 and meta["duration"]["nanoseconds"] == 299 * 10**7
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics["/chatter"]["message_count"] == 300 and topics["/clock"]["message_count"] == 0
    assert topics["/clock"]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    msgs = rosbags_messages(bag)
    assert [d for _, _, d in msgs] == [string_msg(i) for i in range(300)]
    assert [t for _, t, _ in msgs] == [10**9 + i * 10**7 for i in range(300)]
    if storage == "mcap":
        assert mcap_indexed_count(bag) == 300
    with open_bag(bag) as r:
        assert r.info.compression == ("zstd chunks" if compression == "zstd" else "")
        assert len(r.info.files) == len(files)


def test_zstd_shrinks_a_formation_run(tmp_path):
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    src = series_to_bag(run_scenario(sc, "nmpcf"), sc, text, tmp_path / "src")
    sizes = {}
    for comp in ("none", "zstd"):
        sink = BagSink(tmp_path / comp, options=SinkOptions(compression=comp))
        with open_bag(src) as r:
            for c in r.connections:
                sink.add_topic(c.topic, c.msgtype, c.ext.offered_qos_profiles)
            for c, t, raw in r.messages():
                sink.write(c.topic, t, raw)
        sink.close()
        sizes[comp] = sum(f.stat().st_size for f in (tmp_path / comp).glob("*.mcap"))
    assert sizes["zstd"] < 0.5 * sizes["none"], sizes


def test_sqlite3_with_zstd_is_refused(tmp_path):
    with pytest.raises(BagError, match="sqlite3"):
        BagSink(tmp_path / "x", "sqlite3", options=SinkOptions(compression="zstd"))


WRITER = textwrap.dedent('''
    import sys, time
    from nmpc_formation.bag.sink import BagSink, SinkOptions
    sink = BagSink(sys.argv[1], sys.argv[2], options=SinkOptions(max_bag_duration_s=float(sys.argv[3])))
    sink.add_topic("/chatter", "std_msgs/msg/String")
    raw = bytes.fromhex("00010000") + (8).to_bytes(4, "little") + b"msg%04d\\x00"
    print("open", flush=True)
    i = 0
    while True:  # 200 Hz, bag time = wall time
        sink.write("/chatter", time.time_ns(), raw.replace(b"%04d", b"%04d" % (i % 10000)))
        i += 1
        time.sleep(0.005)
''')


@pytest.mark.parametrize(("storage", "split"), [("mcap", 0.0), ("mcap", 1.0), ("sqlite3", 0.0), ("sqlite3", 1.0)])
def test_sigkilled_writer_loses_at_most_a_second_and_reindex_reads_the_rest(tmp_path, storage, split):
    bag = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(bag), storage, str(split)], stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
    time.sleep(2.5)
    os.kill(proc.pid, signal.SIGKILL)
    killed_at = time.time_ns()
    proc.wait(10)
    with pytest.raises(BagError, match="reindex"):
        open_bag(bag)
    reports, meta = reindex(bag)
    assert meta == bag / "metadata.yaml" and any(r.repaired for r in reports)
    msgs = rosbags_messages(bag)
    times = [t for _, t, _ in msgs]
    assert len(msgs) > 100
    assert [d for _, _, d in msgs] == [string_msg(i) for i in range(len(msgs))]  # a prefix: nothing lost inside
    lost_s = (killed_at - times[-1]) * 1e-9
    rate = (len(times) - 1) / ((times[-1] - times[0]) * 1e-9)
    assert lost_s <= 1.0, f"lost the last {lost_s:.3f} s ({lost_s * rate:.0f} messages at {rate:.0f} Hz)"
    doc = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    assert doc["message_count"] == len(msgs) == sum(f["message_count"] for f in doc["files"])
    assert doc["topics_with_message_count"][0]["message_count"] == len(msgs)
    assert doc["topics_with_message_count"][0]["topic_metadata"]["type"] == "std_msgs/msg/String"
    assert doc["topics_with_message_count"][0]["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert doc["starting_time"]["nanoseconds_since_epoch"] == times[0]
    assert doc["duration"]["nanoseconds"] == times[-1] - times[0]
    if split:
        assert len(doc["files"]) >= 2
    if storage == "mcap":
        assert mcap_indexed_count(bag) == len(msgs)
    else:
        assert not list(bag.glob("*-wal")) and not list(bag.glob("*-shm"))
    again, _ = reindex(bag)  # a second reindex finds every file complete and changes nothing
    assert not any(r.repaired for r in again) and sum(r.messages for r in again) == len(msgs)


def test_reindex_refuses_what_is_no_bag(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        reindex(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no .mcap or .db3"):
        reindex(tmp_path / "empty")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "x_0.mcap").write_bytes(b"not an mcap file at all" * 20)
    with pytest.raises(BagError) as e:
        reindex(tmp_path / "foreign")
    assert "x_0.mcap" in str(e.value) and "\n" not in str(e.value)


def test_reindex_keeps_custom_data_and_repairs_a_bare_file(tmp_path):
    bag = tmp_path / "b"
    sink = BagSink(bag, custom_data={"nmpc_formation.mode": "nmpcf"})
    sink.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(50):
        sink.write("/chatter", i * 10**7, string_msg(i))
    sink.close()
    before = (bag / "b_0.mcap").read_bytes()
    reports, meta = reindex(bag)
    assert [(r.name, r.messages, r.repaired) for r in reports] == [("b_0.mcap", 50, False)]
    assert (bag / "b_0.mcap").read_bytes() == before
    doc = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    assert doc["custom_data"] == {"nmpc_formation.mode": "nmpcf"} and doc["message_count"] == 50
    bare = tmp_path / "cut.mcap"
    bare.write_bytes(before[: len(before) * 2 // 3])  # cut inside the summary: every chunk is whole
    with pytest.raises(BagError, match="reindex"):
        open_bag(bare)
    reports, meta = reindex(bare)
    assert meta is None and reports[0].repaired and reports[0].messages == 50
    with open_bag(bare) as r:
        assert [d for _, _, d in r.messages()] == [string_msg(i) for i in range(50)]
