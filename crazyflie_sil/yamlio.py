"""YAML through libyaml when present: PyYAML's pure-Python emitter costs tens of ms per run."""

from __future__ import annotations

from typing import Any

import yaml

_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def dump(data: Any) -> str:
    """Block-style YAML, keys in insertion order."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, default_flow_style=False)


def load(text: str) -> Any:
    return yaml.load(text, Loader=_LOADER)
