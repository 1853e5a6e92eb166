"""A mapping of a scenario being read: each value through its schema ``Key``, one ``ScenarioError`` line per fault.

A message names the file, the key path, the value as given and what is allowed:
``scenario paper.yaml: key 'controller.dt_s' = 0: must be a number in [0.001, 1] (s)``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any, NoReturn

from ..errors import ScenarioError
from .schema import MAX_LIST, MAX_POSITION_M, MAX_SPEED_MPS, REQUIRED, Key

__all__ = ["Node", "is_name"]

_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,62}")


def is_name(x: Any) -> bool:
    """A vehicle name that is a valid ROS name token (node name, namespace)."""
    return isinstance(x, str) and _NAME_RE.fullmatch(x) is not None and "__" not in x


def _num(x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError
    v = float(x)
    if math.isnan(v):
        raise ValueError
    return v


def _int(x: Any) -> int:
    if isinstance(x, bool) or not isinstance(x, int):
        raise TypeError
    return int(x)


def _nums(x: Any) -> tuple[float, ...]:
    if not isinstance(x, (list, tuple)):
        raise TypeError
    return tuple(_num(e) for e in x)


def _state_ok(x: tuple[float, ...]) -> bool:
    return (len(x) == 4 and all(map(math.isfinite, x)) and 0 < math.hypot(x[0], x[1]) <= MAX_SPEED_MPS
            and abs(x[2]) <= MAX_POSITION_M and abs(x[3]) <= MAX_POSITION_M)


def _convert(key: Key, raw: Any) -> tuple[Any, bool]:
    """(value, whether it is allowed) of a raw YAML value for key; TypeError/ValueError if not even its type."""
    kind = key.kind
    if kind == "section":  # a mapping or list the caller walks; check says which
        return raw, True
    if kind == "number":
        v = _num(raw)
        return v, key.within(v)
    if kind == "integer":
        i = _int(raw)
        return i, key.within(i)
    if kind == "label":
        return str(raw), True
    if kind == "boolean":
        if not isinstance(raw, bool):
            raise TypeError
        return raw, True
    if kind == "choice":
        text = str(raw)
        return text, text in key.choices
    if kind == "name":
        return raw, is_name(raw)
    if kind == "number_or_null":
        if raw is None:
            return None, True
        v = _num(raw)
        return v, key.within(v)
    if kind == "pair":
        p = _nums(raw)
        return p, len(p) == 2 and all(map(key.within, p))
    if kind == "state":
        s = _nums(raw)
        return s, _state_ok(s)
    if kind == "times":
        t = _nums(raw)
        return t, (1 <= len(t) <= MAX_LIST and t[0] == key.lo and t[-1] <= key.hi
                   and all(b > a for a, b in zip(t, t[1:])))
    if kind == "values":
        vs = _nums(raw)
        return vs, all(map(key.within, vs))
    msg = f"unknown key kind {kind!r}"  # not caught by read(): a bug in the schema, not in the file
    raise AssertionError(msg)


class Node:
    """A mapping being read: pops known keys, then refuses whatever is left."""

    def __init__(self, data: Any, path: str, src: str) -> None:
        self.path, self.src = path, src
        if not isinstance(data, dict):
            self.fail(path or "<top>", data, "a mapping of keys")
        self.data = dict(data)

    def fail(self, key: str, value: Any, allowed: str) -> NoReturn:
        msg = f"scenario {self.src}: key '{key}' = {value!r}: must be {allowed}"
        raise ScenarioError(msg)

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def read(self, key: Key, check: Callable[[Any], bool] | None = None, allowed: str = "") -> Any:
        """The value of key (scaled to the core's units), its default when absent; check and allowed, when
        given, replace the schema's (a bound that depends on another key)."""
        allowed = allowed or key.allowed
        if key.name not in self.data:
            if key.default is REQUIRED:
                msg = f"scenario {self.src}: key '{self.key(key.name)}' is missing: it must be {allowed}"
                raise ScenarioError(msg)
            value = key.default
        else:
            raw = self.data.pop(key.name)
            try:
                value, ok = _convert(key, raw)
            except (TypeError, ValueError):
                self.fail(self.key(key.name), raw, allowed)
            if not ok or (check is not None and not check(value)):
                self.fail(self.key(key.name), raw, allowed)
        if key.scale != 1.0 and value is not None:
            value = value * key.scale
        return value

    def read_all(self, keys: tuple[Key, ...]) -> dict[str, Any]:
        """attr -> value of every key of a flat settings block, then refuses a key it does not know."""
        out = {k.attr: self.read(k) for k in keys}
        self.done(tuple(k.name for k in keys))
        return out

    def child(self, name: str, default: Any = ...) -> Node:
        if name not in self.data and default is not ...:
            return Node(default, self.key(name), self.src)
        if name not in self.data:
            msg = f"scenario {self.src}: key '{self.key(name)}' is missing"
            raise ScenarioError(msg)
        return Node(self.data.pop(name), self.key(name), self.src)

    def done(self, allowed: tuple[str, ...]) -> None:
        if self.data:
            extra = sorted(self.data)[0]
            msg = (f"scenario {self.src}: unknown key '{self.key(str(extra))}' (allowed here: "
                   f"{', '.join(allowed)})")
            raise ScenarioError(msg)
