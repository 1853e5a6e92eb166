"""formation-bag on hostile files (issue 25): each file is made here from a small bag of 100 /clock and 100
/chatter messages in 10 chunks, then damaged as the issue did. Asserted: exit codes, message counts, the
bytes of the files kept, one line per refusal."""

from __future__ import annotations

import csv
import os
import sqlite3
import struct
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from nmpc_formation.bag import reindex as reindex_module
from nmpc_formation.bag.files import MAX_METADATA_BYTES
from nmpc_formation.bag.reader import jazzy_typestore
from nmpc_formation.bag.sink import BagSink
from nmpc_formation.cli.bag import main

N = 100
"""Messages per topic of the small bag."""
STORE = jazzy_typestore()


def clock_msg(i: int) -> bytes:
    ns = i * 10**8
    t = STORE.types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    return bytes(STORE.serialize_cdr(STORE.types["rosgraph_msgs/msg/Clock"](clock=t), "rosgraph_msgs/msg/Clock"))


def text_msg(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data=f"hello {i:04d}"), "std_msgs/msg/String"))


def small_bag(path: Path, clock: dict[int, bytes] | None = None, text: dict[int, bytes] | None = None) -> Path:
    """A bag folder of N /clock and N /chatter messages, a chunk every 10 steps; ``clock`` / ``text``: step ->
    bytes written instead of the true message."""
    sink = BagSink(path)
    sink.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    sink.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(N):
        sink.write("/clock", i * 10**8, (clock or {}).get(i, clock_msg(i)))
        sink.write("/chatter", i * 10**8 + 1, (text or {}).get(i, text_msg(i)))
        if i % 10 == 9:
            sink.flush()
    sink.close()
    return path


def data_file(bag: Path) -> Path:
    return next(bag.glob("*.mcap"))


def mcap_indexed_count(path: Path) -> int:
    with path.open("rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def rosbags_count(bag: Path) -> int:
    with Reader(bag) as r:
        return sum(1 for _ in r.messages())


def records(b: bytes | bytearray, start: int, end: int) -> Iterator[tuple[int, int]]:
    """(offset, opcode) of the MCAP records in b[start:end]."""
    while start + 9 <= end:
        op, n = b[start], struct.unpack_from("<Q", b, start + 1)[0]
        yield start, op
        start += 9 + n


def one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# --- reindex -------------------------------------------------------------------------------------------------

def test_reindex_keeps_every_message_of_a_file_whose_header_length_lies(tmp_path, capsys):
    bag = small_bag(tmp_path / "b")
    f = data_file(bag)
    b = bytearray(f.read_bytes())
    assert b[8] == 0x01  # the Header record after the magic
    struct.pack_into("<Q", b, 9, len(b))  # its length field now swallows the whole file
    f.write_bytes(bytes(b))
    assert mcap_indexed_count(f) == 2 * N  # mcap's indexed reader still reads every message
    assert main(["reindex", str(bag)]) == 0
    assert "200 messages, repaired" in capsys.readouterr().out
    assert mcap_indexed_count(f) == 2 * N and rosbags_count(bag) == 2 * N  # before the fix: 287 bytes, 0 messages


def test_reindex_leaves_a_file_untouched_when_the_rewrite_would_hold_fewer(tmp_path, capsys, monkeypatch):
    bag = small_bag(tmp_path / "b")
    f = data_file(bag)
    f.write_bytes(f.read_bytes()[:-200])  # cut in the summary: unfinished, every chunk whole
    before = f.read_bytes()
    real = reindex_module._write_mcap

    def lossy(found, tmp):  # a rewrite that loses half of what it was given
        found.messages = found.messages[: len(found.messages) // 2]
        return real(found, tmp)

    monkeypatch.setattr(reindex_module, "_write_mcap", lossy)
    assert main(["reindex", str(bag)]) == 2
    err = one_line(capsys.readouterr().err)
    assert "left untouched" in err and "100 readable messages" in err and "holds 200" in err
    assert f.read_bytes() == before and not list(bag.glob("*.reindex"))


@pytest.mark.parametrize("size", [10, 11, 12])
def test_reindex_of_an_mcap_cut_to_a_few_bytes_is_one_line(tmp_path, capsys, size):
    f = tmp_path / "cut.mcap"
    f.write_bytes(data_file(small_bag(tmp_path / "b")).read_bytes()[:size])
    assert main(["reindex", str(f)]) == 2  # before the fix: struct.error traceback
    assert "too short to hold the MCAP magic and header" in one_line(capsys.readouterr().err)
    assert f.stat().st_size == size


@pytest.mark.parametrize("how", ["dev_zero", "oversize"])
def test_metadata_yaml_that_cannot_be_bounded_is_refused(tmp_path, capsys, how):
    bag = small_bag(tmp_path / "b")
    meta = bag / "metadata.yaml"
    meta.unlink()
    if how == "dev_zero":
        meta.symlink_to("/dev/zero")  # before the fix: reindex read it without end (23.2 GB in the issue)
    else:
        with meta.open("wb") as fh:  # sparse: MAX + 1 bytes of zeros
            fh.truncate(MAX_METADATA_BYTES + 1)
    for command in ("reindex", "info"):
        assert main([command, str(bag)]) == 2
        err = one_line(capsys.readouterr().err)
        assert "metadata.yaml" in err and ("not a regular file" if how == "dev_zero" else "more than") in err
    assert meta.is_symlink() == (how == "dev_zero")  # left as it was


@pytest.mark.parametrize("kind", ["empty", "no_tables", "foreign_tables"])
def test_a_bare_db3_that_is_no_bag_is_said_so(tmp_path, capsys, kind):
    f = tmp_path / "x.db3"
    f.write_bytes(b"")
    if kind != "empty":
        conn = sqlite3.connect(f)
        conn.execute("CREATE TABLE notes(a)")
        if kind == "foreign_tables":
            conn.execute("CREATE TABLE messages(a)")
            conn.execute("CREATE TABLE topics(a)")
        conn.commit()
        conn.close()
    before = f.read_bytes()
    assert main(["reindex", str(f)]) == 2  # before the fix (foreign_tables): "0 messages, complete, unchanged"
    assert "not a rosbag2 sqlite3 file" in one_line(capsys.readouterr().err)
    assert f.read_bytes() == before


# --- info --------------------------------------------------------------------------------------------------

def info_fields(out: str) -> dict[str, str]:
    return {ln[:19].rstrip(": "): ln[19:] for ln in out.splitlines() if ln[:19].strip()}


def test_info_of_a_sound_bag_says_so(tmp_path, capsys):
    assert main(["info", str(small_bag(tmp_path / "b"))]) == 0
    fields = info_fields(capsys.readouterr().out)
    assert fields["Check"] == "sound: 200 messages read, each decodes as its type, counts as declared"
    assert fields["Sim time"].startswith("0.000 s to 9.900 s")


@pytest.mark.parametrize("where", ["file", "topic"])
def test_info_counts_a_declared_count_that_is_not_there(tmp_path, capsys, where):
    bag = small_bag(tmp_path / "b")
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    info = doc["rosbag2_bagfile_information"]
    if where == "file":
        info["files"][0]["message_count"] = 1e20
    else:
        info["topics_with_message_count"][0]["message_count"] = 10**20
    meta.write_text(yaml.safe_dump(doc))
    assert main(["info", str(bag)]) == 1  # before the fix: exit 0
    cap = capsys.readouterr()
    assert info_fields(cap.out)["Check"].startswith("damaged: ")
    err = one_line(cap.err)
    want = "1e+20 messages declared, 200 read" if where == "file" else "100000000000000000000 declared, 100 read"
    assert want in err


def test_info_counts_messages_of_the_wrong_type_and_keeps_them_out_of_the_sim_time(tmp_path, capsys):
    wrong = {i: text_msg(i) for i in range(N)}  # a String where a Clock is declared
    bag = small_bag(tmp_path / "b", clock=wrong)
    assert main(["info", str(bag)]) == 1  # before the fix: exit 0
    cap = capsys.readouterr()
    fields = info_fields(cap.out)
    assert "Sim time" not in fields
    assert "100 messages do not decode as their declared type (/clock: 100)" in one_line(cap.err)


def test_info_counts_half_garbage_messages(tmp_path, capsys):
    bad_clock = {i: clock_msg(i)[:8] + b"\xff\xff\xff\xff" for i in range(1, N, 2)}  # nanosec 2^32 - 1: no time
    bad_text = {i: text_msg(i)[:4] + b"\xff\xff\xff\x7f" + text_msg(i)[8:] for i in range(1, N, 2)}  # length 2^31
    bag = small_bag(tmp_path / "b", clock=bad_clock, text=bad_text)
    assert main(["info", str(bag)]) == 1  # before the fix: exit 0
    err = one_line(capsys.readouterr().err)
    assert "50 messages do not decode as their declared type (/chatter: 50)" in err
    assert "50 messages have no valid stamp (/clock: 50)" in err


# --- export ------------------------------------------------------------------------------------------------

def test_export_counts_what_a_damaged_chunk_hides(tmp_path, capsys):
    bag = small_bag(tmp_path / "b")
    f = data_file(bag)
    b = bytearray(f.read_bytes())
    chunk = next(off for off, op in records(b, 8, len(b)) if op == 0x06)
    p = chunk + 9 + 24 + 4
    p += 4 + struct.unpack_from("<I", b, p)[0]  # the compression string
    start = p + 8
    end = start + struct.unpack_from("<Q", b, p)[0]
    inner = [(off, op) for off, op in records(b, start, end)]
    last_channel = max(off for off, op in inner if op == 0x04)
    hidden = sum(1 for off, op in inner if op == 0x05 and off > last_channel)
    struct.pack_into("<Q", b, last_channel + 1, 2**62)  # the rest of the chunk is skipped by rosbags
    f.write_bytes(bytes(b))
    out = tmp_path / "csv"
    assert main(["export", str(bag), "--csv", str(out), "--no-derived"]) == 1  # before the fix: exit 0
    rows = 0
    for name in ("clock.csv", "chatter.csv"):
        with (out / "topics" / name).open() as fh:
            rows += sum(1 for _ in csv.DictReader(fh))
    assert hidden > 0 and rows == 2 * N - hidden
    cap = capsys.readouterr()
    assert f"export: {rows} messages of 2 topics" in cap.out
    assert f"200 messages declared, {rows} read" in one_line(cap.err)


def test_file_checks_follow_links_to_regular_files(tmp_path, capsys):
    """A metadata.yaml linked to a regular file is read as before."""
    bag = small_bag(tmp_path / "b")
    meta = bag / "metadata.yaml"
    real = tmp_path / "elsewhere.yaml"
    os.replace(meta, real)
    meta.symlink_to(real)
    assert main(["info", str(bag)]) == 0
    capsys.readouterr()


def test_a_type_nobody_defines_is_not_checked_nor_damage_but_export_counts_it(tmp_path, capsys):
    """A foreign type recorded without a definition: info says it is not checked (exit 0), export that it is not
    exported (exit 1); before, export stopped at its first message (exit 2)."""
    sink = BagSink(tmp_path / "b")
    sink.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    sink.add_topic("/foreign", "their_pkg/msg/Thing")
    for i in range(10):
        sink.write("/clock", i * 10**8, clock_msg(i))
        sink.write("/foreign", i * 10**8 + 1, b"\x00\x01\x00\x00" + bytes(8))
    sink.close()
    assert main(["info", str(tmp_path / "b")]) == 0
    check = info_fields(capsys.readouterr().out)["Check"]
    assert check == ("sound: 20 messages read, each decodes as its type, counts as declared; 10 messages of a type "
                     "without a definition not checked (/foreign: 10)")
    assert main(["export", str(tmp_path / "b"), "--csv", str(tmp_path / "csv"), "--no-derived"]) == 1
    cap = capsys.readouterr()
    assert "export: 10 messages of 2 topics" in cap.out
    assert "10 messages of a type without a definition not exported" in one_line(cap.err)


def test_a_read_error_half_way_is_counted_with_what_came_before(tmp_path, capsys):
    """A message record inside the 6th chunk claims 2^62 bytes: rosbags stops there. info and export count what
    was read and say where reading stopped (exit 1; before: exit 2 and nothing exported)."""
    bag = small_bag(tmp_path / "b")
    f = data_file(bag)
    b = bytearray(f.read_bytes())
    chunk = [off for off, op in records(b, 8, len(b)) if op == 0x06][5]
    p = chunk + 9 + 24 + 4
    p += 4 + struct.unpack_from("<I", b, p)[0]
    start = p + 8
    first_message = next(off for off, op in records(b, start, start + struct.unpack_from("<Q", b, p)[0])
                         if op == 0x05)
    struct.pack_into("<Q", b, first_message + 1, 2**62)
    f.write_bytes(bytes(b))
    assert main(["info", str(bag)]) == 1
    err = one_line(capsys.readouterr().err)
    assert "reading stopped early (Truncated record" in err and "200 messages declared, 100 read" in err
    assert main(["export", str(bag), "--csv", str(tmp_path / "csv"), "--no-derived"]) == 1
    assert "export: 100 messages of 2 topics" in capsys.readouterr().out
