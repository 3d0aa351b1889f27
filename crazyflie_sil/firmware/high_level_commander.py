"""The high-level commander (``crtp_commander_high_level.c``), commander.md §3.

:class:`HighLevelCommander` is the firmware module's statics and functions as one object: a
:class:`~.planner.Planner`, the "last setpoint" (position, velocity, yaw) from which new plans
start, the 4096-byte trajectory memory with its 31 trajectory descriptions, the group mask,
the default takeoff/landing velocities and the supervisor's block flag.

* :meth:`~HighLevelCommander.update` is ``crtpCommanderHighLevelGetSetpoint``, run at 100 Hz
  (the stabilizer steps with ``step % HL_DIVIDER == 0``; the caller gates). It evaluates the
  plan at ``t`` first (which ends a finished landing: → IDLE). Then, while the planner is IDLE
  or DISABLED, the state estimate is copied into the last setpoint and IDLE returns the
  **null setpoint** (motors off), DISABLED ``None`` (the firmware leaves the setpoint alone).
  Otherwise the evaluation becomes a :class:`~.setpoint.Setpoint`: x, y, z and yaw absolute,
  roll/pitch/quat disabled, position, velocity, acceleration, jerk, yaw in degrees and the body
  rates ω in deg/s as ``attitude_rate`` (``degrees()`` = ``(180.0f / M_PI_F) * x``); the
  fields the firmware does not write (thrust, roll/pitch, quaternion, body-frame velocity) are
  0, as in its zero-initialised static setpoint. Position, velocity and yaw are remembered as
  the last setpoint. An invalid evaluation while flying disables the planner (``None``).
  So the tick at which a landing ends already gives the null setpoint.
* Commands (the CRTP packets' handlers, newest protocol): :meth:`takeoff`, :meth:`land`
  (duration given; yaw ``None`` = keep the current yaw, ``useCurrentYaw``),
  :meth:`takeoff_with_velocity`, :meth:`land_with_velocity` (duration = |Δz| / velocity, the
  velocity ≤ 0 replaced by ``hlCommander.vtoff``/``vland``; ``relative`` heights are up from /
  down from the last setpoint's z), :meth:`stop`, :meth:`go_to` (``relative``, ``linear``;
  from the last setpoint with its velocity and zero acceleration when IDLE/DISABLED, else from
  the plan's current evaluation), :meth:`start_trajectory` (``timescale``, ``relative``,
  ``relative_yaw``, ``reversed``). Each returns the firmware's result code: 0 accepted,
  1 refused by the planner (takeoff unless IDLE, land while LANDING), ``EBUSY`` while blocked
  (everything but stop). A command whose group is not ours (``g != 0 and g & groupmask == 0``)
  does nothing and returns 0, and so does starting an undefined trajectory id, as in the C.
* Trajectories: :meth:`write_trajectory_memory` (pieces as 33 floats each, x[8] y[8] z[8]
  yaw[8] duration, stored as the little-endian float32 bytes cflib uploads),
  :meth:`define_trajectory` (id, byte offset, piece count), :meth:`upload_trajectory` (both).
  Limits: 4096 bytes of memory (31 pieces of 132 bytes), ids 0…30, ``n_pieces`` a uint8;
  going past them raises :class:`ValueError` naming the field (the firmware answers ENOEXEC
  or reads past its buffer). A started trajectory is decoded from memory when it starts; the
  firmware reads the memory while flying, so overwriting a running trajectory's bytes is not
  seen here until the next start.

Time is an explicit argument, the firmware's float32 seconds: ``float t = usecTimestamp() /
1e6;`` is a *double* division rounded once to float (:func:`firmware_time`), so float32
resolution coarsens as the uptime grows, as on the vehicle. Parameters: ``hlCommander.vtoff``,
``hlCommander.vland`` (float, 0.5 m/s) and ``hlCommander.groupmask`` (uint8, 0).

Followed: bitcraze/crazyflie-firmware ``src/modules/src/crtp_commander_high_level.c`` (2024,
``isBlocked``, ``RATE_DO_EXECUTE`` inside ``GetSetpoint``) with the newer ``GO_TO_2`` (linear)
and ``START_TRAJECTORY_2`` (relative_position, relative_yaw) packets of cflib / the Rust
crazyflie-lib; ``NUM_TRAJECTORY_DEFINITIONS`` 31 from ``crtp_commander_high_level.h``. Not
emulated: compressed trajectories, spiral, the deprecated v1 takeoff/land/set_group_mask
packets, the memory-read path.
"""

from __future__ import annotations

import errno
import math
import numbers
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .cfloat import ZERO, f32
from .planner import Planner, PlannerState
from .pptraj import (
    POLY4D_BYTES,
    POLY4D_FLOATS,
    PiecewiseTraj,
    Poly4d,
    TrajPoint,
    degrees,
    is_traj_eval_valid,
    piecewise_duration,
    radians,
)
from .setpoint import Mode, Setpoint, null_setpoint

__all__ = ["ALL_GROUPS", "DEFAULT_HL_PARAMS", "EBUSY", "ENOEXEC", "HL_DIVIDER",
           "HighLevelCommander", "MAX_PIECES", "NUM_TRAJECTORY_DEFINITIONS", "PlannerView",
           "RATE_HL_COMMANDER", "TRAJECTORY_MEMORY_SIZE", "TRAJECTORY_TYPE_POLY4D",
           "firmware_time"]

RATE_HL_COMMANDER = 100
"""Hz (``RATE_HL_COMMANDER``)."""
HL_DIVIDER = 1000 // RATE_HL_COMMANDER
"""``RATE_DO_EXECUTE(RATE_HL_COMMANDER, step)``: run when ``step % 10 == 0``."""
TRAJECTORY_MEMORY_SIZE = 4096
"""Bytes of trajectory memory."""
MAX_PIECES = TRAJECTORY_MEMORY_SIZE // POLY4D_BYTES
"""31 poly4d pieces of 132 bytes fit in the memory."""
NUM_TRAJECTORY_DEFINITIONS = 31
"""Trajectory ids 0…30."""
ALL_GROUPS = 0
TRAJECTORY_TYPE_POLY4D = 0
"""``CRTP_CHL_TRAJECTORY_TYPE_POLY4D`` (1, compressed, is not emulated)."""
EBUSY = errno.EBUSY
"""Result while the supervisor blocks the commander (16 in newlib and Linux)."""
ENOEXEC = errno.ENOEXEC

DEFAULT_HL_PARAMS: dict[str, float] = {"hlCommander.vtoff": 0.5, "hlCommander.vland": 0.5,
                                       "hlCommander.groupmask": 0}

_VZERO = (ZERO, ZERO, ZERO)
_PIECE_STRUCT = struct.Struct(f"<{POLY4D_FLOATS}f")
_ABS_XYZ_YAW_MODES = Setpoint(
    mode={"x": Mode.ABS, "y": Mode.ABS, "z": Mode.ABS, "yaw": Mode.ABS}).mode


def firmware_time(usec: int) -> np.float32:
    """``float t = usecTimestamp() / 1e6;``: the microsecond count divided in double, then
    rounded once to float32 — the time every high-level command and update uses."""
    if isinstance(usec, bool) or not isinstance(usec, numbers.Integral) or usec < 0:
        raise ValueError(f"usec: must be a non-negative integer, got {usec!r}")
    return f32(int(usec) / 1e6)


def _u8(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
            or not 0 <= int(value) <= 255:
        raise ValueError(f"{name}: must be an integer in [0, 255] (uint8), got {value!r}")
    return int(value)


def _real(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    return float(value)


def _vec(v: Sequence[float], name: str) -> tuple[np.float32, np.float32, np.float32]:
    if len(v) != 3:
        raise ValueError(f"{name}: expected 3 values, got {len(v)}")
    return (f32(_real(v[0], name)), f32(_real(v[1], name)), f32(_real(v[2], name)))


@dataclass(frozen=True, slots=True)
class PlannerView:
    """A read-only snapshot of the commander for recording: the planner's state, what it
    follows (``"none"``, ``"planned"`` — takeoff/land/go_to — or ``"trajectory"`` with its
    id), that trajectory's begin time, duration (stretched) and timescale (s, as float),
    whether it runs reversed, and whether the supervisor blocks the commander."""

    state: PlannerState
    plan: str
    trajectory_id: int | None
    t_begin: float
    duration: float
    timescale: float
    reversed: bool
    blocked: bool


class HighLevelCommander:
    """``crtp_commander_high_level.c`` (module docstring). ``params`` overrides
    ``hlCommander.vtoff``, ``hlCommander.vland`` and ``hlCommander.groupmask``."""

    __slots__ = ("_planner", "_pos", "_vel", "_yaw", "_memory", "_descriptions",
                 "_group_mask", "_vtoff", "_vland", "_blocked", "_trajectory_id")

    def __init__(self, params: Mapping[str, float] | None = None) -> None:
        """``crtpCommanderHighLevelInit``: planner IDLE, last setpoint zero, memory zeroed."""
        self._planner = Planner()
        self._pos = _VZERO
        self._vel = _VZERO
        self._yaw = ZERO
        self._memory = bytearray(TRAJECTORY_MEMORY_SIZE)
        self._descriptions: list[tuple[int, int] | None] = [None] * NUM_TRAJECTORY_DEFINITIONS
        self._blocked = False
        self._trajectory_id: int | None = None
        self._group_mask = 0
        self._vtoff = f32(DEFAULT_HL_PARAMS["hlCommander.vtoff"])
        self._vland = f32(DEFAULT_HL_PARAMS["hlCommander.vland"])
        for name, value in (params or {}).items():
            self.set_param(name, value)

    # -------------------------------------------------------------- parameters

    def set_param(self, name: str, value: float) -> None:
        """Set ``hlCommander.vtoff``/``vland`` (float32) or ``hlCommander.groupmask`` (u8)."""
        if name == "hlCommander.groupmask":
            self._group_mask = _u8(value, name)
        elif name == "hlCommander.vtoff":
            self._vtoff = f32(_real(value, name))
        elif name == "hlCommander.vland":
            self._vland = f32(_real(value, name))
        else:
            raise ValueError(f"{name}: not a high-level commander parameter "
                             f"(known: {', '.join(DEFAULT_HL_PARAMS)})")

    @property
    def params(self) -> dict[str, float]:
        return {"hlCommander.vtoff": float(self._vtoff), "hlCommander.vland": float(self._vland),
                "hlCommander.groupmask": self._group_mask}

    def in_group(self, group_mask: int) -> bool:
        """``isInGroup``: ``g == 0 || (g & groupmask) != 0``."""
        g = _u8(group_mask, "group_mask")
        return g == ALL_GROUPS or (g & self._group_mask) != 0

    # -------------------------------------------------------------- state

    @property
    def planner(self) -> Planner:
        """The planner itself (for tests and inspection; commands go through this class)."""
        return self._planner

    @property
    def view(self) -> PlannerView:
        """A :class:`PlannerView` of the current plan."""
        p = self._planner
        traj = p.trajectory
        if traj is None:
            plan, tid, t0, dur, ts = "none", None, 0.0, 0.0, 1.0
        else:
            planned = traj is p.planned_trajectory
            plan = "planned" if planned else "trajectory"
            tid = None if planned else self._trajectory_id
            t0, dur, ts = float(traj.t_begin), float(piecewise_duration(traj)), \
                float(traj.timescale)
        return PlannerView(PlannerState(p.state), plan, tid, t0, dur, ts, bool(p.reversed),
                           self._blocked)

    @property
    def last_setpoint(self) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                     float]:
        """The position (m), velocity (m/s) and yaw (rad) new plans start from."""
        return (tuple(map(float, self._pos)), tuple(map(float, self._vel)),  # type: ignore
                float(self._yaw))

    def is_stopped(self) -> bool:
        """``crtpCommanderHighLevelIsStopped``: the planner is IDLE."""
        return self._planner.is_stopped()

    def is_trajectory_finished(self, t: float) -> bool:
        """``crtpCommanderHighLevelIsTrajectoryFinished`` at time ``t``."""
        return self._planner.is_finished(f32(t))

    def tell_state(self, position: Sequence[float], velocity: Sequence[float],
                   yaw_deg: float) -> None:
        """``crtpCommanderHighLevelTellState``: the last setpoint := the state estimate
        (yaw from degrees by ``radians()``)."""
        self._pos = _vec(position, "position")
        self._vel = _vec(velocity, "velocity")
        self._yaw = radians(f32(_real(yaw_deg, "yaw_deg")))

    def disable(self) -> None:
        """``crtpCommanderHighLevelDisable``: planner → DISABLED."""
        self._planner.disable()

    def block(self, do_block: bool) -> None:
        """``crtpCommanderBlock``: blocking stops a running plan (→ IDLE) and makes every
        planning command answer EBUSY until unblocked."""
        if do_block and not self._blocked:
            if not self._planner.is_disabled() and not self._planner.is_stopped():
                self._planner.stop()
        self._blocked = bool(do_block)

    @property
    def is_blocked(self) -> bool:
        return self._blocked

    # -------------------------------------------------------------- the 100 Hz update

    def update(self, t: float, position: Sequence[float], velocity: Sequence[float],
               yaw_deg: float) -> Setpoint | None:
        """``crtpCommanderHighLevelGetSetpoint`` at time ``t`` with the state estimate
        (``state->position``, ``->velocity``, ``->attitude.yaw`` in degrees): the setpoint,
        the null setpoint when IDLE, or ``None`` when the commander has no opinion."""
        t = f32(t)
        p = self._planner
        ev = p.current_goal(t)
        if p.is_disabled() or p.is_stopped():
            self.tell_state(position, velocity, yaw_deg)
            if p.is_stopped():
                return null_setpoint()
            return None
        if not is_traj_eval_valid(ev):
            p.disable()
            return None
        om = ev.omega
        sp = Setpoint.of_float32(position=ev.pos, velocity=ev.vel, acceleration=ev.acc,
                                 jerk=ev.jerk, attitude=(ZERO, ZERO, degrees(ev.yaw)),
                                 attitude_rate=(degrees(om[0]), degrees(om[1]),
                                                degrees(om[2])),
                                 mode=_ABS_XYZ_YAW_MODES)
        self._pos = ev.pos
        self._vel = ev.vel
        self._yaw = ev.yaw
        return sp

    # -------------------------------------------------------------- commands

    def _hover_yaw(self, yaw: float | None) -> np.float32:
        """``useCurrentYaw`` (``yaw is None``): the last setpoint's yaw, else ``yaw`` (rad)."""
        return self._yaw if yaw is None else f32(_real(yaw, "yaw"))

    def takeoff(self, t: float, height: float, duration: float, yaw: float | None = None,
                group_mask: int = ALL_GROUPS) -> int:
        """``takeoff2``: straight up from the last setpoint to ``height`` (m, absolute) in
        ``duration`` (s), turning to ``yaw`` (rad; ``None`` keeps the current yaw)."""
        if self._blocked:
            return EBUSY
        if not self.in_group(group_mask):
            return 0
        return self._planner.takeoff(self._pos, self._yaw, f32(_real(height, "height")),
                                     self._hover_yaw(yaw), f32(_real(duration, "duration")),
                                     f32(t))

    def takeoff_with_velocity(self, t: float, height: float, velocity: float = 0.0,
                              relative: bool = False, yaw: float | None = None,
                              group_mask: int = ALL_GROUPS) -> int:
        """``takeoff_with_velocity``: like :meth:`takeoff`, the duration being
        ``fabsf(height − z) / velocity`` (``velocity <= 0``: ``hlCommander.vtoff``);
        ``relative`` adds the last setpoint's z to ``height``."""
        if self._blocked:
            return EBUSY
        if not self.in_group(group_mask):
            return 0
        hover_yaw = self._hover_yaw(yaw)
        h = f32(_real(height, "height"))
        if relative:
            h = h + self._pos[2]
        v = f32(_real(velocity, "velocity"))
        v = v if v > ZERO else self._vtoff
        duration = abs(h - self._pos[2]) / v
        return self._planner.takeoff(self._pos, self._yaw, h, hover_yaw, duration, f32(t))

    def land(self, t: float, height: float, duration: float, yaw: float | None = None,
             group_mask: int = ALL_GROUPS) -> int:
        """``land2``: straight down to ``height`` (m, absolute) in ``duration`` (s); the
        planner goes IDLE (motors off) at the end. Refused (1) only while already landing."""
        if self._blocked:
            return EBUSY
        if not self.in_group(group_mask):
            return 0
        return self._planner.land(self._pos, self._yaw, f32(_real(height, "height")),
                                  self._hover_yaw(yaw), f32(_real(duration, "duration")),
                                  f32(t))

    def land_with_velocity(self, t: float, height: float, velocity: float = 0.0,
                           relative: bool = False, yaw: float | None = None,
                           group_mask: int = ALL_GROUPS) -> int:
        """``land_with_velocity``: like :meth:`land`, the duration being
        ``fabsf(height − z) / velocity`` (``velocity <= 0``: ``hlCommander.vland``);
        ``relative`` means ``height`` below the last setpoint's z."""
        if self._blocked:
            return EBUSY
        if not self.in_group(group_mask):
            return 0
        hover_yaw = self._hover_yaw(yaw)
        h = f32(_real(height, "height"))
        if relative:
            h = self._pos[2] - h
        v = f32(_real(velocity, "velocity"))
        v = v if v > ZERO else self._vland
        duration = abs(h - self._pos[2]) / v
        return self._planner.land(self._pos, self._yaw, h, hover_yaw, duration, f32(t))

    def stop(self, group_mask: int = ALL_GROUPS) -> int:
        """``stop``: planner → IDLE (the next update gives the null setpoint). Not blocked."""
        if self.in_group(group_mask):
            self._planner.stop()
        return 0

    def go_to(self, t: float, x: float, y: float, z: float, yaw: float, duration: float,
              relative: bool = False, linear: bool = False,
              group_mask: int = ALL_GROUPS) -> int:
        """``go_to`` (``GO_TO_2``): to (x, y, z) m and ``yaw`` rad in ``duration`` s, then
        hover; always accepted (→ FLYING, so a go_to from the ground flies)."""
        if self._blocked:
            return EBUSY
        if not self.in_group(group_mask):
            return 0
        hover_pos = _vec((x, y, z), "position")
        hover_yaw = f32(_real(yaw, "yaw"))
        duration_f = f32(_real(duration, "duration"))
        t = f32(t)
        p = self._planner
        if p.is_disabled() or p.is_stopped():
            ev = TrajPoint(pos=self._pos, vel=self._vel, acc=_VZERO, omega=_VZERO,
                           yaw=self._yaw)
            return p.go_to_from(ev, bool(relative), bool(linear), hover_pos, hover_yaw,
                                duration_f, t)
        return p.go_to(bool(relative), bool(linear), hover_pos, hover_yaw, duration_f, t)

    # -------------------------------------------------------------- trajectories

    def write_trajectory_memory(self, offset: int, pieces: Sequence[Sequence[float]]) -> None:
        """``crtpCommanderHighLevelWriteTrajectory``: store ``pieces`` (33 floats each) as
        float32 bytes from byte ``offset``; the whole write must fit in the 4096 bytes."""
        off = self._offset(offset)
        n = len(pieces)
        if off + n * POLY4D_BYTES > TRAJECTORY_MEMORY_SIZE:
            raise ValueError(f"pieces: {n} pieces of {POLY4D_BYTES} bytes from offset {off} "
                             f"need {off + n * POLY4D_BYTES} bytes; the trajectory memory "
                             f"holds {TRAJECTORY_MEMORY_SIZE} ({MAX_PIECES} pieces)")
        packed = []
        for i, piece in enumerate(pieces):
            if len(piece) != POLY4D_FLOATS:
                raise ValueError(f"pieces: piece {i} has {len(piece)} floats, expected "
                                 f"{POLY4D_FLOATS} (x[8] y[8] z[8] yaw[8] duration)")
            packed.append(_PIECE_STRUCT.pack(*(float(f32(_real(v, "pieces"))) for v in piece)))
        for i, data in enumerate(packed):
            start = off + i * POLY4D_BYTES
            self._memory[start:start + POLY4D_BYTES] = data

    @staticmethod
    def _offset(offset: object) -> int:
        if isinstance(offset, bool) or not isinstance(offset, numbers.Integral) \
                or not 0 <= int(offset) <= TRAJECTORY_MEMORY_SIZE:
            raise ValueError(f"offset: must be an integer byte offset in "
                             f"[0, {TRAJECTORY_MEMORY_SIZE}], got {offset!r}")
        return int(offset)

    @staticmethod
    def _trajectory_index(trajectory_id: object) -> int:
        if isinstance(trajectory_id, bool) or not isinstance(trajectory_id, numbers.Integral) \
                or not 0 <= int(trajectory_id) < NUM_TRAJECTORY_DEFINITIONS:
            raise ValueError(f"trajectory_id: must be an integer in "
                             f"[0, {NUM_TRAJECTORY_DEFINITIONS - 1}] "
                             f"({NUM_TRAJECTORY_DEFINITIONS} trajectory ids), "
                             f"got {trajectory_id!r}")
        return int(trajectory_id)

    def define_trajectory(self, trajectory_id: int, offset: int, n_pieces: int,
                          trajectory_type: int = TRAJECTORY_TYPE_POLY4D) -> int:
        """``define_trajectory``: id ``trajectory_id`` is ``n_pieces`` poly4d pieces in
        memory from byte ``offset`` (not blocked; returns 0)."""
        tid = self._trajectory_index(trajectory_id)
        off = self._offset(offset)
        n = _u8(n_pieces, "n_pieces")
        if n == 0:
            raise ValueError("n_pieces: must be >= 1 (the firmware would read before the "
                             "memory at the end of an empty trajectory)")
        if off + n * POLY4D_BYTES > TRAJECTORY_MEMORY_SIZE:
            raise ValueError(f"n_pieces: {n} pieces of {POLY4D_BYTES} bytes from offset {off} "
                             f"end at byte {off + n * POLY4D_BYTES}, past the "
                             f"{TRAJECTORY_MEMORY_SIZE}-byte trajectory memory "
                             f"({MAX_PIECES} pieces)")
        if trajectory_type != TRAJECTORY_TYPE_POLY4D:
            raise ValueError(f"trajectory_type: only poly4d ({TRAJECTORY_TYPE_POLY4D}) is "
                             f"emulated, got {trajectory_type!r}")
        self._descriptions[tid] = (off, n)
        return 0

    def upload_trajectory(self, trajectory_id: int, pieces: Sequence[Sequence[float]],
                          offset: int = 0) -> int:
        """:meth:`write_trajectory_memory` then :meth:`define_trajectory` (what cflib's
        ``upload_trajectory`` + ``define_trajectory`` do)."""
        self._trajectory_index(trajectory_id)
        self.write_trajectory_memory(offset, pieces)
        return self.define_trajectory(trajectory_id, offset, len(pieces))

    def is_trajectory_defined(self, trajectory_id: int) -> bool:
        """``crtpCommanderHighLevelIsTrajectoryDefined``."""
        return self._descriptions[self._trajectory_index(trajectory_id)] is not None

    def _load(self, offset: int, n_pieces: int) -> list[Poly4d]:
        return [Poly4d.from_floats(_PIECE_STRUCT.unpack_from(self._memory,
                                                             offset + i * POLY4D_BYTES))
                for i in range(n_pieces)]

    def start_trajectory(self, t: float, trajectory_id: int, timescale: float = 1.0,
                         relative: bool = False, relative_yaw: bool = False,
                         reversed: bool = False, group_mask: int = ALL_GROUPS) -> int:
        """``start_trajectory`` (``START_TRAJECTORY_2``): fly trajectory ``trajectory_id`` from
        ``t``, ``timescale`` > 1 slower; ``relative`` starts it at the last setpoint position,
        ``relative_yaw`` (with ``relative``) turns it to start at the last setpoint yaw;
        ``reversed`` flies it backwards. Always accepted (→ FLYING); an undefined id does
        nothing (0), as in the firmware."""
        if self._blocked:
            return EBUSY
        tid = self._trajectory_index(trajectory_id)
        ts = _real(timescale, "timescale")
        if not (math.isfinite(ts) and ts > 0.0):
            raise ValueError(f"timescale: must be a finite number > 0, got {timescale!r}")
        if not self.in_group(group_mask):
            return 0
        desc = self._descriptions[tid]
        if desc is None:
            return 0
        off, n = desc
        traj = PiecewiseTraj(self._load(off, n), t_begin=f32(t), timescale=f32(ts))
        self._trajectory_id = tid
        return self._planner.start_trajectory(traj, bool(reversed), bool(relative),
                                              bool(relative_yaw), self._pos, self._yaw)
