"""Open a rosbag2 bag (MCAP or sqlite3) with one clear error when it is missing, truncated or foreign."""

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

__all__ = ["TopicSummary", "BagInfo", "BagReader", "open_bag", "jazzy_typestore"]

_STORAGE_SUFFIX = {".mcap": "mcap", ".db3": "sqlite3"}


def jazzy_typestore() -> Typestore:
    """A fresh typestore with the ROS 2 Jazzy message definitions (std, geometry, nav, sensor, ...)."""
    return get_typestore(Stores.ROS2_JAZZY)


@dataclass(frozen=True)
class TopicSummary:
    name: str
    msgtype: str
    count: int
    offered_qos: tuple[Qos, ...] = field(default=(), compare=False)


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

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) * 1e-9


def _diagnose(path: Path) -> str | None:
    """Why ``path`` cannot be a readable bag, judged from the folder alone (None: try to open it)."""
    if not path.exists():
        return "does not exist"
    if not path.is_dir():
        if path.suffix in _STORAGE_SUFFIX:
            return f"is a bare {path.suffix} file: give the bag folder that holds it and metadata.yaml"
        return "is not a rosbag2 bag (a bag is a folder with metadata.yaml)"
    if not (path / "metadata.yaml").is_file():
        data = sorted(p.name for p in path.iterdir() if p.suffix in _STORAGE_SUFFIX)
        if data:
            return (f"is truncated: {data[0]} has no metadata.yaml beside it (the recording was not closed;"
                    " stop the recorder with SIGINT)")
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
        msg = f"bag {self.path}: unreadable, truncated or not a rosbag2 bag ({text})"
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
            topics[c.topic] = TopicSummary(c.topic, c.msgtype, count, qos if prev is None else prev.offered_qos)
        storage = "mcap"
        files = list(self.path.iterdir())
        if any(p.suffix == ".db3" for p in files):
            storage = "sqlite3"
        meta = getattr(getattr(r, "storage", None), "metadata", None)
        custom = dict(getattr(meta, "custom", None) or {})
        return BagInfo(self.path, storage, r.start_time if r.message_count else 0,
                       r.end_time if r.message_count else 0, r.message_count, topics, custom)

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
