"""The recorder's parameters: declared, checked, read into a frozen dataclass (a bad one: one BagError line).

The parameters are ``core.node_params.RECORDER`` (defaults and docs of config/ros/recorder.yaml, checked
against it both ways); the last four say how the bag is written (``SinkOptions``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor

from ..core.node_params import RECORDER, table
from .errors import BagError
from .sink import COMPRESSIONS, STORAGES, SinkOptions

__all__ = ["RecorderParams", "read_recorder_params"]

assert table(RECORDER)["compression"].choices == COMPRESSIONS  # the sink writes what the table allows


@dataclass(frozen=True)
class RecorderParams:
    path: str
    """Folder of the new bag."""
    storage: str
    """'mcap' or 'sqlite3'."""
    topics: tuple[str, ...]
    """Only these topics (empty: every topic, discovered while recording)."""
    exclude: tuple[str, ...]
    """Topics left out when recording every topic."""
    overwrite: bool
    """Replace an existing bag at path."""
    depth: int
    """KEEP_LAST depth of every subscription."""
    timestamp: str
    """Bag time: 'receive' (middleware reception) or 'publish' (source time)."""
    discovery_period_s: float
    """How often new topics are looked for [s]."""
    announce_ready: bool
    """Report 'ready' (not 'subscribed') on /diagnostics, for the simulator's wait_for."""
    writing: SinkOptions
    """Compression, flush period, splitting."""


def _bad(name: str, value: Any, allowed: str) -> BagError:
    return BagError(f"recorder: parameter '{name}' = {value!r}: must be {allowed}")


def read_recorder_params(node: Any) -> RecorderParams:
    """Declare and check every parameter; a bad one is a BagError of one line (name, value, what is allowed)."""
    params = table(RECORDER)

    def raw(name: str) -> Any:
        p = params[name]
        return node.declare_parameter(name, p.default, ParameterDescriptor(description=p.doc,
                                                                          dynamic_typing=True)).value

    def topic_list(name: str) -> tuple[str, ...]:
        v = raw(name)
        if v is None:
            return ()
        if not isinstance(v, (list, tuple)) or not all(isinstance(t, str) for t in v):
            raise _bad(name, v, "a list of topic names, e.g. \"['/clock', '/leader/truth/odom']\"")
        bad = [t for t in v if t and not t.startswith("/")]
        if bad:
            raise _bad(name, list(v), f"absolute topic names (starting with /), not {bad[0]!r}")
        return tuple(t for t in v if t)

    def flag(name: str) -> bool:
        v = raw(name)
        if not isinstance(v, bool):
            raise _bad(name, v, "true or false")
        return v

    def number(name: str) -> float:
        v, p = raw(name), params[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or p.check is None or not p.check(float(v)):
            raise _bad(name, v, p.allowed)
        return float(v)

    path = raw("path")
    if not isinstance(path, str):
        raise _bad("path", path, "a folder path (string)")
    if not path:
        raise BagError("recorder: parameter 'path' is empty: give -p path:=FOLDER for the new bag")
    storage = raw("storage")
    if storage not in STORAGES:
        raise _bad("storage", storage, f"one of {', '.join(STORAGES)}")
    selected, exclude = topic_list("topics"), topic_list("exclude")
    overwrite = flag("overwrite")
    depth = raw("depth")
    if isinstance(depth, bool) or not isinstance(depth, int) or not 1 <= depth <= 1_000_000:
        raise _bad("depth", depth, "an integer in 1..1000000")
    stamp = raw("timestamp")
    if stamp not in ("receive", "publish"):
        raise _bad("timestamp", stamp, "receive or publish")
    period = raw("discovery_period_s")
    if isinstance(period, bool) or not isinstance(period, (int, float)) or not 0 < float(period) <= 60:
        raise _bad("discovery_period_s", period, "a number of seconds in (0, 60]")
    compression = raw("compression")
    if compression not in COMPRESSIONS:
        raise _bad("compression", compression, f"one of {', '.join(COMPRESSIONS)}")
    if compression != "none" and storage != "mcap":
        raise _bad("compression", compression, f"none with storage {storage} (zstd compresses MCAP chunks)")
    writing = SinkOptions(compression, number("flush_period_s"), number("max_bag_duration_s"),
                          number("max_bag_size_mib"))
    return RecorderParams(path, storage, selected, exclude, overwrite, int(depth), stamp, float(period),
                          flag("announce_ready"), writing)
