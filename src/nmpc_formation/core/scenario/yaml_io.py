"""Reading a scenario file: UTF-8 YAML of at most 1 MiB, each key once, ``1e-3`` a number (YAML 1.2)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from ..errors import ScenarioError

__all__ = ["read_yaml", "MAX_FILE_BYTES"]

MAX_FILE_BYTES = 1 << 20
"""A scenario file is a few kB; anything above 1 MiB is not one (and /dev/zero would never end)."""

_FLOAT_1_2 = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
"""Floats in exponent form without a dot (1e-3): YAML 1.2 numbers that YAML 1.1 (PyYAML) reads as strings."""


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key: Any, line: int, first: int) -> None:
        super().__init__(f"duplicate key {key!r}")
        self.key, self.line, self.first = key, line, first


class _Loader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses a key given twice in one mapping (PyYAML keeps the last silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class says so
                continue
            line = key_node.start_mark.line + 1
            if first is not None:
                raise _DuplicateKey(key, line, first)
            seen[key] = line
        return super().construct_mapping(node, deep)


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789"))


def read_yaml(path: str | Path) -> Any:
    """The YAML document of a scenario file, or ScenarioError with one line (unreadable, too large, not
    UTF-8, not YAML, a key twice, nested too deeply). Also reads 1e-3 as a number."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        msg = f"scenario {p}: cannot be read ({exc.strerror or exc})"
        raise ScenarioError(msg) from None
    if len(raw) > MAX_FILE_BYTES:
        msg = f"scenario {p}: larger than {MAX_FILE_BYTES} bytes: must be a scenario YAML file (a few kB)"
        raise ScenarioError(msg)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        msg = (f"scenario {p}: byte 0x{raw[exc.start]:02x} at offset {exc.start} is not UTF-8: must be a UTF-8 "
               "text file")
        raise ScenarioError(msg) from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader
    except _DuplicateKey as exc:
        msg = (f"scenario {p}: key '{exc.key}' at line {exc.line} is given twice (first at line {exc.first}): "
               "each key must appear once in its mapping")
        raise ScenarioError(msg) from None
    except yaml.reader.ReaderError as exc:
        msg = f"scenario {p}: character #x{exc.character:04x} at offset {exc.position}: must be a YAML text file"
        raise ScenarioError(msg) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        msg = f"scenario {p}: not valid YAML{where}"
        raise ScenarioError(msg) from None
    except RecursionError:
        msg = f"scenario {p}: nested too deeply to read: must be a scenario mapping a few levels deep"
        raise ScenarioError(msg) from None
