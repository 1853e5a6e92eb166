"""A rosbag2 bag being recorded: raw CDR bytes per topic, message definitions, offered QoS (no rclpy).

Bounded loss: every ``flush_period_s`` of wall time the current data file is flushed (MCAP: the
pending chunk is ended; sqlite3: the transaction is committed, WAL journal), so a SIGKILLed recorder
loses at most that much (``formation-bag reindex`` makes what is left readable). Splitting, as rosbag2
does: a new data file ``<bag>_<i>.<ext>`` once the current one spans ``max_bag_duration_s`` of bag time
or holds ``max_bag_size_mib``; metadata.yaml (written at close) lists every file. ``compression='zstd'``
compresses MCAP chunks (rosbags' zstd; sqlite3 has no chunks and is refused with it).
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinition, MessageDefinitionFormat, Qos
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys.store import Typestore

from .errors import BagError
from .metadata import VERSION, FileMeta, TopicMeta, inner_text, metadata_document, write_metadata
from .reader import jazzy_typestore
from .storage import SUFFIX, StorageFile, open_storage

__all__ = ["BagSink", "SinkOptions", "STORAGES", "COMPRESSIONS", "prepare_path", "bag_path_problem",
           "data_file_name"]

STORAGES = ("mcap", "sqlite3")
COMPRESSIONS = ("none", "zstd")


@dataclass(frozen=True)
class SinkOptions:
    """How a bag is written (the recorder's parameters of the same names)."""

    compression: str = "none"
    """'none' or 'zstd' (MCAP chunks; not with sqlite3)."""
    flush_period_s: float = 0.5
    """Wall time between flushes [s]: the most a SIGKILL loses (0: only at close and split)."""
    max_bag_duration_s: float = 0.0
    """Start a new data file once the current one spans this much bag time [s] (0: never)."""
    max_bag_size_mib: float = 0.0
    """Start a new data file once the current one holds this many MiB (0: never)."""

    def problem(self) -> str | None:
        """Why these options cannot be used (one clause naming the option), or None."""
        if self.compression not in COMPRESSIONS:
            return f"compression {self.compression!r}: must be one of {', '.join(COMPRESSIONS)}"
        for name in ("flush_period_s", "max_bag_duration_s", "max_bag_size_mib"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < float("inf"):
                return f"{name} {v!r}: must be a number >= 0 (0: off)"
        return None


def data_file_name(bag: Path, index: int, storage: str) -> str:
    """rosbag2's name of the data file ``index`` of a bag: ``<bag folder name>_<index>.<ext>``."""
    return f"{bag.name}_{index}{SUFFIX[storage]}"


def bag_path_problem(path: Path, overwrite: bool, flag: str = "--overwrite") -> str | None:
    """Why a new bag cannot be made at ``path`` (one clause), or None: it exists and ``overwrite`` is off, or it
    exists and is not a bag (which is never removed), or its parent cannot be written."""
    if path.exists() or path.is_symlink():
        if not overwrite:
            return f"exists already; not overwriting it (give {flag} to replace it)"
        if not path.is_dir():
            return "exists and is not a folder; not removing it"
        entries = list(path.iterdir())
        if entries and not any(p.name == "metadata.yaml" or p.suffix in (".mcap", ".db3") for p in entries):
            return "exists and is not a bag (no metadata.yaml, .mcap or .db3); not removing it"
        return None
    parent = next((p for p in path.absolute().parents if p.exists()), None)
    if parent is None or not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot be created ({parent} is not writable)"
    return None


def prepare_path(path: Path, overwrite: bool) -> None:
    """Refuse an existing path unless ``overwrite``; then remove it only if it is a bag (or empty)."""
    if not path.exists() and not path.is_symlink():
        return  # (an unwritable parent: the sink's mkdir says so)
    why = bag_path_problem(path, overwrite, "overwrite:=true")
    if why is not None:
        raise BagError(f"bag {path}: {why}")
    shutil.rmtree(path)


class BagSink:
    """Writes serialized messages as received; ``add_topic`` before the first ``write`` of a topic."""

    def __init__(self, path: str | Path, storage: str = "mcap", overwrite: bool = False,
                 custom_data: dict[str, str] | None = None, options: SinkOptions | None = None) -> None:
        self.path = Path(path)
        if storage not in STORAGES:
            msg = f"bag {self.path}: storage {storage!r}: must be one of {', '.join(STORAGES)}"
            raise BagError(msg)
        self.options = options or SinkOptions()
        if (why := self.options.problem()) is not None:
            raise BagError(f"bag {self.path}: {why}")
        if storage == "sqlite3" and self.options.compression != "none":
            msg = (f"bag {self.path}: compression {self.options.compression!r} compresses MCAP chunks; sqlite3 has "
                   "none: record with storage mcap to compress")
            raise BagError(msg)
        prepare_path(self.path, overwrite)
        self.storage = storage
        self.custom_data = dict(custom_data or {})
        self.typestore: Typestore = jazzy_typestore()
        self._conns: dict[str, Connection] = {}
        self._meta: dict[str, TopicMeta] = {}
        self.counts: dict[str, int] = {}
        self.unknown_types: list[str] = []
        self.files: list[FileMeta] = []
        try:
            self.path.mkdir(parents=True)
        except OSError as exc:
            msg = f"bag {self.path}: cannot be created ({exc.strerror or exc})"
            raise BagError(msg) from None
        self._file: StorageFile | None = None
        self._open_file()
        self._last_flush = time.monotonic()

    # --- files -------------------------------------------------------------------------------------------
    def _open_file(self) -> None:
        name = data_file_name(self.path, len(self.files), self.storage)
        try:
            self._file = open_storage(self.storage, self.path / name, self.options.compression == "zstd")
        except OSError as exc:
            msg = f"bag {self.path}: data file {name} cannot be created ({exc.strerror or exc})"
            raise BagError(msg) from None
        self._fname, self._fstart, self._fend, self._fcount = name, 0, 0, 0
        self._ftypes: set[str] = set()
        for conn in self._conns.values():  # every file is self-contained: all topics again (rosbag2 does too)
            self._register(conn)
        self._file.flush()  # (its header on disk at once: a file killed before its first flush is not empty)

    def _register(self, conn: Connection) -> None:
        assert self._file is not None
        if conn.msgtype not in self._ftypes:
            self._file.add_msgtype(conn)
            self._ftypes.add(conn.msgtype)
        self._file.add_connection(conn, yaml_qos(list(conn.ext.offered_qos_profiles)))  # type: ignore[union-attr]

    def _close_file(self) -> None:
        """Finish the current data file (its summary / metadata row) and note it for metadata.yaml."""
        if self._file is None:
            return
        f, self._file = self._file, None
        self.files.append(FileMeta(self._fname, self._fstart, self._fend, self._fcount))
        try:
            f.close(VERSION, inner_text(self._document()))
        except (OSError, ValueError) as exc:
            msg = f"bag {self.path}: data file {self._fname} could not be closed ({exc})"
            raise BagError(msg) from None

    def _due_split(self, timestamp_ns: int) -> bool:
        o = self.options
        if not self._fcount or self._file is None:
            return False
        if o.max_bag_duration_s > 0 and timestamp_ns - self._fstart >= o.max_bag_duration_s * 1e9:
            return True
        return o.max_bag_size_mib > 0 and self._file.size_bytes() >= o.max_bag_size_mib * 2**20

    # --- topics and messages -----------------------------------------------------------------------------
    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of every topic added so far."""
        return {t: c.msgtype for t, c in self._conns.items()}

    def has(self, topic: str) -> bool:
        return topic in self._conns

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = (), rihs01: str = "") -> None:
        """Register a topic with its type's definition (from the Jazzy typestore when it knows the type)."""
        if topic in self._conns:
            return
        if msgtype in self.typestore.types:
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            digest = self.typestore.hash_rihs01(msgtype)
        else:  # still recorded (bytes are bytes), but readers need the definition from elsewhere
            msgdef, digest = "", rihs01 or "RIHS01_" + "0" * 64
            self.unknown_types.append(msgtype)
        fmt = MessageDefinitionFormat.IDL if msgdef.startswith("=" * 80 + "\nIDL: ") else MessageDefinitionFormat.MSG
        conn = Connection(len(self._conns) + 1, topic, msgtype, MessageDefinition(fmt, msgdef), digest, 0,
                          ConnectionExtRosbag2("cdr", list(offered_qos)), None)
        self._conns[topic] = conn
        self._meta[topic] = TopicMeta(topic, msgtype, list(offered_qos), digest)
        self.counts[topic] = 0
        try:
            self._register(conn)
        except (OSError, ValueError) as exc:
            msg = f"bag {self.path}: topic {topic}: cannot be added ({exc})"
            raise BagError(msg) from None

    def offers(self, topic: str, qos: Qos) -> bool:
        """Whether ``qos`` is among the topic's recorded offered profiles. They are fixed when the topic is
        added (as rosbag2 does): every data file and metadata.yaml must list the same ones, or readers that
        match a file's topics against metadata.yaml (rosbags) would skip its messages."""
        return qos in self._meta[topic].offered_qos

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one message (bag time [ns]); splits and flushes when due."""
        if self._due_split(timestamp_ns):
            self._close_file()
            self._open_file()
        assert self._file is not None
        self._file.write(self._conns[topic], timestamp_ns, data)
        if not self._fcount:
            self._fstart = self._fend = timestamp_ns
        self._fstart, self._fend = min(self._fstart, timestamp_ns), max(self._fend, timestamp_ns)
        self._fcount += 1
        self.counts[topic] += 1
        self._meta[topic].count += 1
        if self.options.flush_period_s > 0 and time.monotonic() - self._last_flush >= self.options.flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Make everything written so far survive a SIGKILL of this process."""
        self._last_flush = time.monotonic()
        if self._file is not None:
            try:
                self._file.flush()
            except (OSError, ValueError) as exc:
                msg = f"bag {self.path}: data file {self._fname} could not be flushed ({exc})"
                raise BagError(msg) from None

    def _document(self) -> dict[str, object]:
        files = [*self.files]
        if self._file is not None:
            files.append(FileMeta(self._fname, self._fstart, self._fend, self._fcount))
        return metadata_document(self.storage, files, list(self._meta.values()), self.custom_data)

    def close(self) -> None:
        """Finish the data file and write metadata.yaml: the bag is readable from here on."""
        if self._file is None:
            return
        self._close_file()
        try:
            write_metadata(self.path, self._document())
        except OSError as exc:
            msg = f"bag {self.path}: metadata.yaml could not be written ({exc.strerror or exc})"
            raise BagError(msg) from None


def yaml_qos(profiles: list[Qos]) -> str:
    """Offered QoS profiles as the YAML text a data file stores them in (MCAP channel metadata, sqlite3
    topics table), the way rosbags writes version 9."""
    import yaml

    return yaml.safe_dump(dump_qos_v9(profiles), default_flow_style=False, sort_keys=False).strip()
