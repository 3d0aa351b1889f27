"""Errors the user sees: each names the field (or file) that is wrong, before anything flies."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range.

    ``field`` is the dotted path of the offending value (``waypoints[2].hold``,
    ``vehicle.mass``, ``posCtlPid.xKq``), so the message can be mapped to the file the user
    wrote or to the firmware's parameter tree.
    """

    def __init__(self, field: str, problem: str, source: str | None = None) -> None:
        for name in (field, field.split(" ")[-1]):  # a wrapped error that named it already
            if name and problem.startswith(f"{name}: "):
                problem = problem[len(name) + 2:]
                break
        self.field = field
        self.problem = problem
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {problem}")
