"""The rosbags side of the interfaces: default-valued typestore messages, and QoS specs as rosbags profiles."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from .qos import Durability, History, Liveliness, QosSpec, Reliability

__all__ = ["TypestoreFactory", "bag_qos", "qos_spec"]

_DTYPES = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
           "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32, "int64": np.int64,
           "uint64": np.uint64, "float32": np.float32, "float64": np.float64}


class TypestoreFactory:
    """Message factory of a rosbags typestore: its dataclasses with every field at its ROS default
    (0, '', empty sequences as numpy arrays or lists, nested messages likewise)."""

    def __init__(self, typestore: Any) -> None:
        self.typestore = typestore
        self._makers: dict[str, Callable[[], Any]] = {}

    def __call__(self, msgtype: str) -> Any:
        make = self._makers.get(msgtype)
        if make is None:
            make = self._makers[msgtype] = self._maker(msgtype)
        return make()

    def _maker(self, msgtype: str) -> Callable[[], Any]:
        cls = self.typestore.types[msgtype]
        fields = [(name, self._default(desc)) for name, desc in self.typestore.fielddefs[msgtype][1]]
        return lambda: cls(**{name: make() for name, make in fields})

    def _default(self, desc: tuple[Any, Any]) -> Callable[[], Any]:
        node, rest = desc
        if node == Nodetype.BASE:
            name = rest[0]
            if name == "string":
                return str
            if name == "bool":
                return bool
            return float if name.startswith("float") else int
        if node == Nodetype.NAME:
            return lambda: self(rest)
        (inner, detail), n = rest
        if inner == Nodetype.BASE and detail[0] in _DTYPES:
            dtype = _DTYPES[detail[0]]
            return (lambda: np.zeros(n, dtype)) if node == Nodetype.ARRAY else (lambda: np.zeros(0, dtype))
        if node == Nodetype.ARRAY:
            item = self._default((inner, detail))
            return lambda: [item() for _ in range(n)]
        return list


def _time(ns: int) -> QosTime:
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def bag_qos(spec: QosSpec) -> Qos:
    """rosbags Qos of a spec (same enum values), as metadata.yaml's offered_qos_profiles hold it."""
    return Qos(QosHistory(int(spec.history)), spec.depth, QosReliability(int(spec.reliability)),
               QosDurability(int(spec.durability)), _time(spec.deadline_ns), _time(spec.lifespan_ns),
               QosLiveliness(int(spec.liveliness)), _time(spec.liveliness_lease_ns),
               spec.avoid_ros_namespace_conventions)


def _ns(t: QosTime) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nsec)


def qos_spec(q: Qos) -> QosSpec:
    """The spec of a rosbags Qos (read from a bag's metadata)."""
    return QosSpec(History(q.history.value), int(q.depth), Reliability(q.reliability.value),
                   Durability(q.durability.value), _ns(q.deadline), _ns(q.lifespan), Liveliness(q.liveliness.value),
                   _ns(q.liveliness_lease_duration), bool(q.avoid_ros_namespace_conventions))
