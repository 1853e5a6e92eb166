"""Open a rosbag2 bag (a folder, or one bare .mcap / .db3 file) with one clear error when it is missing, truncated or
foreign."""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from .errors import BagError
from .files import MAX_METADATA_BYTES, file_problem, read_metadata_text

__all__ = ["TopicSummary", "BagInfo", "BagReader", "open_bag", "jazzy_typestore", "data_files", "split_order",
           "STORAGE_SUFFIX"]

STORAGE_SUFFIX = {".mcap": "mcap", ".db3": "sqlite3"}


def jazzy_typestore() -> Typestore:
    """A fresh typestore with the ROS 2 Jazzy message definitions (std, geometry, nav, sensor, ...)."""
    return get_typestore(Stores.ROS2_JAZZY)


@dataclass(frozen=True)
class TopicSummary:
    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Qos, ...] = field(default=(), compare=False)
    serialization_format: str = field(default="cdr", compare=False)


@dataclass(frozen=True)
class BagInfo:
    path: Path
    storage: str
    """'mcap' or 'sqlite3'."""
    start_ns: int
    end_ns: int
    message_count: int
    topics: dict[str, TopicSummary]
    custom_data: dict[str, str]
    files: tuple[Path, ...] = ()
    """The data files, in the order metadata.yaml lists them (a bare file: itself)."""
    compression: str = ""
    """'' (none), 'zstd chunks' (MCAP) or 'zstd message' (rosbag2's per-message compression)."""

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) * 1e-9


def data_files(path: Path) -> list[Path]:
    """The data files of a bag: those metadata.yaml lists (else every .mcap / .db3 in the folder, in split
    order ``<bag>_<i>``); a bare data file is its own list."""
    if not path.is_dir():
        return [path]
    meta = path / "metadata.yaml"
    if meta.is_file():
        import yaml

        try:
            doc = yaml.safe_load(read_metadata_text(meta))["rosbag2_bagfile_information"]
            return [path / Path(str(x)).name for x in doc["relative_file_paths"]]
        except Exception:  # the reader says what is wrong with it
            pass
    return sorted((p for p in path.iterdir() if p.suffix in STORAGE_SUFFIX), key=split_order)


def split_order(p: Path) -> tuple[int, str]:
    """Sort key of a data file name ``<bag>_<i>.<ext>``: i, then the name."""
    stem = p.stem.rsplit("_", 1)
    return (int(stem[1]) if len(stem) == 2 and stem[1].isdigit() else -1, p.name)


def _diagnose(path: Path) -> str | None:
    """Why ``path`` cannot be a readable bag, judged from the folder alone (None: try to open it)."""
    if not path.exists():
        return "does not exist"
    if not path.is_dir():
        if path.suffix in STORAGE_SUFFIX:
            return file_problem(path)  # a bare data file: read on its own (its summary / tables hold what
            # metadata.yaml would)
        return "is not a rosbag2 bag (a bag is a folder with metadata.yaml, or one .mcap or .db3 file)"
    meta = path / "metadata.yaml"
    if meta.exists() or meta.is_symlink():
        why = file_problem(meta, MAX_METADATA_BYTES)
        if why is None:
            why = next((w for f in data_files(path) if (f.exists() or f.is_symlink())
                        and (w := file_problem(f)) is not None), None)
        if why is not None:
            return f"not read: {why}"
    if not meta.is_file():
        data = sorted(p.name for p in path.iterdir() if p.suffix in STORAGE_SUFFIX)
        if data:
            return (f"is truncated: {data[0]} has no metadata.yaml beside it (the recording was not closed;"
                    f" run formation-bag reindex {path} to make it readable)")
        return "is not a rosbag2 bag (no metadata.yaml and no .mcap or .db3 file in it)"
    return None


class BagReader:
    """Read-only view of one bag: ``info``, raw messages in time order, a typestore that knows its types."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        why = _diagnose(self.path)
        if why is not None:
            msg = f"bag {self.path}: {why}"
            raise BagError(msg)
        self._reader = Reader(self.path)
        self._typestore: Typestore | None = None
        self._is_open = False

    def _fail(self, exc: BaseException) -> BagError:
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        msg = (f"bag {self.path}: unreadable, truncated or not a rosbag2 bag ({text}); if a recording was "
               f"killed, formation-bag reindex {self.path} makes it readable")
        return BagError(msg)

    def open(self) -> BagReader:
        if self._is_open:
            return self
        try:
            self._reader.open()
        except Exception as exc:  # rosbags raises ReaderError, KeyError, struct/zstd errors, ...
            raise self._fail(exc) from None
        self._is_open = True
        return self

    def close(self) -> None:
        if not self._is_open:
            return
        self._is_open = False
        with contextlib.suppress(Exception):  # closing a half-open reader must not hide the first error
            self._reader.close()

    def __enter__(self) -> BagReader:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def connections(self) -> list[Connection]:
        return list(self._reader.connections)

    @property
    def info(self) -> BagInfo:
        r = self._reader
        topics: dict[str, TopicSummary] = {}
        for c in r.connections:
            prev = topics.get(c.topic)
            qos = tuple(getattr(c.ext, "offered_qos_profiles", ()) or ())
            count = c.msgcount + (prev.count if prev else 0)
            topics[c.topic] = TopicSummary(c.topic, c.msgtype, count, qos if prev is None else prev.offered_qos,
                                           str(getattr(c.ext, "serialization_format", "cdr")))
        files = data_files(self.path)
        storage = STORAGE_SUFFIX.get(files[0].suffix, "mcap") if files else "mcap"
        meta = getattr(getattr(r, "storage", None), "metadata", None)
        custom = dict(getattr(meta, "custom", None) or {})
        compression = " ".join(x for x in (r.compression_format or "", r.compression_mode or "") if x)
        if storage == "mcap" and not compression and self._mcap_zstd(files):
            compression = "zstd chunks"
        return BagInfo(self.path, storage, r.start_time if r.message_count else 0,
                       r.end_time if r.message_count else 0, r.message_count, topics, custom,
                       tuple(files), compression)

    def _mcap_zstd(self, files: list[Path]) -> bool:
        """Whether the MCAP chunks are zstd-compressed (storage-side compression, not in metadata.yaml)."""
        chunks = [c for s in getattr(self._reader.storage, "storages", [self._reader.storage])
                  for c in getattr(s, "chunks", [])]
        return bool(files) and any(c.compression == "zstd" for c in chunks)

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 stop_ns: int | None = None) -> Iterator[tuple[Connection, int, bytes]]:
        """(connection, receive time [ns], serialized CDR bytes) in time order, for ``topics`` (None: all)."""
        want = None if topics is None else set(topics)
        conns = [c for c in self._reader.connections if want is None or c.topic in want]
        if not conns:
            return
        try:
            for conn, ts, raw in self._reader.messages(connections=conns, start=start_ns, stop=stop_ns):
                yield conn, ts, bytes(raw)
        except BagError:
            raise
        except Exception as exc:
            raise self._fail(exc) from None

    def typestore(self) -> Typestore:
        """Jazzy types plus whatever other types the bag's message definitions declare."""
        if self._typestore is None:
            ts = jazzy_typestore()
            extra: dict[str, Any] = {}
            for c in self._reader.connections:
                if c.msgtype in ts.types or c.msgtype in extra or not c.msgdef.data:
                    continue
                try:
                    if c.msgdef.format.name == "IDL":
                        extra.update(get_types_from_idl(c.msgdef.data))
                    else:
                        extra.update(get_types_from_msg(c.msgdef.data, c.msgtype))
                except Exception as exc:
                    msg = f"bag {self.path}: topic {c.topic}: message definition of {c.msgtype} unusable ({exc})"
                    raise BagError(msg) from None
            if extra:
                ts.register(extra)
            self._typestore = ts
        return self._typestore

    def decode(self, raw: bytes, msgtype: str) -> Any:
        try:
            return self.typestore().deserialize_cdr(raw, msgtype)
        except Exception as exc:
            msg = f"bag {self.path}: a {msgtype} message cannot be decoded ({exc})"
            raise BagError(msg) from None


def open_bag(path: str | Path) -> BagReader:
    """Open a bag for reading; raises BagError with one line naming the path and the problem."""
    return BagReader(path).open()
