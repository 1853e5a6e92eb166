"""``formation-bag reindex BAG``: make a bag whose recorder was killed readable by every reader again.

Per data file (``<bag>_<i>.mcap`` / ``.db3``, or one bare file):

- MCAP without a valid summary: every complete record is read in order (schemas, channels, chunks,
  whose CRC is checked) up to the first incomplete one, which is where the kill struck; the messages
  are written again into a new file with chunk index, statistics and summary (the chunks' compression
  kept), which replaces the old one. A complete MCAP file is left as it is.
- sqlite3: a read-write open replays the WAL (``<file>-wal``: every transaction committed before the
  kill), which is checkpointed into the file; the journal goes back to DELETE (one self-contained
  file) and the metadata row is added if missing.

Then metadata.yaml is written from the files themselves: per file its start, duration and count, per
topic its type, serialization format, offered QoS (as the recorder stored them in the file) and type
hash, and the count over all files; ``custom_data`` of an earlier metadata.yaml is kept.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinition, MessageDefinitionFormat
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import McapReader, read_string
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

from .errors import BagError
from .metadata import VERSION, FileMeta, TopicMeta, metadata_document, write_metadata
from .reader import STORAGE_SUFFIX, jazzy_typestore, split_order
from .storage import TYPE_HASH_KEY, McapFile

__all__ = ["FileReport", "reindex"]

_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class FileReport:
    """What reindex did to one data file."""

    name: str
    messages: int
    repaired: bool
    """False: the file was complete and is unchanged."""
    note: str = ""


# --- MCAP ------------------------------------------------------------------------------------------------

def _mcap_complete(path: Path) -> bool:
    try:
        r = McapReader(path)
        r.open()
        r.close()
    except Exception:  # rosbags: ReaderError, struct and zstd errors on a cut file
        return False
    return True


def _salvage(path: Path) -> tuple[dict[int, Schema], dict[int, Channel], list[Message], str, int]:
    """(schemas, channels, messages in file order, chunk compression, bytes after the last whole record)."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    compression = ""
    size = path.stat().st_size
    good = 0
    with path.open("rb") as f:
        reader = StreamReader(f, emit_chunks=True, record_size_limit=max(size, 1))

        def records() -> Iterator[Any]:
            for rec in reader.records:
                if isinstance(rec, Chunk):
                    yield from breakup_chunk(rec, validate_crc=True)
                    nonlocal compression
                    compression = compression or rec.compression
                else:
                    yield rec

        try:
            for rec in records():
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    messages.append(rec)
                good = f.tell()
        except (McapError, ValueError, EOFError, OSError, KeyError):  # the cut: an incomplete or garbled record
            pass
    return schemas, channels, messages, compression, max(0, size - good)


def _channel_meta(ch: Channel) -> tuple[str, str]:
    """(offered QoS YAML text, type hash) of a channel's metadata."""
    return ch.metadata.get("offered_qos_profiles", ""), ch.metadata.get(TYPE_HASH_KEY, "")


def _repair_mcap(path: Path) -> FileReport:
    head = path.read_bytes()[:8]
    if not _MCAP_MAGIC.startswith(head) and not head.startswith(_MCAP_MAGIC):
        msg = f"bag {path.parent}: {path.name}: not an MCAP file (its first bytes are not the MCAP magic)"
        raise BagError(msg)
    schemas, channels, messages, compression, tail = _salvage(path)  # (a file cut before any record: empty)
    tmp = path.with_name(path.name + ".reindex")
    tmp.unlink(missing_ok=True)
    out = McapFile(tmp, compress=compression == "zstd")
    store = jazzy_typestore()
    conns: dict[int, Connection] = {}
    added: set[str] = set()
    try:
        for cid, ch in sorted(channels.items()):
            sc = schemas.get(ch.schema_id)
            msgtype = sc.name if sc is not None else ""
            qos_text, digest = _channel_meta(ch)
            if not digest and msgtype in store.types:
                digest = store.hash_rihs01(msgtype)
            data = sc.data.decode() if sc is not None else ""
            fmt = MessageDefinitionFormat.IDL if sc is not None and sc.encoding == "ros2idl" else \
                MessageDefinitionFormat.MSG
            conn = Connection(cid, ch.topic, msgtype, MessageDefinition(fmt, data), digest, 0,
                              ConnectionExtRosbag2(ch.message_encoding, parse_qos(qos_text) if qos_text else []),
                              None)
            if msgtype not in added:
                out.add_msgtype(conn)
                added.add(msgtype)
            out.add_connection(conn, qos_text or "[]")
            conns[cid] = conn
        kept = 0
        for m in messages:
            if m.channel_id in conns:
                out.write(conns[m.channel_id], m.log_time, m.data)
                kept += 1
        out.close(VERSION, "")
    except BaseException:
        out.abort()
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)
    note = f"summary rewritten; {tail} bytes of an unfinished record dropped" if tail else "summary rewritten"
    return FileReport(path.name, kept, True, note)


# --- sqlite3 ---------------------------------------------------------------------------------------------

def _repair_sqlite(path: Path) -> FileReport:
    wal = Path(f"{path}-wal")
    had_wal = wal.exists()
    try:
        conn = sqlite3.connect(f"file:{path}?mode=rw", uri=True)
        try:
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if not {"messages", "topics"} <= tables:
                msg = f"bag {path.parent}: {path.name}: not a rosbag2 sqlite3 file (no messages and topics tables)"
                raise BagError(msg)
            conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            conn.execute("PRAGMA journal_mode=DELETE")
            rows = conn.execute("SELECT count(*) FROM metadata").fetchone()[0] if "metadata" in tables else 1
            if not rows:
                conn.execute("INSERT INTO metadata(metadata_version, metadata) VALUES(?, ?)", (VERSION, ""))
                conn.commit()
            n = conn.execute("SELECT count(*) FROM messages").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        msg = f"bag {path.parent}: {path.name}: unreadable sqlite3 file ({exc})"
        raise BagError(msg) from None
    repaired = had_wal or not rows
    return FileReport(path.name, int(n), repaired, "WAL checkpointed" if had_wal else "")


# --- the bag ---------------------------------------------------------------------------------------------

def _describe(path: Path) -> tuple[FileMeta, list[TopicMeta], bool]:
    """A data file's summary, its topics (count in this file) and whether its messages are zstd frames."""
    reader: Any = McapReader(path) if path.suffix == ".mcap" else Sqlite3Reader(path)
    reader.open()
    try:
        md = reader.metadata
        topics = []
        for c in reader.connections:
            digest = c.digest
            if path.suffix == ".mcap":
                digest = _mcap_hash(reader.channels.get(c.id)) or digest
            topics.append(TopicMeta(c.topic, c.msgtype, list(c.ext.offered_qos_profiles), digest or "",
                                    c.ext.serialization_format, c.msgcount))
        zstd_frames = False
        if path.suffix == ".db3" and md.message_count:
            first = next(iter(reader.messages(reader.connections)), None)
            zstd_frames = first is not None and bytes(first[2][:4]) == _ZSTD_MAGIC
        meta = FileMeta(path.name, md.start_time if md.message_count else 0,
                        md.end_time - 1 if md.message_count else 0, md.message_count)
    finally:
        reader.close()
    return meta, topics, zstd_frames


def _mcap_hash(channel: Any) -> str:
    if channel is None:
        return ""
    bio = BytesIO(channel.metadata)
    while bio.tell() < len(channel.metadata):
        key, value = read_string(bio), read_string(bio)
        if key == TYPE_HASH_KEY:
            return str(value)
    return ""


def _old_custom_data(folder: Path) -> dict[str, str] | None:
    try:
        doc = yaml.safe_load((folder / "metadata.yaml").read_text(encoding="utf-8"))
        return dict(doc["rosbag2_bagfile_information"].get("custom_data") or {}) or None
    except Exception:  # no or broken metadata.yaml: nothing to keep
        return None


def reindex(bag: str | Path) -> tuple[list[FileReport], Path | None]:
    """Repair every data file of ``bag`` and write its metadata.yaml (None for a bare file, which needs none).

    Raises BagError (one line naming the bag and file) when a file is not MCAP or rosbag2 sqlite3."""
    path = Path(bag)
    if not path.exists():
        raise BagError(f"bag {path}: does not exist")
    if path.is_dir():
        files = sorted((p for p in path.iterdir() if p.suffix in STORAGE_SUFFIX), key=split_order)
    else:
        files = [path] if path.suffix in STORAGE_SUFFIX else []
    if not files:
        raise BagError(f"bag {path}: has no .mcap or .db3 data file: nothing to reindex")
    kinds = {p.suffix for p in files}
    if len(kinds) > 1:
        raise BagError(f"bag {path}: holds both .mcap and .db3 files: one bag has one storage")
    reports = []
    for f in files:
        if f.suffix == ".mcap":
            reports.append(FileReport(f.name, -1, False) if _mcap_complete(f) else _repair_mcap(f))
        else:
            reports.append(_repair_sqlite(f))
    if not path.is_dir():
        return reports, None
    metas: list[FileMeta] = []
    topics: dict[str, TopicMeta] = {}
    zstd_messages = False
    for i, f in enumerate(files):
        try:
            meta, ts, z = _describe(f)
        except BagError:
            raise
        except Exception as exc:
            raise BagError(f"bag {path}: {f.name}: unreadable after reindex ({str(exc).splitlines()[0]})") from None
        metas.append(meta)
        if reports[i].messages < 0:
            reports[i] = FileReport(f.name, meta.count, False)
        zstd_messages = zstd_messages or z
        for t in ts:
            if t.name in topics:
                topics[t.name].count += t.count
            else:
                topics[t.name] = t
    mode, fmt = ("message", "zstd") if zstd_messages else ("", "")
    doc = metadata_document(STORAGE_SUFFIX[files[0].suffix], metas, list(topics.values()), _old_custom_data(path),
                            fmt, mode)
    return reports, write_metadata(path, doc)

