"""metadata.yaml of a rosbag2 bag (format version 9, as rosbag2 on Jazzy and rosbags write it), from its
topics and the summary of each data file: one writer for the recorder's close and for ``reindex``."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9

__all__ = ["TopicMeta", "FileMeta", "metadata_document", "inner_text", "write_metadata", "VERSION"]

VERSION = 9
"""rosbag2 bag format version written (Jazzy)."""


@dataclass
class TopicMeta:
    """One topic as metadata.yaml lists it."""

    name: str
    msgtype: str
    offered_qos: list[Qos] = field(default_factory=list)
    type_hash: str = ""
    """RIHS01 type description hash."""
    serialization_format: str = "cdr"
    count: int = 0
    """Messages of this topic in the whole bag."""


@dataclass(frozen=True)
class FileMeta:
    """One data file of the bag: its name in the folder, first and last bag time [ns] and message count."""

    name: str
    start_ns: int
    end_ns: int
    count: int


def _span(files: Sequence[FileMeta]) -> tuple[int, int]:
    used = [f for f in files if f.count]
    if not used:
        return 0, 0
    start = min(f.start_ns for f in used)
    return start, max(f.end_ns for f in used) - start


def metadata_document(storage: str, files: Sequence[FileMeta], topics: Sequence[TopicMeta],
                      custom_data: dict[str, str] | None = None, compression_format: str = "",
                      compression_mode: str = "") -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping (durations and times in ns since the epoch of the bag time)."""
    start, duration = _span(files)
    return {
        "version": VERSION,
        "storage_identifier": storage,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.count for f in files),
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.msgtype, "serialization_format": t.serialization_format,
                                "offered_qos_profiles": dump_qos_v9(list(t.offered_qos)),
                                "type_description_hash": t.type_hash},
             "message_count": t.count}
            for t in topics],
        "compression_format": compression_format,
        "compression_mode": compression_mode,
        "relative_file_paths": [f.name for f in files],
        "files": [{"path": f.name, "starting_time": {"nanoseconds_since_epoch": f.start_ns if f.count else 0},
                   "duration": {"nanoseconds": max(0, f.end_ns - f.start_ns) if f.count else 0},
                   "message_count": f.count} for f in files],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": "jazzy",
    }


def inner_text(doc: dict[str, Any]) -> str:
    """The mapping as the YAML text a data file's own metadata record holds."""
    return yaml.safe_dump(doc, sort_keys=False).strip()


def write_metadata(folder: Path, doc: dict[str, Any]) -> Path:
    """Write ``folder/metadata.yaml`` atomically (a temporary file renamed over it); returns its path."""
    path = folder / "metadata.yaml"
    tmp = folder / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": doc}, sort_keys=False), encoding="utf-8")
    os.replace(tmp, path)
    return path
