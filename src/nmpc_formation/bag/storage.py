"""One data file of a bag being written (MCAP or sqlite3) that a SIGKILL cannot take more than a period from.

rosbags' storage writers, each at a file path of our choosing (rosbag2 names the files of a bag
``<bag>_<i>.mcap`` / ``<bag>_<i>.db3``), with what a recorder needs on top of them:

- ``flush()``: MCAP ends the pending chunk (with its message index) and hands the bytes to the kernel;
  sqlite3 commits the open transaction. Called every ``flush_period_s``, it bounds what a killed
  process loses (the kernel keeps what was written; we do not fsync, so a power cut may lose more).
- sqlite3 in WAL journal mode (rosbag2's "resilient" preset): a killed writer leaves committed
  transactions in ``<file>-wal``, which the next read-write open replays (``formation-bag reindex``);
  closing switches back to ``journal_mode=DELETE`` so that a finished ``.db3`` is one self-contained file.
- the MCAP channel metadata carries ``topic_type_hash`` beside ``offered_qos_profiles``, as rosbag2's
  MCAP plugin writes it, so that a reindex can give metadata.yaml the type hash again.
- ``size_bytes()`` for splitting by size.
"""

from __future__ import annotations

import os
import sqlite3
from io import BytesIO
from pathlib import Path
from typing import Any, Protocol

from rosbags.interfaces import Connection, ConnectionExtRosbag2
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.storage_mcap import Channel, McapWriter, write_channel, write_string
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

__all__ = ["StorageFile", "McapFile", "Sqlite3File", "open_storage", "SUFFIX", "TYPE_HASH_KEY"]

SUFFIX = {"mcap": ".mcap", "sqlite3": ".db3"}
"""Storage identifier (metadata.yaml's ``storage_identifier``) -> data file suffix."""
TYPE_HASH_KEY = "topic_type_hash"
"""MCAP channel metadata key of the RIHS01 type hash (rosbag2's MCAP plugin uses the same)."""


class StorageFile(Protocol):
    """What the sink uses of a storage file (rosbags' writer interface plus flush and size)."""

    path: Path

    def add_msgtype(self, connection: Connection) -> None: ...
    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None: ...
    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None: ...
    def flush(self) -> None: ...
    def size_bytes(self) -> int: ...
    def close(self, version: int, metadata: str) -> None: ...
    def abort(self) -> None: ...


class _FileAsFolder:
    """What rosbags' writers take for a bag folder (they open ``folder / f'{folder.name}.<ext>'``), standing
    for the one file path we want instead."""

    def __init__(self, file: Path) -> None:
        self.file, self.name = file, file.stem

    def __truediv__(self, _name: str) -> Path:
        return self.file


class McapFile(McapWriter):
    """An MCAP data file at ``path``: chunks of at most 1 MiB or one flush period, zstd when ``compress``."""

    def __init__(self, path: Path, compress: bool = False) -> None:
        mode = CompressionMode.STORAGE if compress else CompressionMode.NONE
        super().__init__(_FileAsFolder(path), mode)  # type: ignore[arg-type]

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """As rosbags', with the type hash in the channel metadata too."""
        metadata = BytesIO()
        write_string(metadata, "offered_qos_profiles")
        write_string(metadata, offered_qos_profiles)
        write_string(metadata, TYPE_HASH_KEY)
        write_string(metadata, connection.digest)
        ext: Any = connection.ext
        assert isinstance(ext, ConnectionExtRosbag2)
        self.channels.append(Channel(connection.id, connection.msgtype, connection.topic, ext.serialization_format,
                                     metadata.getvalue()))
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    def flush(self) -> None:
        """End the pending chunk (if it holds anything) and give the bytes to the kernel."""
        if self.chunk.msgs:
            self.close_chunk()
        self.bio.flush()

    def size_bytes(self) -> int:
        """Bytes written so far plus the pending chunk (uncompressed)."""
        return int(self.bio.tell() + self.chunk.bio.tell())


class Sqlite3File(Sqlite3Writer):
    """A rosbag2 sqlite3 data file at ``path``, WAL journal, one transaction per flush period."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.conn = sqlite3.connect(f"file:{path}?mode=rwc", uri=True)
        self.conn.execute("PRAGMA journal_mode=WAL")
        self.conn.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process (not a power cut)
        self.conn.executescript(self.SQLITE_SCHEMA)
        self.cursor = self.conn.cursor()

    def flush(self) -> None:
        """Commit what was written since the last flush (into the WAL; SQLite checkpoints it by itself)."""
        self.conn.commit()

    def size_bytes(self) -> int:
        return sum(os.path.getsize(p) for p in (self.path, Path(f"{self.path}-wal")) if p.exists())

    def close(self, version: int, metadata: str) -> None:
        """Metadata row, commit, back to a rollback journal (one self-contained file), close."""
        self.cursor.execute("INSERT INTO metadata(metadata_version, metadata) VALUES(?, ?)", (version, metadata))
        self.conn.commit()
        self.conn.execute("PRAGMA journal_mode=DELETE")
        self.conn.execute("PRAGMA optimize")
        self.conn.close()


def open_storage(storage: str, path: Path, compress: bool = False) -> StorageFile:
    """A new data file of ``storage`` ('mcap' or 'sqlite3') at ``path`` (``compress``: zstd chunks, MCAP only)."""
    if storage == "mcap":
        return McapFile(path, compress)
    return Sqlite3File(path)
