"""YAML through libyaml when present: PyYAML's pure-Python emitter costs tens of ms per run.

What users write (profiles, plans, ``--set`` values) is read with :func:`load`, which also
takes numbers in scientific notation without a dot (``1e6``, ``5e-2``, ``-1e-7``) as floats,
as YAML 1.2 and every other tool a user knows does; PyYAML's YAML 1.1 resolver would make
them strings.
"""

from __future__ import annotations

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
