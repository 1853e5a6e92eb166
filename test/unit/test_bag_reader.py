"""Bags that cannot be read give one line naming the path and why: missing, not a bag, truncated."""

from __future__ import annotations

import pytest
import yaml

from nmpc_formation.bag import BagContentError, BagError, load_run, open_bag, series_to_bag
from nmpc_formation.bag.sink import BagSink
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

from test_bag_series import short_text


@pytest.fixture(scope="module")
def bag_dir(tmp_path_factory):
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    path = tmp_path_factory.mktemp("bags") / "good"
    series_to_bag(run_scenario(sc, "nmpcf-zero"), sc, text, path)
    return path


def one_line(exc: pytest.ExceptionInfo, *parts: str) -> str:
    text = str(exc.value)
    assert "\n" not in text
    for p in parts:
        assert p in text
    return text


def test_missing_path(tmp_path):
    with pytest.raises(BagError) as e:
        open_bag(tmp_path / "nope")
    one_line(e, str(tmp_path / "nope"), "does not exist")


def test_folder_that_is_not_a_bag(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(BagError) as e:
        open_bag(tmp_path)
    one_line(e, str(tmp_path), "not a rosbag2 bag")


def test_bare_mcap_file_opens_on_its_own(bag_dir):
    """As ros2 bag does: one .mcap without metadata.yaml is a bag (its summary says what metadata.yaml would)."""
    f = next(bag_dir.glob("*.mcap"))
    with open_bag(bag_dir) as whole, open_bag(f) as bare:
        assert bare.info.storage == "mcap" and bare.info.files == (f,)
        assert {t: s.count for t, s in bare.info.topics.items()} == {t: s.count for t, s in whole.info.topics.items()}
        assert [ts for _, ts, _ in bare.messages()] == [ts for _, ts, _ in whole.messages()]


def test_bare_file_cut_short_names_reindex(tmp_path, bag_dir):
    data = next(bag_dir.glob("*.mcap")).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError) as e:
        open_bag(cut)
    one_line(e, str(cut), "formation-bag reindex")


def test_recording_never_closed(tmp_path, bag_dir):
    """A recorder killed mid-write leaves a data file and no metadata.yaml."""
    cut = tmp_path / "cut"
    cut.mkdir()
    data = next(bag_dir.glob("*.mcap")).read_bytes()
    (cut / "cut_0.mcap").write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError) as e:
        open_bag(cut)
    one_line(e, str(cut), "truncated", "no metadata.yaml", f"formation-bag reindex {cut}")


def test_data_file_cut_short_under_complete_metadata(tmp_path, bag_dir):
    cut = tmp_path / "good"
    cut.mkdir()
    (cut / "metadata.yaml").write_bytes((bag_dir / "metadata.yaml").read_bytes())
    src = next(bag_dir.glob("*.mcap"))
    data = src.read_bytes()
    (cut / src.name).write_bytes(data[: len(data) // 3])
    with pytest.raises(BagError) as e:
        with open_bag(cut) as r:
            sum(1 for _ in r.messages())
    one_line(e, str(cut), "truncated")


def test_foreign_file_under_a_bag_name(tmp_path, bag_dir):
    bad = tmp_path / "good"
    bad.mkdir()
    (bad / "metadata.yaml").write_bytes((bag_dir / "metadata.yaml").read_bytes())
    (bad / next(bag_dir.glob("*.mcap")).name).write_bytes(b"this is not mcap at all" * 10)
    with pytest.raises(BagError) as e:
        with open_bag(bad) as r:
            sum(1 for _ in r.messages())
    one_line(e, str(bad))


def test_bag_without_scenario_is_named(tmp_path):
    sink = BagSink(tmp_path / "empty")
    sink.add_topic("/chatter", "std_msgs/msg/String")
    sink.write("/chatter", 1, b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00")
    sink.close()
    with pytest.raises(BagContentError) as e:
        load_run(tmp_path / "empty")
    one_line(e, "/scenario")


def test_sink_refuses_to_overwrite_and_only_removes_bags(tmp_path, bag_dir):
    with pytest.raises(BagError) as e:
        BagSink(bag_dir)
    one_line(e, str(bag_dir), "overwrite:=true")
    other = tmp_path / "mine"
    other.mkdir()
    (other / "thesis.tex").write_text("precious")
    with pytest.raises(BagError) as e:
        BagSink(other, overwrite=True)
    one_line(e, "not a bag")
    assert (other / "thesis.tex").read_text() == "precious"
    copy = tmp_path / "copy"
    copy.mkdir()
    for f in bag_dir.iterdir():
        (copy / f.name).write_bytes(f.read_bytes())
    sink = BagSink(copy, storage="sqlite3", overwrite=True)
    sink.close()
    with open_bag(copy) as r:
        assert r.info.storage == "sqlite3" and r.info.message_count == 0
