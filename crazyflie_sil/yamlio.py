"""YAML through libyaml when present: PyYAML's pure-Python emitter costs tens of ms per run.

What this package writes for machines (a bag's run record) is :func:`dump_record`: JSON,
which is YAML too, so any YAML reader still opens it, and :func:`load_record` reads it with
the JSON parser. PyYAML builds each value in Python even with libyaml: a run record of a
10,000-waypoint plan (~1 MB) took 3 s to load as YAML and takes milliseconds as JSON.

What users write (profiles, plans, ``--set`` values) is read with :func:`load`, which also
takes numbers in scientific notation without a dot (``1e6``, ``5e-2``, ``-1e-7``) as floats,
as YAML 1.2 and every other tool a user knows does; PyYAML's YAML 1.1 resolver would make
them strings.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import yaml

_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """The safe loader with YAML 1.2's float syntax added (after 1.1's own resolvers)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))
_LOADER = _Loader


def dump(data: Any) -> str:
    """Block-style YAML, keys in insertion order."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, default_flow_style=False)


def load(text: str) -> Any:
    """Parse ``text``; a document nested too deeply for the parser (or for the Python code
    that walks it) is a :class:`yaml.YAMLError` too, so callers report it as malformed."""
    try:
        data = yaml.load(text, Loader=_LOADER)
        _depth(data, 0)
    except RecursionError as exc:
        raise yaml.YAMLError(f"nested more than {MAX_DEPTH} levels deep") from exc
    return data


MAX_DEPTH = 100
"""Nesting accepted in what users write (plans, profiles): far beyond any real file, far
below Python's recursion limit for the code that validates it."""


def _depth(node: Any, level: int) -> None:
    if level > MAX_DEPTH:
        raise RecursionError
    if isinstance(node, dict):
        for v in node.values():
            _depth(v, level + 1)
    elif isinstance(node, list):
        for v in node:
            _depth(v, level + 1)


def read_text(path: Any) -> str:
    """A user's text file (plan, profile, CSV) as str; not UTF-8 → :class:`UnicodeError`
    with the reason, for the caller to name the file."""
    return path.read_text(encoding="utf-8")


class _NotJson(Exception):
    pass


def _float_text(x: float) -> str:
    if not math.isfinite(x):
        raise _NotJson
    text = repr(x)
    if "e" in text and "." not in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"  # YAML 1.1 (PyYAML) floats need the dot
    return text


def _json(data: Any, depth: int) -> str:
    if data is None:
        return "null"
    if data is True or data is False:
        return "true" if data else "false"
    if isinstance(data, int):
        return str(int(data))
    if isinstance(data, float):
        return _float_text(float(data))
    if isinstance(data, str):
        return json.dumps(data, ensure_ascii=False)
    if isinstance(data, (list, tuple)):
        return _collection("[]", [_json(v, depth + 1) for v in data], depth,
                           any(isinstance(v, (dict, list, tuple)) for v in data))
    if isinstance(data, dict):
        if not all(isinstance(k, str) for k in data):
            raise _NotJson
        return _collection("{}", [f"{json.dumps(k, ensure_ascii=False)}: "
                                  f"{_json(v, depth + 1)}" for k, v in data.items()],
                           depth, True)
    raise _NotJson


def _collection(brackets: str, items: list[str], depth: int, nested: bool) -> str:
    if depth < 3 and nested and items:  # an item a line near the top, for human readers
        pad = " " * (depth + 1)
        return (brackets[0] + "\n" + ",\n".join(pad + i for i in items) + "\n" + pad[:-1]
                + brackets[1])
    return brackets[0] + ", ".join(items) + brackets[1]


def dump_record(data: Any) -> str:
    """``data`` as JSON that every YAML reader parses to the same values (JSON is YAML;
    floats keep a dot, ``1.0e-07``, which YAML 1.1 needs), or as block YAML (:func:`dump`)
    when it holds what JSON cannot (inf, nan, keys that are not strings)."""
    try:
        return _json(data, 0)
    except _NotJson:
        return dump(data)


def load_record(text: str) -> Any:
    """What :func:`dump_record` wrote, JSON or YAML (and older bags' YAML)."""
    try:
        return json.loads(text)
    except ValueError:
        return yaml.load(text, Loader=_LOADER)
