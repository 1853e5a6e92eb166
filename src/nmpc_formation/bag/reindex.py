"""``formation-bag reindex BAG``: make a bag whose recorder was killed readable by every reader again.

Per data file (``<bag>_<i>.mcap`` / ``.db3``, or one bare file):

- MCAP that rosbags cannot open: every complete record is read in order (schemas, channels, chunks,
  whose CRC is checked) up to the first incomplete one, which is where the kill struck; mcap's indexed
  reader reads it too (a summary may still index what a damaged start hides). The messages of the one
  that read more are written beside it (``<file>.reindex``) with chunk index, statistics and summary (the
  chunks' compression kept), and that file replaces the old one (``os.replace``) only when rosbags and
  mcap's indexed reader each read at least as many messages from it as any reader read from the old
  file; otherwise the old file is left untouched and reindex says so (BagError). A file too short to
  hold the MCAP magic and header is refused. A complete MCAP file is left as it is.
- sqlite3: a read-write open replays the WAL (``<file>-wal``: every transaction committed before the
  kill), which is checkpointed into the file; the journal goes back to DELETE (one self-contained
  file) and the metadata row is added if missing. A file without rosbag2's messages and topics tables
  (and their columns) is refused.

Every data file must be a regular file and metadata.yaml a regular file of at most
``files.MAX_METADATA_BYTES`` (a link to /dev/zero is refused before anything is read).

Then metadata.yaml is written from the files themselves: per file its start, duration and count, per
topic its type, serialization format, offered QoS (as the recorder stored them in the file) and type
hash, and the count over all files; ``custom_data`` of an earlier metadata.yaml is kept.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinition, MessageDefinitionFormat
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import McapReader, read_string
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

from .errors import BagError, short
from .files import MAX_METADATA_BYTES, file_problem, read_metadata_text
from .metadata import VERSION, FileMeta, TopicMeta, metadata_document, write_metadata
from .reader import STORAGE_SUFFIX, jazzy_typestore, split_order
from .storage import TYPE_HASH_KEY, McapFile

__all__ = ["FileReport", "reindex"]

_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_MCAP_MIN = len(_MCAP_MAGIC) + 9 + 8
"""Smallest file that holds the magic and a Header record (opcode, length, two empty strings) [bytes]."""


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


@dataclass
class _Salvage:
    """What one reader got out of a damaged MCAP file: schemas, channels, messages in file order."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    compression: str = ""
    tail: int = 0
    """Bytes after the last whole record (linear read only)."""
    header: bool = False
    """Whether a complete Header record was read (linear read only)."""
    count: int = 0
    """Messages read (also when they were not kept)."""


def _salvage_linear(path: Path) -> _Salvage:
    """Every complete record from the start, up to the first incomplete or garbled one (the cut)."""
    out = _Salvage()
    size = path.stat().st_size
    good = 0
    with path.open("rb") as f:
        reader = StreamReader(f, emit_chunks=True, record_size_limit=max(size, 1))

        def records() -> Iterator[Any]:
            for rec in reader.records:
                if isinstance(rec, Chunk):
                    yield from breakup_chunk(rec, validate_crc=True)
                    out.compression = out.compression or rec.compression
                else:
                    yield rec

        try:
            for rec in records():
                if isinstance(rec, Schema):
                    out.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    out.channels[rec.id] = rec
                elif isinstance(rec, Message):
                    out.messages.append(rec)
                    out.count += 1
                elif isinstance(rec, Header):
                    out.header = True
                good = f.tell()
        except (McapError, ValueError, EOFError, OSError, KeyError, struct.error):  # the cut: an incomplete
            pass  # or garbled record
    out.tail = max(0, size - good)
    return out


def _salvage_indexed(path: Path, keep: bool = True) -> _Salvage:
    """The messages mcap's indexed reader yields (by the summary's chunk index; without one it reads linearly),
    in file order, up to its first error; ``keep`` False: only counted (memory)."""
    out = _Salvage()
    with path.open("rb") as f:
        try:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is not None and summary.chunk_indexes:
                out.compression = summary.chunk_indexes[0].compression
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if schema is not None:
                    out.schemas.setdefault(schema.id, schema)
                out.channels.setdefault(channel.id, channel)
                out.count += 1
                if keep:
                    out.messages.append(message)
        except Exception:  # mcap raises McapError, struct, zstd, EOF and value errors on a damaged file
            pass
    return out


def _rosbags_count(path: Path) -> int:
    """Messages rosbags' MCAP reader yields from ``path`` before its first error (0 when it cannot open it)."""
    n = 0
    r = McapReader(path)
    try:
        r.open()
        for _ in r.messages(r.connections):
            n += 1
    except Exception:  # ReaderError, struct and zstd errors of a damaged file
        pass
    finally:
        with contextlib.suppress(Exception):
            r.close()
    return n


def _readable(path: Path) -> dict[str, int]:
    """Messages each reader reads from ``path``: rosbags, mcap's indexed reader."""
    return {"rosbags": _rosbags_count(path), "mcap indexed": _salvage_indexed(path, keep=False).count}


def _channel_meta(ch: Channel) -> tuple[str, str]:
    """(offered QoS YAML text, type hash) of a channel's metadata."""
    return ch.metadata.get("offered_qos_profiles", ""), ch.metadata.get(TYPE_HASH_KEY, "")


def _write_mcap(found: _Salvage, tmp: Path) -> int:
    """Write the salvaged messages into a new MCAP file ``tmp``; returns the messages written."""
    tmp.unlink(missing_ok=True)
    out = McapFile(tmp, compress=found.compression == "zstd")
    store = jazzy_typestore()
    conns: dict[int, Connection] = {}
    added: set[str] = set()
    try:
        for cid, ch in sorted(found.channels.items()):
            sc = found.schemas.get(ch.schema_id)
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
        for m in found.messages:
            if m.channel_id in conns:
                out.write(conns[m.channel_id], m.log_time, m.data)
                kept += 1
        out.close(VERSION, "")
    except BaseException:
        out.abort()
        tmp.unlink(missing_ok=True)
        raise
    return kept


def _repair_mcap(path: Path) -> FileReport:
    where = f"bag {path.parent}: {path.name}"
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(len(_MCAP_MAGIC))
    if not _MCAP_MAGIC.startswith(head) and not head.startswith(_MCAP_MAGIC):
        raise BagError(f"{where}: not an MCAP file (its first bytes are not the MCAP magic)")
    if size < _MCAP_MIN:
        raise BagError(f"{where}: {size} bytes, too short to hold the MCAP magic and header: nothing to "
                       "recover; left untouched")
    linear = _salvage_linear(path)
    before = {"linear scan": linear.count, **_readable(path)}
    if not linear.header and not max(before.values()):
        raise BagError(f"{where}: {size} bytes without a complete MCAP header record and no readable message: "
                       "nothing to recover; left untouched")
    if linear.count < before["mcap indexed"]:
        linear.messages.clear()  # one salvage in memory at a time
        found = _salvage_indexed(path)
    else:
        found = linear
    tmp = path.with_name(path.name + ".reindex")
    kept = _write_mcap(found, tmp)
    after = _readable(tmp)
    if min(after.values()) < max(before.values()):
        tmp.unlink(missing_ok=True)
        best = max(before, key=lambda k: before[k])
        raise BagError(f"{where}: left untouched: a rewrite would hold {min(after.values())} readable messages, "
                       f"the file holds {before[best]} ({best})")
    os.replace(tmp, path)
    how = "summary rewritten" if found is linear else "rewritten from mcap's index"
    note = f"{how}; {found.tail} bytes of an unfinished record dropped" if found.tail else how
    return FileReport(path.name, kept, True, note)


# --- sqlite3 ---------------------------------------------------------------------------------------------

_ROSBAG2_COLUMNS = {"messages": {"id", "topic_id", "timestamp", "data"},
                    "topics": {"id", "name", "type", "serialization_format", "offered_qos_profiles"}}
"""The columns rosbags' sqlite3 reader needs (rosbag2's schema has them since format 4)."""


def _repair_sqlite(path: Path) -> FileReport:
    wal = Path(f"{path}-wal")
    had_wal = wal.exists()
    try:
        conn = sqlite3.connect(f"file:{path}?mode=rw", uri=True)
        try:
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            missing = [f"{t}.{c}" for t, cols in _ROSBAG2_COLUMNS.items()
                       for c in sorted(cols - {r[1] for r in conn.execute(f"PRAGMA table_info({t})")})]
            if missing:
                msg = (f"bag {path.parent}: {path.name}: not a rosbag2 sqlite3 file (no messages and topics tables"
                       f" with rosbag2's columns: {', '.join(missing[:3])}{' ...' if len(missing) > 3 else ''}"
                       " missing); left untouched")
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
        doc = yaml.safe_load(read_metadata_text(folder / "metadata.yaml"))
        return dict(doc["rosbag2_bagfile_information"].get("custom_data") or {}) or None
    except Exception:  # no or broken metadata.yaml: nothing to keep
        return None


def reindex(bag: str | Path) -> tuple[list[FileReport], Path | None]:
    """Repair every data file of ``bag`` and write its metadata.yaml (None for a bare file, which needs none).

    Raises BagError (one line naming the bag and file) when a file is not MCAP or rosbag2 sqlite3, is not a
    regular file, or could only be rewritten with fewer readable messages (then it is left untouched)."""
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
    old_meta = path / "metadata.yaml"
    checks: list[tuple[Path, int | None]] = [(f, None) for f in files]
    if path.is_dir() and (old_meta.exists() or old_meta.is_symlink()):
        checks.append((old_meta, MAX_METADATA_BYTES))
    why = next((w for f, limit in checks if (w := file_problem(f, limit)) is not None), None)
    if why is not None:
        raise BagError(f"bag {path}: not reindexed: {why}")
    reports = []
    for f in files:
        if f.suffix == ".mcap":
            reports.append(FileReport(f.name, -1, False) if _mcap_complete(f) else _repair_mcap(f))
        else:
            reports.append(_repair_sqlite(f))
    metas: list[FileMeta] = []
    topics: dict[str, TopicMeta] = {}
    zstd_messages = False
    for i, f in enumerate(files):
        try:
            meta, ts, z = _describe(f)
        except BagError:
            raise
        except Exception as exc:
            text = short(str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__, 160)
            raise BagError(f"bag {path}: {f.name}: unreadable after reindex ({text})") from None
        metas.append(meta)
        if reports[i].messages < 0:
            reports[i] = FileReport(f.name, meta.count, False)
        zstd_messages = zstd_messages or z
        for t in ts:
            if t.name in topics:
                topics[t.name].count += t.count
            else:
                topics[t.name] = t
    if not path.is_dir():
        return reports, None
    mode, fmt = ("message", "zstd") if zstd_messages else ("", "")
    doc = metadata_document(STORAGE_SUFFIX[files[0].suffix], metas, list(topics.values()), _old_custom_data(path),
                            fmt, mode)
    return reports, write_metadata(path, doc)

