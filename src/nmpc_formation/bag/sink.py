"""A rosbag2 bag being recorded: raw CDR bytes per topic, message definitions, offered QoS (no rclpy)."""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError
from rosbags.typesys.store import Typestore

from .errors import BagError
from .reader import jazzy_typestore

__all__ = ["BagSink", "STORAGES", "prepare_path"]

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


def prepare_path(path: Path, overwrite: bool) -> None:
    """Refuse an existing path unless ``overwrite``; then remove it only if it is a bag (or empty)."""
    if not path.exists() and not path.is_symlink():
        return
    if not overwrite:
        msg = f"bag {path}: exists already; not overwriting it (give overwrite:=true to replace it)"
        raise BagError(msg)
    if not path.is_dir():
        msg = f"bag {path}: exists and is not a folder; not removing it"
        raise BagError(msg)
    entries = list(path.iterdir())
    if entries and not any(p.name == "metadata.yaml" or p.suffix in (".mcap", ".db3") for p in entries):
        msg = f"bag {path}: exists and is not a bag (no metadata.yaml, .mcap or .db3); not removing it"
        raise BagError(msg)
    shutil.rmtree(path)


class BagSink:
    """Writes serialized messages as received; ``add_topic`` before the first ``write`` of a topic."""

    def __init__(self, path: str | Path, storage: str = "mcap", overwrite: bool = False,
                 custom_data: dict[str, str] | None = None) -> None:
        self.path = Path(path)
        if storage not in STORAGES:
            msg = f"bag {self.path}: storage {storage!r}: must be one of {', '.join(STORAGES)}"
            raise BagError(msg)
        prepare_path(self.path, overwrite)
        self.storage = storage
        self.typestore: Typestore = jazzy_typestore()
        self._conns: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self.unknown_types: list[str] = []
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
            for k, v in (custom_data or {}).items():
                self._writer.set_custom_data(k, v)
            self._writer.open()
        except (WriterError, OSError) as exc:
            msg = f"bag {self.path}: cannot be created ({exc})"
            raise BagError(msg) from None
        self._open = True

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
        try:
            self._conns[topic] = self._writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=digest,
                                                             offered_qos_profiles=list(offered_qos))
        except WriterError as exc:
            msg = f"bag {self.path}: topic {topic}: cannot be added ({exc})"
            raise BagError(msg) from None
        self.counts[topic] = 0

    def add_offered_qos(self, topic: str, qos: Qos) -> None:
        """Add the QoS of a publisher that appeared later (lands in metadata.yaml at close)."""
        conn = self._conns[topic]
        profiles = conn.ext.offered_qos_profiles  # type: ignore[union-attr]
        if qos not in profiles:
            profiles.append(qos)

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        self._writer.write(self._conns[topic], timestamp_ns, data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Write the summary and metadata.yaml: the bag is readable from here on."""
        if self._open:
            self._open = False
            try:
                self._writer.close()
            except (WriterError, OSError) as exc:
                msg = f"bag {self.path}: could not be closed ({exc})"
                raise BagError(msg) from None
