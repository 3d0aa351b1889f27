"""Sequence plans: a flight written as the ground station's commands, one step after another.

Why a second plan form: the waypoint plans (:mod:`.plan`) fly the report's position-PID
experiment, where the simulator itself is the commander. A user of the real Crazyflie writes
a *script* instead — cflib's ``HighLevelCommander`` takeoff / go_to / trajectories, or a
stream of ``Commander`` setpoints at some rate — and wants to fly the same script here. A
sequence plan is that script as data::

    name: step_x
    timeout: 30.0
    gains: {}                  # firmware parameter names; empty = firmware defaults
    sequence:                  # each step starts when the previous one is done
      - takeoff: {height: 1.0, duration: 2.0}
      - wait: 3.0
      - go_to: {position: [0.5, 0.0, 1.0], yaw: 0.0, duration: 2.0}
      - setpoints: {type: hover, rate: 10, duration: 2.0, values: [0.2, 0.0, 0.0, 1.0]}
      - notify_stop: {}
      - land: {height: 0.0, duration: 2.0}
      - stop: {}

Steps (``STEP_KINDS``; fields in brackets are optional, with their default):

* ``takeoff`` / ``land``: height (m, absolute), duration (s) [yaw: null (rad; null = keep
  the current yaw), group_mask: 0] — wait ``duration``
  (takeoff height > 0, land height >= 0).
* ``go_to``: position [x, y, z] (m), duration (s) [yaw: 0.0 (rad), relative: false,
  linear: false, group_mask: 0] — waits ``duration``.
* ``wait``: seconds (``wait: 3.0`` or ``wait: {seconds: 3.0}``) — sends nothing.
* ``stop`` [group_mask: 0], ``set_group_mask``: group_mask, ``notify_stop``
  [remain_valid_ms: 0] — take no time.
* ``upload_trajectory``: id, pieces (1 to 31 rows of 33 numbers, cflib's CSV order
  ``[duration, x0..x7, y0..y7, z0..z7, yaw0..yaw7]``) — takes no time.
* ``start_trajectory``: id [timescale: 1.0, relative: false, reversed: false,
  relative_yaw: false, group_mask: 0] — waits the trajectory's duration × timescale.
* ``setpoints``: type (``SETPOINT_TYPES``), rate (Hz), duration (s), values (the cflib
  call's arguments in order, in its units; or a list of rows, one row per send) — streams
  for ``duration``, one send every ``1/rate`` s, the first at the step's start.

Each step becomes the commands of COMMANDS.md (:class:`Command`: the cflib method's name and
keyword arguments, units as cflib sends them). Limits come from the firmware
(``crtp_commander_high_level.c``/``.h``, as emulated in
:mod:`crazyflie_sil.firmware.high_level_commander`): trajectory ids 0…30
(``NUM_TRAJECTORY_DEFINITIONS`` 31), 4096 bytes of trajectory memory = 31 poly4d pieces of
132 bytes, group masks uint8. cflib's ``upload_trajectory`` always writes from memory offset
0, so a later upload overwrites the pieces of an earlier id; starting an id whose pieces were
overwritten is refused (it would fly the other trajectory's pieces).

**Time.** Commands are sent on the ground station's command tick (a parameter, default
:data:`DEFAULT_TICK` = 0.01 s, the firmware's 100 Hz high-level/position rate). Every time is
an integer tick count, computed in exact rational arithmetic from the decimal numbers the
user wrote (a float is taken as its shortest decimal ``repr``, so ``0.07`` is 7/100, not the
binary 0.0700000000000000067): a moment at *s* seconds after its step's start is sent on the
first tick at or after it, ``ceil(s / tick)`` — so a step never starts before the previous
one is done — where *s* within a millionth of a tick past a tick counts as that tick. The
reported time of tick *k* is the float nearest to ``k × tick`` (``k/100`` for 0.01 s), i.e.
the same float as ``10k / 1000`` on the 1 kHz stabilizer clock; t = 0 is the plan's start
(the first step's), a caller flying it later adds its own offset. Commands on the same tick
are sent in list order. A stream's number of sends is ``ceil(duration × rate)`` by the same
rule, and a stream faster than the tick is refused (two sends would share a tick). The plan
is complete at :func:`end_time` (the last step done); that must be before ``timeout``. Both
are checked when loading, at the default tick, and again by the player at its tick.

Everything is validated before flying, with a :class:`~crazyflie_sil.errors.ConfigError`
naming the field (``sequence[3].go_to.duration: must be > 0, got 0``), unknown step kinds
and fields refused with a did-you-mean.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, ClassVar

from crazyflie_sil.errors import ConfigError

__all__ = ["DEFAULT_TICK", "MAX_PIECES", "NUM_TRAJECTORY_IDS", "PIECE_LENGTH",
           "SETPOINT_TYPES", "STEP_KINDS", "Command", "GoTo", "Land", "NotifyStop",
           "SequencePlan", "SetGroupMask", "Setpoints", "StartTrajectory", "Step", "Stop",
           "Takeoff", "UploadTrajectory", "Wait", "commands", "end_time", "flight_time",
           "sequence_plan_from_dict", "step_times"]

DEFAULT_TICK = 0.01
"""s: the command tick, the firmware's 100 Hz high-level commander / position rate."""
NUM_TRAJECTORY_IDS = 31
"""``NUM_TRAJECTORY_DEFINITIONS``: trajectory ids 0…30."""
MAX_PIECES = 31
"""Poly4d pieces (132 bytes each) in the firmware's 4096-byte trajectory memory."""
PIECE_LENGTH = 33
"""Numbers per piece: duration, then 8 coefficients each for x, y, z, yaw."""
_UINT8 = 255
_UINT16 = 0xFFFF
_UINT32 = 0xFFFFFFFF
_ZERO = Fraction(0)
_EPS = Fraction(1, 10**6)
"""A moment this close (in ticks, or in sends) past a whole tick counts as that tick."""

_PLAN_KEYS = ("name", "timeout", "gains", "sequence")
_WAYPOINT_ONLY = ("waypoints", "tolerance", "yaw_deg")


# ----------------------------------------------------------------------------- values


@dataclass(frozen=True)
class _Ctx:
    source: str
    bbox_xy: float
    bbox_z: float


def _exact(x: float) -> Fraction:
    """The decimal the user wrote: a float's shortest ``repr`` as an exact fraction."""
    return Fraction(repr(x)) if isinstance(x, float) else Fraction(x)


def _ceil_units(x: Fraction) -> int:
    """``ceil(x)``, except that ``x`` within :data:`_EPS` past a whole number is that number."""
    n = math.floor(x)
    return n if x - n <= _EPS else n + 1


def _did_you_mean(word: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(known), n=1)
    return f" (did you mean {close[0]}?)" if close else f" (known: {', '.join(known)})"


def _real(value: Any, name: str, ctx: _Ctx, *, positive: bool = False,
          minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(name, f"must be a number, got {value!r}", ctx.source)
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(name, f"must be finite, got {value!r}", ctx.source)
    if positive and x <= 0.0:
        raise ConfigError(name, f"must be > 0, got {value!r}", ctx.source)
    if minimum is not None and x < minimum:
        raise ConfigError(name, f"must be >= {minimum:g}, got {value!r}", ctx.source)
    return x


def _integer(value: Any, name: str, ctx: _Ctx, lo: int, hi: int, what: str = "") -> int:
    """An integer in [lo, hi]; an integral float (``1e0``, ``3.0``) is that integer."""
    ok = not isinstance(value, bool) and (
        isinstance(value, int) or (isinstance(value, float) and value.is_integer()))
    if not ok or not lo <= int(value) <= hi:
        raise ConfigError(name, f"must be an integer in [{lo}, {hi}]{what}, got {value!r}",
                          ctx.source)
    return int(value)


def _flag(value: Any, name: str, ctx: _Ctx) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(name, f"must be true or false, got {value!r}", ctx.source)
    return value


def _vector(value: Any, name: str, ctx: _Ctx, n: int, what: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ConfigError(name, f"must be {what} ({n} numbers), got {value!r}", ctx.source)
    return tuple(_real(v, f"{name}[{j}]", ctx) for j, v in enumerate(value))


def _check_position(xyz: Sequence[float], name: str, ctx: _Ctx) -> None:
    """An absolute position must be inside the vehicle's crash box and not below the ground:
    anything else is unreachable, refused here rather than ending the flight as a crash."""
    if abs(xyz[0]) >= ctx.bbox_xy or abs(xyz[1]) >= ctx.bbox_xy or xyz[2] >= ctx.bbox_z:
        raise ConfigError(name, f"{list(xyz)} is outside the flight box (|x|,|y| < "
                          f"{ctx.bbox_xy:g} m, z < {ctx.bbox_z:g} m): unreachable", ctx.source)
    if xyz[2] < 0.0:
        raise ConfigError(name, f"z = {xyz[2]:g} m is below the ground: unreachable",
                          ctx.source)


def _check_height(z: float, name: str, ctx: _Ctx) -> None:
    if z >= ctx.bbox_z:
        raise ConfigError(name, f"{z:g} m is above the flight box (z < {ctx.bbox_z:g} m): "
                          "unreachable", ctx.source)


class _Fields:
    """One step's mapping of fields: unknown keys refused (with a did-you-mean), required
    ones checked, each value read with its dotted path for the error message."""

    def __init__(self, raw: Any, where: str, known: Sequence[str], ctx: _Ctx) -> None:
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            raise ConfigError(where, f"must be a mapping of its fields ({', '.join(known)}), "
                              f"got {raw!r}", ctx.source)
        for key in raw:
            if key not in known:
                raise ConfigError(f"{where}.{key}",
                                  "unknown field" + _did_you_mean(str(key), known), ctx.source)
        self.raw = raw
        self.where = where
        self.ctx = ctx

    def path(self, key: str) -> str:
        return f"{self.where}.{key}"

    def get(self, key: str, default: Any = ...) -> Any:
        if key not in self.raw:
            if default is ...:
                raise ConfigError(self.path(key), "missing", self.ctx.source)
            return default
        return self.raw[key]

    def real(self, key: str, default: Any = ..., **limits: Any) -> float:
        return _real(self.get(key, default), self.path(key), self.ctx, **limits)

    def integer(self, key: str, lo: int, hi: int, default: Any = ..., what: str = "") -> int:
        return _integer(self.get(key, default), self.path(key), self.ctx, lo, hi, what)

    def flag(self, key: str, default: bool = False) -> bool:
        return _flag(self.get(key, default), self.path(key), self.ctx)

    def group_mask(self) -> int:
        return self.integer("group_mask", 0, _UINT8, 0, " (uint8; 0 = all groups)")

    def trajectory_id(self) -> int:
        return self.integer("id", 0, NUM_TRAJECTORY_IDS - 1, ...,
                            f" ({NUM_TRAJECTORY_IDS} trajectory ids)")


Event = tuple[Fraction, str, dict[str, Any]]
"""A command at an exact offset (s) from its step's start."""


# ----------------------------------------------------------------------------- steps


@dataclass(frozen=True)
class _Vertical:
    """What takeoff and land share: the same fields, commands and wait."""

    height: float
    duration: float
    yaw: float | None = None
    group_mask: int = 0
    KIND: ClassVar[str] = ""
    FIELDS: ClassVar[tuple[str, ...]] = ("height", "duration", "yaw", "group_mask")

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> _Vertical:
        f = _Fields(raw, where, cls.FIELDS, ctx)
        height = f.real("height", positive=cls.KIND == "takeoff",
                        minimum=0.0 if cls.KIND == "land" else None)
        _check_height(height, f.path("height"), ctx)
        yaw = f.get("yaw", None)
        return cls(height=height, duration=f.real("duration", positive=True),
                   yaw=None if yaw is None else _real(yaw, f.path("yaw"), ctx),
                   group_mask=f.group_mask())

    def events(self) -> list[Event]:
        return [(_ZERO, self.KIND, {"absolute_height_m": self.height,
                                    "duration_s": self.duration,
                                    "group_mask": self.group_mask, "yaw": self.yaw})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _exact(self.duration)

    def to_dict(self) -> dict[str, Any]:
        return {self.KIND: {"height": self.height, "duration": self.duration, "yaw": self.yaw,
                            "group_mask": self.group_mask}}


@dataclass(frozen=True)
class Takeoff(_Vertical):
    """cflib ``takeoff(absolute_height_m, duration_s, group_mask, yaw)``; waits ``duration``.
    Height > 0; yaw ``None`` keeps the current yaw."""

    KIND: ClassVar[str] = "takeoff"


@dataclass(frozen=True)
class Land(_Vertical):
    """cflib ``land(absolute_height_m, duration_s, group_mask, yaw)``; waits ``duration``.
    Height >= 0; yaw ``None`` keeps the current yaw."""

    KIND: ClassVar[str] = "land"


@dataclass(frozen=True)
class GoTo:
    """cflib ``go_to(x, y, z, yaw, duration_s, relative, linear, group_mask)``, yaw in rad;
    waits ``duration``. An absolute goal must be inside the flight box."""

    position: tuple[float, float, float]
    duration: float
    yaw: float = 0.0
    relative: bool = False
    linear: bool = False
    group_mask: int = 0
    KIND: ClassVar[str] = "go_to"
    FIELDS: ClassVar[tuple[str, ...]] = ("position", "yaw", "duration", "relative", "linear",
                                         "group_mask")

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> GoTo:
        f = _Fields(raw, where, cls.FIELDS, ctx)
        pos = _vector(f.get("position"), f.path("position"), ctx, 3, "[x, y, z]")
        relative = f.flag("relative")
        if not relative:
            _check_position(pos, f.path("position"), ctx)
        return cls(position=pos, duration=f.real("duration", positive=True),  # type: ignore[arg-type]
                   yaw=f.real("yaw", 0.0), relative=relative, linear=f.flag("linear"),
                   group_mask=f.group_mask())

    def events(self) -> list[Event]:
        x, y, z = self.position
        return [(_ZERO, "go_to", {"x": x, "y": y, "z": z, "yaw": self.yaw,
                                  "duration_s": self.duration, "relative": self.relative,
                                  "linear": self.linear, "group_mask": self.group_mask})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _exact(self.duration)

    def to_dict(self) -> dict[str, Any]:
        return {"go_to": {"position": list(self.position), "yaw": self.yaw,
                          "duration": self.duration, "relative": self.relative,
                          "linear": self.linear, "group_mask": self.group_mask}}


@dataclass(frozen=True)
class Wait:
    """Send nothing for ``seconds``."""

    seconds: float
    KIND: ClassVar[str] = "wait"

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> Wait:
        if isinstance(raw, dict):
            return cls(_Fields(raw, where, ("seconds",), ctx).real("seconds", positive=True))
        return cls(_real(raw, where, ctx, positive=True))

    def events(self) -> list[Event]:
        return []

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _exact(self.seconds)

    def to_dict(self) -> dict[str, Any]:
        return {"wait": self.seconds}


@dataclass(frozen=True)
class Stop:
    """cflib ``stop(group_mask)``: the high-level commander's planner → IDLE (motors off)."""

    group_mask: int = 0
    KIND: ClassVar[str] = "stop"

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> Stop:
        return cls(_Fields(raw, where, ("group_mask",), ctx).group_mask())

    def events(self) -> list[Event]:
        return [(_ZERO, "stop", {"group_mask": self.group_mask})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _ZERO

    def to_dict(self) -> dict[str, Any]:
        return {"stop": {"group_mask": self.group_mask}}


@dataclass(frozen=True)
class SetGroupMask:
    """cflib ``set_group_mask(group_mask)``: which group masks this drone obeys."""

    group_mask: int
    KIND: ClassVar[str] = "set_group_mask"

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> SetGroupMask:
        f = _Fields(raw, where, ("group_mask",), ctx)
        return cls(f.integer("group_mask", 0, _UINT8, ..., " (uint8)"))

    def events(self) -> list[Event]:
        return [(_ZERO, "set_group_mask", {"group_mask": self.group_mask})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _ZERO

    def to_dict(self) -> dict[str, Any]:
        return {"set_group_mask": {"group_mask": self.group_mask}}


@dataclass(frozen=True)
class NotifyStop:
    """cflib ``send_notify_setpoint_stop(remain_valid_milliseconds)``: hand control from the
    streamed setpoints back to the high-level commander (uint32 ms)."""

    remain_valid_ms: int = 0
    KIND: ClassVar[str] = "notify_stop"

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> NotifyStop:
        f = _Fields(raw, where, ("remain_valid_ms",), ctx)
        return cls(f.integer("remain_valid_ms", 0, _UINT32, 0, " (uint32 ms)"))

    def events(self) -> list[Event]:
        return [(_ZERO, "send_notify_setpoint_stop",
                 {"remain_valid_milliseconds": self.remain_valid_ms})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _ZERO

    def to_dict(self) -> dict[str, Any]:
        return {"notify_stop": {"remain_valid_ms": self.remain_valid_ms}}


@dataclass(frozen=True)
class UploadTrajectory:
    """cflib's trajectory-memory write of ``pieces`` at offset 0 and
    ``define_trajectory(id, 0, len(pieces))``; takes no time. Each piece is 33 numbers
    ``[duration, x0..x7, y0..y7, z0..z7, yaw0..yaw7]`` (ascending polynomial coefficients,
    duration > 0)."""

    id: int
    pieces: tuple[tuple[float, ...], ...]
    KIND: ClassVar[str] = "upload_trajectory"

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> UploadTrajectory:
        f = _Fields(raw, where, ("id", "pieces"), ctx)
        tid = f.trajectory_id()
        raw_pieces = f.get("pieces")
        name = f.path("pieces")
        if not isinstance(raw_pieces, list) or not raw_pieces:
            raise ConfigError(name, "must be a non-empty list of pieces (33 numbers each)",
                              ctx.source)
        if len(raw_pieces) > MAX_PIECES:
            raise ConfigError(name, f"{len(raw_pieces)} pieces do not fit the firmware's "
                              f"4096-byte trajectory memory ({MAX_PIECES} pieces of 132 bytes)",
                              ctx.source)
        pieces = []
        for j, piece in enumerate(raw_pieces):
            p = _vector(piece, f"{name}[{j}]", ctx, PIECE_LENGTH,
                        "[duration, x0..x7, y0..y7, z0..z7, yaw0..yaw7]")
            _real(p[0], f"{name}[{j}][0]", ctx, positive=True)
            pieces.append(p)
        return cls(id=tid, pieces=tuple(pieces))

    def trajectory_seconds(self) -> Fraction:
        """The trajectory's duration at timescale 1 (the pieces' durations, exactly)."""
        total = _ZERO
        for piece in self.pieces:
            total += _exact(piece[0])
        return total

    def events(self) -> list[Event]:
        return [(_ZERO, "upload_trajectory",
                 {"trajectory_id": self.id, "pieces": [list(p) for p in self.pieces]})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _ZERO

    def to_dict(self) -> dict[str, Any]:
        return {"upload_trajectory": {"id": self.id, "pieces": [list(p) for p in self.pieces]}}


@dataclass(frozen=True)
class StartTrajectory:
    """cflib ``start_trajectory(trajectory_id, time_scale, relative, reversed, relative_yaw,
    group_mask)``; waits the trajectory's duration × ``timescale``."""

    id: int
    timescale: float = 1.0
    relative: bool = False
    reversed: bool = False
    relative_yaw: bool = False
    group_mask: int = 0
    KIND: ClassVar[str] = "start_trajectory"
    FIELDS: ClassVar[tuple[str, ...]] = ("id", "timescale", "relative", "reversed",
                                         "relative_yaw", "group_mask")

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> StartTrajectory:
        f = _Fields(raw, where, cls.FIELDS, ctx)
        step = cls(id=f.trajectory_id(), timescale=f.real("timescale", 1.0, positive=True),
                   relative=f.flag("relative"), reversed=f.flag("reversed"),
                   relative_yaw=f.flag("relative_yaw"), group_mask=f.group_mask())
        if step.relative_yaw and not step.relative:
            # planner.c applies the yaw rotation only inside its `relative` branch
            raise ConfigError(f.path("relative_yaw"), "has no effect without relative: true "
                              "(the firmware rotates only a relative trajectory)", ctx.source)
        return step

    def events(self) -> list[Event]:
        return [(_ZERO, "start_trajectory",
                 {"trajectory_id": self.id, "time_scale": self.timescale,
                  "relative": self.relative, "reversed": self.reversed,
                  "relative_yaw": self.relative_yaw, "group_mask": self.group_mask})]

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        if self.id not in trajectories:
            raise ConfigError("start_trajectory.id",
                              f"trajectory {self.id} is not uploaded before it starts")
        return trajectories[self.id] * _exact(self.timescale)

    def to_dict(self) -> dict[str, Any]:
        return {"start_trajectory": {"id": self.id, "timescale": self.timescale,
                                     "relative": self.relative, "reversed": self.reversed,
                                     "relative_yaw": self.relative_yaw,
                                     "group_mask": self.group_mask}}


# A setpoint type: the cflib Commander method and its arguments (name, shape), where the
# shape is "num" (a number), "u16" (an integer 0..65535), "vec3" or "quat" (lists).
SETPOINT_TYPES: dict[str, tuple[str, tuple[tuple[str, str], ...]]] = {
    "legacy": ("send_setpoint",
               (("roll", "num"), ("pitch", "num"), ("yawrate", "num"), ("thrust", "u16"))),
    "velocity_world": ("send_velocity_world_setpoint",
                       (("vx", "num"), ("vy", "num"), ("vz", "num"), ("yawrate", "num"))),
    "zdistance": ("send_zdistance_setpoint",
                  (("roll", "num"), ("pitch", "num"), ("yawrate", "num"), ("zdistance", "num"))),
    "hover": ("send_hover_setpoint",
              (("vx", "num"), ("vy", "num"), ("yawrate", "num"), ("zdistance", "num"))),
    "full_state": ("send_full_state_setpoint",
                   (("pos", "vec3"), ("vel", "vec3"), ("acc", "vec3"), ("orientation", "quat"),
                    ("rollrate", "num"), ("pitchrate", "num"), ("yawrate", "num"))),
    "position": ("send_position_setpoint",
                 (("x", "num"), ("y", "num"), ("z", "num"), ("yaw", "num"))),
    "stop": ("send_stop_setpoint", ()),
}
"""Streamed setpoint types (cflib ``Commander``), units as cflib sends them: roll/pitch deg,
yaw deg (position), rates deg/s, legacy thrust 0..65535, m and m/s, quaternion [x, y, z, w]."""
_SETPOINT_ALIASES = {"rpyt": "legacy"}
_MAX_RATE = 1000.0
"""Hz: the stabilizer loop; no setpoint is used faster."""


def _parse_row(raw: Any, name: str, args: tuple[tuple[str, str], ...], ctx: _Ctx,
               kind: str) -> tuple[Any, ...]:
    arg_names = ", ".join(a for a, _ in args)
    if not isinstance(raw, (list, tuple)) or len(raw) != len(args):
        raise ConfigError(name, f"must be the {len(args)} arguments [{arg_names}] of a "
                          f"{kind} setpoint, got {raw!r}", ctx.source)
    row: list[Any] = []
    for j, ((arg, shape), value) in enumerate(zip(args, raw, strict=True)):
        where = f"{name}[{j}]"
        if shape == "num":
            row.append(_real(value, where, ctx))
        elif shape == "u16":
            row.append(_integer(value, where, ctx, 0, _UINT16, f" ({arg}, uint16)"))
        elif shape == "vec3":
            row.append(_vector(value, where, ctx, 3, f"{arg} [x, y, z]"))
        else:
            q = _vector(value, where, ctx, 4, f"{arg} quaternion [x, y, z, w]")
            if not math.fsum(c * c for c in q) > 0.0:
                raise ConfigError(where, "quaternion must not be zero", ctx.source)
            row.append(q)
    names = [a for a, _ in args]
    if kind == "position":
        _check_position(row[:3], name, ctx)
    elif kind == "full_state":
        _check_position(row[0], f"{name}[0]", ctx)
    elif kind in ("hover", "zdistance"):
        j = names.index("zdistance")
        if row[j] < 0.0:
            raise ConfigError(f"{name}[{j}]", f"zdistance {row[j]:g} m is below the ground",
                              ctx.source)
        _check_height(row[j], f"{name}[{j}]", ctx)
    return tuple(row)


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


@dataclass(frozen=True)
class Setpoints:
    """Stream one :data:`SETPOINT_TYPES` setpoint for ``duration`` at ``rate``: send *i* at
    ``i / rate`` s after the step's start while that is before ``duration``. ``rows`` holds
    the cflib arguments; ``repeat`` sends its one row every time, otherwise row *i* is sent
    at send *i* (``values`` given as rows; ``duration`` then defaults to rows / rate)."""

    type: str
    rate: float
    duration: float
    rows: tuple[tuple[Any, ...], ...]
    repeat: bool = True
    KIND: ClassVar[str] = "setpoints"
    FIELDS: ClassVar[tuple[str, ...]] = ("type", "rate", "duration", "values")

    @classmethod
    def parse(cls, raw: Any, where: str, ctx: _Ctx) -> Setpoints:
        f = _Fields(raw, where, cls.FIELDS, ctx)
        kind = f.get("type")
        kind = _SETPOINT_ALIASES.get(kind, kind) if isinstance(kind, str) else kind
        if not isinstance(kind, str) or kind not in SETPOINT_TYPES:
            known = sorted([*SETPOINT_TYPES, *_SETPOINT_ALIASES])
            raise ConfigError(f.path("type"), f"unknown setpoint type {kind!r}"
                              + _did_you_mean(str(kind), known), ctx.source)
        args = SETPOINT_TYPES[kind][1]
        rate = f.real("rate", positive=True)
        if rate > _MAX_RATE:
            raise ConfigError(f.path("rate"), f"must be <= {_MAX_RATE:g} Hz (the stabilizer "
                              f"loop), got {rate:g}", ctx.source)
        values = f.get("values", [] if not args else ...)
        name = f.path("values")
        if not isinstance(values, list):
            raise ConfigError(name, f"must be a list of the setpoint's arguments, got "
                              f"{values!r}", ctx.source)
        # rows: a list of lists whose first element has the shape of the first argument's
        # row (a list where the first argument is a number, a list of lists for full_state)
        first_is_list = bool(args) and args[0][1] != "num"
        repeat = not (args and values and isinstance(values[0], list) and (
            not first_is_list or (values[0] and isinstance(values[0][0], list))))
        if repeat:
            rows = (_parse_row(values, name, args, ctx, kind),)
            duration = f.real("duration", positive=True)
        else:
            rows = tuple(_parse_row(r, f"{name}[{i}]", args, ctx, kind)
                         for i, r in enumerate(values))
            if "duration" in f.raw:
                duration = f.real("duration", positive=True)
                sends = _ceil_units(_exact(duration) * _exact(rate))
                if sends != len(rows):
                    raise ConfigError(name, f"{len(rows)} rows for {sends} sends ({duration:g} "
                                      f"s at {rate:g} Hz): give one row per send, or leave "
                                      "duration out", ctx.source)
            else:
                duration = float(Fraction(len(rows)) / _exact(rate))
        return cls(type=kind, rate=rate, duration=duration, rows=rows, repeat=repeat)

    def sends(self) -> int:
        if not self.repeat:
            return len(self.rows)
        return _ceil_units(_exact(self.duration) * _exact(self.rate))

    def events(self) -> list[Event]:
        method, args = SETPOINT_TYPES[self.type]
        period = 1 / _exact(self.rate)
        out: list[Event] = []
        for i in range(self.sends()):
            row = self.rows[0] if self.repeat else self.rows[i]
            out.append((i * period, method,
                        {a: _plain(v) for (a, _), v in zip(args, row, strict=True)}))
        return out

    def length(self, trajectories: dict[int, Fraction]) -> Fraction:
        return _exact(self.duration)

    def to_dict(self) -> dict[str, Any]:
        rows = [[_plain(v) for v in row] for row in self.rows]
        return {"setpoints": {"type": self.type, "rate": self.rate, "duration": self.duration,
                              "values": rows[0] if self.repeat else rows}}


Step = (Takeoff | Land | GoTo | Wait | Stop | SetGroupMask | NotifyStop | UploadTrajectory
        | StartTrajectory | Setpoints)
"""One validated step of a sequence plan."""

_STEP_TYPES: dict[str, Any] = {cls.KIND: cls for cls in (
    Takeoff, Land, GoTo, Wait, Stop, SetGroupMask, NotifyStop, UploadTrajectory,
    StartTrajectory, Setpoints)}
STEP_KINDS: tuple[str, ...] = tuple(_STEP_TYPES)
_NO_FIELDS_NEEDED = ("stop", "notify_stop")


# ----------------------------------------------------------------------------- the plan


@dataclass(frozen=True)
class SequencePlan:
    """A flight as a sequence of ground-station steps (module docstring). ``source`` (the
    file it came from) is not part of the plan's identity: equal plans compare equal."""

    name: str
    steps: tuple[Step, ...]
    timeout: float = 60.0
    gains: dict[str, float] = field(default_factory=dict)
    source: str = field(default="", compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain data (recorded in the bag's run record); loads back equal."""
        return {
            "name": self.name,
            "timeout": self.timeout,
            "gains": dict(self.gains),
            "sequence": [s.to_dict() for s in self.steps],
        }


def _parse_step(raw: Any, where: str, ctx: _Ctx) -> Step:
    if isinstance(raw, str) and raw in _NO_FIELDS_NEEDED:
        raw = {raw: None}
    if not isinstance(raw, dict) or len(raw) != 1:
        hint = ""
        if isinstance(raw, dict) and any(raw.get(k, 0) is None for k in _STEP_TYPES):
            hint = " (indent the step's fields under its kind, e.g. `- takeoff: {height: 1}`)"
        keys = f" {sorted(map(str, raw))}" if isinstance(raw, dict) else f" {raw!r}"
        raise ConfigError(where, "a step is a mapping with one key, its kind (one of "
                          f"{', '.join(STEP_KINDS)}), got{keys}{hint}", ctx.source)
    (kind, body), = raw.items()
    if kind not in _STEP_TYPES:
        raise ConfigError(f"{where}.{kind}",
                          "unknown step kind" + _did_you_mean(str(kind), STEP_KINDS), ctx.source)
    return _STEP_TYPES[kind].parse(body, f"{where}.{kind}", ctx)


def _check_trajectories(steps: Sequence[Step], ctx: _Ctx) -> None:
    """Every start follows an upload of its id whose pieces are still in memory: each
    upload writes from offset 0, over the first pieces of every earlier one."""
    memory: list[tuple[float, ...]] = []
    defined: dict[int, tuple[tuple[float, ...], ...]] = {}
    uploaded_at: dict[int, int] = {}
    for i, step in enumerate(steps):
        if isinstance(step, UploadTrajectory):
            memory[:len(step.pieces)] = step.pieces
            defined[step.id] = step.pieces
            uploaded_at[step.id] = i
        elif isinstance(step, StartTrajectory):
            name = f"sequence[{i}].start_trajectory.id"
            if step.id not in defined:
                raise ConfigError(name, f"trajectory {step.id} is not uploaded before this "
                                  "step (add an upload_trajectory step with that id)",
                                  ctx.source)
            pieces = defined[step.id]
            if tuple(memory[:len(pieces)]) != pieces:
                raise ConfigError(name, f"trajectory {step.id} (uploaded at "
                                  f"sequence[{uploaded_at[step.id]}]) was overwritten by a "
                                  "later upload: every upload writes the trajectory memory "
                                  "from offset 0; upload it again before starting it",
                                  ctx.source)


def sequence_plan_from_dict(data: Any, source: str = "<plan>", bbox_xy: float = 10.0,
                            bbox_z: float = 10.0, tick: float = DEFAULT_TICK) -> SequencePlan:
    """Validate plain data (as parsed from YAML) into a :class:`SequencePlan`.

    ``bbox_xy``/``bbox_z`` are the vehicle's crash box (absolute goals outside it are
    refused); ``tick`` the command tick at which the plan must end before ``timeout``.
    """
    ctx = _Ctx(source, bbox_xy, bbox_z)
    if not isinstance(data, dict):
        raise ConfigError("<plan>", f"must be a mapping, got {type(data).__name__}", source)
    for key in data:
        if key in _WAYPOINT_ONLY:
            raise ConfigError(str(key), "is a waypoint-plan field; a sequence plan has "
                              f"{', '.join(_PLAN_KEYS)}", source)
        if key not in _PLAN_KEYS:
            raise ConfigError(str(key), "unknown plan field"
                              + _did_you_mean(str(key), _PLAN_KEYS), source)
    raw_steps = data.get("sequence")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise ConfigError("sequence", "must be a non-empty list of steps", source)
    steps = tuple(_parse_step(raw, f"sequence[{i}]", ctx) for i, raw in enumerate(raw_steps))
    if all(isinstance(s, Wait) for s in steps):
        raise ConfigError("sequence", "sends no command (only waits)", source)
    _check_trajectories(steps, ctx)
    gains_raw = data.get("gains") or {}
    if not isinstance(gains_raw, dict):
        raise ConfigError("gains", "must be a mapping of firmware parameter names to numbers",
                          source)
    gains = {str(k): _real(v, f"gains.{k}", ctx) for k, v in gains_raw.items()}
    plan = SequencePlan(
        name=str(data.get("name", Path(source).stem)),
        steps=steps,
        timeout=_real(data.get("timeout", 60.0), "timeout", ctx, positive=True),
        gains=gains,
        source=source,
    )
    _timeline(plan, tick)  # the rates fit the tick, the plan ends before its timeout
    return plan


# ----------------------------------------------------------------------------- the player


@dataclass(frozen=True)
class Command:
    """One ground-station command (COMMANDS.md): sent at ``t`` (s, simulated, on a command
    tick), ``name`` the cflib method, ``kwargs`` its keyword arguments in cflib's units."""

    t: float
    name: str
    kwargs: dict[str, Any]


@dataclass(frozen=True)
class _Timeline:
    period: Fraction
    commands: tuple[tuple[int, str, dict[str, Any]], ...]
    spans: tuple[tuple[int, int], ...]
    end: int


def _tick_period(tick: float) -> Fraction:
    if isinstance(tick, bool) or not isinstance(tick, (int, float)) \
            or not math.isfinite(tick) or tick <= 0:
        raise ConfigError("tick", f"must be a finite number of seconds > 0, got {tick!r}")
    return _exact(tick)


def _timeline(plan: SequencePlan, tick: float) -> _Timeline:
    """Every command's tick and every step's (start, end) ticks; checks that each stream's
    sends land on distinct ticks and that the plan ends before its timeout."""
    period = _tick_period(tick)
    out: list[tuple[int, str, dict[str, Any]]] = []
    spans: list[tuple[int, int]] = []
    trajectories: dict[int, Fraction] = {}
    k = 0
    for i, step in enumerate(plan.steps):
        where = f"sequence[{i}].{step.KIND}"
        if isinstance(step, UploadTrajectory):
            trajectories[step.id] = step.trajectory_seconds()
        if isinstance(step, Setpoints) and _exact(step.rate) * period > 1:
            raise ConfigError(f"{where}.rate", f"{step.rate:g} Hz is faster than the "
                              f"{float(1 / period):g} Hz command tick: sends would share a "
                              "tick", plan.source)
        try:
            seconds = step.length(trajectories)
        except ConfigError as exc:
            raise ConfigError(f"sequence[{i}].{exc.field}", exc.problem, plan.source) from exc
        for offset, name, kwargs in step.events():
            out.append((k + _ceil_units(offset / period), name, kwargs))
        end = k + _ceil_units(seconds / period)
        spans.append((k, end))
        k = end
    t_end = k * period
    if t_end >= _exact(plan.timeout):
        raise ConfigError("timeout", f"{plan.timeout:g} s is not after the plan's end at "
                          f"{float(t_end):g} s (at the {float(period):g} s command tick): "
                          "the flight would end as timeout", plan.source)
    return _Timeline(period, tuple(out), tuple(spans), k)


def commands(plan: SequencePlan, tick: float = DEFAULT_TICK) -> list[Command]:
    """The plan's commands in sending order, each at its command tick (module docstring:
    ``t`` is the float nearest ``k × tick``). Streams are expanded, one command per send."""
    tl = _timeline(plan, tick)
    return [Command(float(k * tl.period), name, kwargs) for k, name, kwargs in tl.commands]


def end_time(plan: SequencePlan, tick: float = DEFAULT_TICK) -> float:
    """When the last step is done (s): the plan is ``complete`` then."""
    tl = _timeline(plan, tick)
    return float(tl.end * tl.period)


def flight_time(plan: SequencePlan, tick: float = DEFAULT_TICK) -> float:
    """From the first command to :func:`end_time` (s), exactly."""
    tl = _timeline(plan, tick)
    if not tl.commands:
        raise ConfigError("sequence", "sends no command (only waits)", plan.source)
    return float((tl.end - tl.commands[0][0]) * tl.period)


def step_times(plan: SequencePlan, tick: float = DEFAULT_TICK) -> list[tuple[float, float]]:
    """Each step's (start, done) times (s): the next step starts when this one is done."""
    tl = _timeline(plan, tick)
    return [(float(a * tl.period), float(b * tl.period)) for a, b in tl.spans]
