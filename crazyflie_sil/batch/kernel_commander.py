"""The compiled kernel's copy of the stabilizer's per-tick setpoint path, and the bridge that
moves that path's state between the reference objects and the kernel's arrays.

Why it exists: a sequence plan (takeoff/go_to/land, uploaded trajectories, streaming
setpoints) is flown by the kernel, but its commands are rare and intricate, so they stay in
the reference Python objects (:class:`~crazyflie_sil.firmware.stabilizer.Stabilizer`:
packet decoding, planning a piece, starting a trajectory); only the per-tick work runs here.
:func:`commander_tick` is ``Commander.tick`` of the reference Stabilizer (with its
``HighLevelAdapter``, the high-level commander's ``update``, the planner's ``current_goal``
and 2026.08's ``SupervisorWatchdog``) written out again for numba, every float32 operation in
the reference's order, so the setpoint it gives the controller has the reference's bits. The
kernel's conventions hold (:mod:`.kernel`: float32 values held in float64, float32
constants, no ``fastmath``).

The flights' state: ``CC`` (float64, ``CC[j, C_*]``), ``CCI`` (int64, ``CCI[j, CI_*]``) and
``TPS`` (float64, ``TPS[j, row, :]``: the followed trajectory, a piece a row of
``kernel_traj.TP_COLS``: its 33 floats as stored, ``duration·timescale`` and its prepared
coefficients, :mod:`.kernel_traj`), one row (``TPS``: one block of ``TP_ROWS`` rows) per
flight ``j``. ``CC[j, C_TRAJ:C_TRAJ + N_TRAJ]`` is the trajectory's header (t_begin,
timescale, shift, shift_yaw, and prepared: its duration and the rotation of ``shift_yaw``).
:func:`commander_tick` takes the whole arrays and ``j`` (and the output array and its row)
and is one function (its helpers and the trajectory evaluation inlined by numba) on borrowed
arrays (:func:`_borrow`): no array views, no calls passing arrays, no reference counting in
the per-tick path.

The bridge: :func:`load_state` copies the reference objects' state into flight ``j``'s rows
after each command the reference handled, and prepares the followed trajectory for the
per-tick evaluation (:func:`~.kernel_traj.prepare_piecewise`: everything that depends on the
trajectory alone, computed once); :func:`store_state` writes the per-tick-mutable part back
before the next command is handed to the reference, so that its command methods see exactly
the state the kernel reached. These two are the only code outside the firmware modules that
touch the reference objects' private attributes.

Not kept: 2026.08's ``Commander._temp`` (``stabilizer.c``'s scratch ``tempSetpoint``), which
the per-tick path writes but nothing reads (the 2026.08 high-level commander ignores the
struct it is given).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic

from crazyflie_sil.batch import kernel_cache  # noqa: F401  (clears a stale numba cache)
from crazyflie_sil.batch.kernel_layout import (
    EV_ACC,
    EV_JERK,
    EV_OMEGA,
    EV_POS,
    EV_VEL,
    EV_YAW,
    N_EV,
    N_SP,
    PIECE_DURATION,
    SP_ACC,
    SP_ATT,
    SP_JERK,
    SP_MODE,
    SP_POS,
    SP_QUAT,
    SP_RATE,
    SP_THRUST,
    SP_TIMESTAMP,
    SP_VBODY,
    SP_VEL,
)
from crazyflie_sil.batch.kernel_traj import (
    N_TRAJ,
    TP_COLS,
    TRAJ_ANGLE,
    TRAJ_DURATION,
    TRAJ_ROT,
    TRAJ_SHIFT,
    TRAJ_SHIFT_YAW,
    TRAJ_T_BEGIN,
    TRAJ_TIMESCALE,
    degrees,
    piecewise_eval,
    piecewise_eval_reversed,
    piecewise_is_finished,
    prepare_piecewise,
    radians,
    traj_eval_invalid,
)
from crazyflie_sil.firmware.commander import SupervisorState
from crazyflie_sil.firmware.planner import PlannerState
from crazyflie_sil.firmware.setpoint import Mode, Setpoint
from crazyflie_sil.firmware.stabilizer import Stabilizer, StateEstimate

__all__ = ["C_ANGLE", "C_DURATION", "C_EV", "C_HL_POS", "C_HL_VEL", "C_HL_YAW", "C_LAST_ATT",
           "C_LAST_POS", "C_LAST_VEL", "C_ROT", "C_SHIFT", "C_SHIFT_YAW", "C_STORED",
           "C_TIMESCALE", "C_TRAJ", "C_T_BEGIN", "CI_BLOCKED", "CI_ENABLE_HL", "CI_HAS_STATE",
           "CI_HL_WROTE", "CI_IDLE_THRUST", "CI_LAST_STEP", "CI_LAST_UPDATE", "CI_N_PIECES",
           "CI_NEW", "CI_PLANNER", "CI_PRIORITY", "CI_REVERSED", "CI_SUP_CAN_FLY",
           "CI_SUP_LATEST_THRUST", "CI_SUP_STATE", "CI_TRAJ", "N_C", "N_CI", "TP_COLS",
           "TP_ROWS", "TRAJ_NONE", "TRAJ_PLANNED", "TRAJ_UPLOADED", "commander_tick",
           "load_state", "new_commander_state", "row_to_setpoint", "store_state"]

# ---------------------------------------------------------------- float state CC[j, :]
C_STORED = 0                # the commander's stored setpoint (Commander._stored): an SP row
C_LAST_POS = C_STORED + N_SP  # 32: the last state estimate given to get_setpoint (float64):
C_LAST_VEL = C_LAST_POS + 3   # 35:   position m, velocity m/s,
C_LAST_ATT = C_LAST_VEL + 3   # 38:   attitude deg (roll, pitch, yaw); see CI_HAS_STATE
C_HL_POS = C_LAST_ATT + 3     # 41: the high-level commander's last setpoint: position,
C_HL_VEL = C_HL_POS + 3       # 44:   velocity (float32 values),
C_HL_YAW = C_HL_VEL + 3       # 47:   yaw (rad, float32)
C_TRAJ = C_HL_YAW + 1         # 48: the followed trajectory's header (kernel_traj.TRAJ_*):
C_T_BEGIN = C_TRAJ + TRAJ_T_BEGIN        # 48: t_begin (s, float32),
C_TIMESCALE = C_TRAJ + TRAJ_TIMESCALE    # 49: timescale (float32),
C_SHIFT = C_TRAJ + TRAJ_SHIFT            # 50: shift x, y, z (m, float32),
C_SHIFT_YAW = C_TRAJ + TRAJ_SHIFT_YAW    # 53: shift_yaw (rad, float32); prepared from those:
C_DURATION = C_TRAJ + TRAJ_DURATION      # 54:   piecewise_duration (s, float32),
C_ANGLE = C_TRAJ + TRAJ_ANGLE            # 55:   normalize_radians(shift_yaw) (rad, float32),
C_ROT = C_TRAJ + TRAJ_ROT                # 56:   mrotz of it, 9 entries row-major (float32)
C_EV = C_TRAJ + N_TRAJ        # 65: scratch: the tick's trajectory evaluation (an EV row)
N_C = (C_EV + N_EV + 7) // 8 * 8  # 88, whole cache lines

# ---------------------------------------------------------------- int state CCI[j, :]
CI_NEW = 0                  # 1: firmware 2026.08, 0: 2021.06
CI_ENABLE_HL = 1            # 2021.06's commander.enHighLevel (0/1)
CI_IDLE_THRUST = 2          # powerDist.idleThrust (the 2026.08 supervisor's flying check)
CI_PRIORITY = 3             # the commander's active priority (Commander._priority)
CI_LAST_UPDATE = 4          # timestamp of the setpoint last handed out (Commander._last_update)
CI_HAS_STATE = 5            # 1 once a state estimate was given (Commander._last_state not None)
CI_SUP_STATE = 6            # 2026.08 supervisor: SupervisorState,
CI_SUP_LATEST_THRUST = 7    #   tick of the last motor output above idle,
CI_SUP_CAN_FLY = 8          #   supervisorCanFly() as of its last update (0/1)
CI_BLOCKED = 9              # the high-level commander is blocked (0/1)
CI_PLANNER = 10             # the planner's PlannerState
CI_REVERSED = 11            # the planner flies its trajectory reversed (0/1)
CI_TRAJ = 12                # the followed trajectory: TRAJ_NONE, TRAJ_PLANNED, TRAJ_UPLOADED
CI_N_PIECES = 13            # its n_pieces (rows of TPS[j])
CI_LAST_STEP = 14           # the last step commander_tick ran (-1: none; Stabilizer._last_tick)
CI_HL_WROTE = 15            # 1: a tick since load_state stored a high-level setpoint
N_CI = 16

TRAJ_NONE, TRAJ_PLANNED, TRAJ_UPLOADED = 0, 1, 2
TP_ROWS = 32
"""Rows of ``TPS[j]``: the followed trajectory's pieces, ``TP_COLS`` floats each (x[8] y[8]
z[8] yaw[8] duration as stored, then what :func:`~.kernel_traj.prepare_piecewise` prepares);
an uploaded trajectory has at most 31 (the 4096-byte memory)."""

# ---------------------------------------------------------------- firmware constants
_U32 = 0xFFFFFFFF
_WDT_STABILIZE = 500        # COMMANDER_WDT_TIMEOUT_STABILIZE (ms)
_WDT_SHUTDOWN = 2000        # COMMANDER_WDT_TIMEOUT_SHUTDOWN (ms)
_FLYING_HYSTERESIS = 2000   # IS_FLYING_HYSTERESIS_THRESHOLD (ms)
_HL_DIVIDER = 10            # RATE_DO_EXECUTE(RATE_HL_COMMANDER, step)
_SUP_DIVIDER = 40           # RATE_DO_EXECUTE(RATE_SUPERVISOR, step)
_PRIO_DISABLE = 0
_PRIO_HIGHLEVEL = 1
# SupervisorState
_S_READY, _S_FLYING, _S_LANDED = 3, 4, 5
_S_LEVEL_OUT, _S_FREE_FALL, _S_LOCKED = 7, 8, 9
# PlannerState
_P_IDLE, _P_FLYING, _P_LANDING, _P_DISABLED = 0, 1, 3, 4
# Mode
_M_DISABLE, _M_ABS, _M_VELOCITY = 0, 1, 2
# the axes' offsets in an SP row
_MX, _MY, _MZ = SP_MODE, SP_MODE + 1, SP_MODE + 2
_MROLL, _MPITCH, _MYAW, _MQUAT = SP_MODE + 3, SP_MODE + 4, SP_MODE + 5, SP_MODE + 6
# what the high-level commander's update gave
_HL_NONE, _HL_NULL, _HL_PLAN = 0, 1, 2

_f32 = np.float32
_F0 = _f32(0.0)             # ZERO

_INLINE = {"cache": True, "nogil": True, "error_model": "numpy", "inline": "always"}
"""The per-tick helpers: inlined by numba into :func:`commander_tick` (one function, no calls
passing the arrays' structs)."""


@intrinsic
def _borrow(typingctx, arr):
    """The array ``arr`` as a borrowed one: the same data, shape and strides, no reference
    count (a null meminfo). Numba increments and decrements an array's count for every
    variable holding it (every inlined helper's parameter too), atomically, and its pruning
    of those pairs fails across branches; on a null meminfo they are no-ops, which LLVM
    removes. For use inside the call it is made in only (the caller holds ``arr``): a
    borrowed array must not escape it."""
    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, value=args[0])
        out = context.make_array(sig.return_type)(context, builder)
        for name in ("parent", "nitems", "itemsize", "data", "shape", "strides"):
            setattr(out, name, getattr(src, name))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        return out._getvalue()
    return arr(arr), codegen


# ================================================================ setpoint rows
# An SP row is addressed as (array, row, offset): D[k, d:d + N_SP] (CC[j, C_STORED:] or the
# output SPO[ln, 0:]), so that nothing makes a view.

@njit(**_INLINE)
def _copy_sp(S: np.ndarray, k: int, s: int, D: np.ndarray, m: int, d: int) -> None:
    """The SP row ``S[k, s:]`` into ``D[m, d:]``."""
    for i in range(N_SP):
        D[m, d + i] = S[k, s + i]


@njit(**_INLINE)
def _null_sp(D: np.ndarray, m: int, d: int, timestamp: int) -> None:
    """``null_setpoint(timestamp)`` into ``D[m, d:]``: every value +0, every mode disabled."""
    for i in range(N_SP):
        D[m, d + i] = 0.0
    D[m, d + SP_TIMESTAMP] = timestamp


@njit(**_INLINE)
def _level_out(D: np.ndarray, m: int, d: int) -> None:
    """``level_out`` of the row ``D[m, d:]``, in place."""
    D[m, d + _MX] = _M_DISABLE
    D[m, d + _MY] = _M_DISABLE
    D[m, d + _MROLL] = _M_ABS
    D[m, d + _MPITCH] = _M_ABS
    D[m, d + _MYAW] = _M_VELOCITY
    D[m, d + SP_ATT] = _F0
    D[m, d + SP_ATT + 1] = _F0
    D[m, d + SP_RATE + 2] = _F0


@njit(**_INLINE)
def _plan_fields(C: np.ndarray, j: int, D: np.ndarray, m: int, d: int) -> None:
    """The fields both variants take from the evaluation at ``C[j, C_EV:]`` into ``D[m, d:]``:
    position, velocity, acceleration, attitude yaw ``degrees(ev.yaw)``, the body rates
    ``degrees(ω)`` and the modes x, y, z, yaw absolute (roll, pitch, quat disabled)."""
    e = C_EV
    for i in range(3):
        D[m, d + SP_POS + i] = C[j, e + EV_POS + i]
        D[m, d + SP_VEL + i] = C[j, e + EV_VEL + i]
        D[m, d + SP_ACC + i] = C[j, e + EV_ACC + i]
        D[m, d + SP_RATE + i] = degrees(_f32(C[j, e + EV_OMEGA + i]))
    D[m, d + SP_ATT + 2] = degrees(_f32(C[j, e + EV_YAW]))
    D[m, d + _MX] = _M_ABS
    D[m, d + _MY] = _M_ABS
    D[m, d + _MZ] = _M_ABS
    D[m, d + _MROLL] = _M_DISABLE
    D[m, d + _MPITCH] = _M_DISABLE
    D[m, d + _MYAW] = _M_ABS
    D[m, d + _MQUAT] = _M_DISABLE


# ================================================================ the high-level commander

@njit(**_INLINE)
def _hl_block(CI: np.ndarray, j: int, do_block: bool) -> None:
    """``HighLevelCommander.block``: blocking stops a running plan (→ IDLE)."""
    if do_block and CI[j, CI_BLOCKED] == 0:
        if CI[j, CI_PLANNER] != _P_DISABLED and CI[j, CI_PLANNER] != _P_IDLE:
            CI[j, CI_PLANNER] = _P_IDLE
    CI[j, CI_BLOCKED] = 1 if do_block else 0


@njit(**_INLINE)
def _plan_is_finished(C: np.ndarray, CI: np.ndarray, j: int, t: float) -> bool:
    """``Planner.is_finished``."""
    if CI[j, CI_TRAJ] == TRAJ_NONE:
        return True
    return piecewise_is_finished(C, j, C_TRAJ, t)


@njit(**_INLINE)
def _plan_eval(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, j: int, t: float) -> None:
    """``Planner.eval`` into ``C[j, C_EV:]`` (the trajectory prepared by :func:`load_state`
    for the direction it is flown in)."""
    if CI[j, CI_TRAJ] == TRAJ_NONE:
        traj_eval_invalid(C, j, C_EV)
    elif CI[j, CI_REVERSED] != 0:
        piecewise_eval_reversed(TP, C, j, CI[j, CI_N_PIECES], C_TRAJ, C_EV, t)
    else:
        piecewise_eval(TP, C, j, CI[j, CI_N_PIECES], C_TRAJ, C_EV, t)


@njit(**_INLINE)
def _hl_update(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, j: int, now: int, px: float,
               py: float, pz: float, vx: float, vy: float, vz: float, yaw_deg: float) -> int:
    """``HighLevelCommander.update`` at ``hl_time(now)``: ``_HL_NULL`` (IDLE: the null
    setpoint), ``_HL_NONE`` (DISABLED, or an invalid evaluation: not written) or ``_HL_PLAN``
    (the evaluation is in ``C[j, C_EV:]``, remembered as the last setpoint)."""
    t = np.float64(_f32(np.float64(now * 1000) / 1e6))  # firmware_time(now · 1000)
    state = CI[j, CI_PLANNER]
    # current_goal(t): a finished landing → IDLE (its evaluation is not used then)
    if state == _P_LANDING and _plan_is_finished(C, CI, j, t):
        state = _P_IDLE
        CI[j, CI_PLANNER] = _P_IDLE
    if state == _P_IDLE or state == _P_DISABLED:
        C[j, C_HL_POS] = _f32(px)        # tell_state
        C[j, C_HL_POS + 1] = _f32(py)
        C[j, C_HL_POS + 2] = _f32(pz)
        C[j, C_HL_VEL] = _f32(vx)
        C[j, C_HL_VEL + 1] = _f32(vy)
        C[j, C_HL_VEL + 2] = _f32(vz)
        C[j, C_HL_YAW] = radians(_f32(yaw_deg))
        return _HL_NULL if state == _P_IDLE else _HL_NONE
    if state != _P_FLYING and state != _P_LANDING:  # (no other state is reached)
        traj_eval_invalid(C, j, C_EV)
    else:
        _plan_eval(C, CI, TP, j, t)
    e = C_EV + EV_POS
    if np.isnan(C[j, e]) or np.isnan(C[j, e + 1]) or np.isnan(C[j, e + 2]):
        CI[j, CI_PLANNER] = _P_DISABLED
        return _HL_NONE
    for i in range(3):
        C[j, C_HL_POS + i] = C[j, e + i]
        C[j, C_HL_VEL + i] = C[j, C_EV + EV_VEL + i]
    C[j, C_HL_YAW] = C[j, C_EV + EV_YAW]
    return _HL_PLAN


# ================================================================ one stabilizer tick

@njit(**_INLINE)
def _remember_state(C: np.ndarray, CI: np.ndarray, j: int, px: float, py: float, pz: float,
                    vx: float, vy: float, vz: float, roll: float, pitch: float,
                    yaw: float) -> None:
    C[j, C_LAST_POS] = px
    C[j, C_LAST_POS + 1] = py
    C[j, C_LAST_POS + 2] = pz
    C[j, C_LAST_VEL] = vx
    C[j, C_LAST_VEL + 1] = vy
    C[j, C_LAST_VEL + 2] = vz
    C[j, C_LAST_ATT] = roll
    C[j, C_LAST_ATT + 1] = pitch
    C[j, C_LAST_ATT + 2] = yaw
    CI[j, CI_HAS_STATE] = 1


@njit(**_INLINE)
def _get_setpoint_2021(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, j: int, now: int,
                       px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                       yaw: float, OUT: np.ndarray, ln: int) -> None:
    """2021.06's ``Commander.get_setpoint`` with its watchdog into ``OUT[ln]`` (the state is
    remembered by the caller)."""
    ts = np.int64(C[j, C_STORED + SP_TIMESTAMP])
    CI[j, CI_LAST_UPDATE] = ts
    age = (now - ts) & _U32
    _copy_sp(C, j, C_STORED, OUT, ln, 0)
    if age > _WDT_SHUTDOWN:
        enable = CI[j, CI_ENABLE_HL] != 0
        if enable:
            if _hl_update(C, CI, TP, j, now, px, py, pz, vx, vy, vz, yaw) == _HL_PLAN:
                # HighLevelAdapter: the plan's fields written into a copy of the stored one
                _plan_fields(C, j, OUT, ln, 0)
        if not enable or CI[j, CI_PLANNER] == _P_IDLE:
            _null_sp(OUT, ln, 0, 0)
    elif age > _WDT_STABILIZE:
        CI[j, CI_PRIORITY] = _PRIO_DISABLE
        _level_out(OUT, ln, 0)


@njit(**_INLINE)
def _supervisor_update(C: np.ndarray, CI: np.ndarray, j: int, now: int, m1: int, m2: int,
                       m3: int, m4: int) -> None:
    """``SupervisorWatchdog.update`` on a 25 Hz step, with the stored setpoint."""
    idle = CI[j, CI_IDLE_THRUST]
    if m1 > idle or m2 > idle or m3 > idle or m4 > idle:
        CI[j, CI_SUP_LATEST_THRUST] = now
    latest = CI[j, CI_SUP_LATEST_THRUST]
    flying = latest != 0 and ((now - latest) & _U32) < _FLYING_HYSTERESIS
    age = (now - np.int64(C[j, C_STORED + SP_TIMESTAMP])) & _U32
    warning = age > _WDT_STABILIZE
    timeout = age > _WDT_SHUTDOWN
    s = CI[j, CI_SUP_STATE]
    if s == _S_READY:
        if flying:
            s = _S_FLYING
    elif s == _S_FLYING:
        if timeout:
            s = _S_FREE_FALL
        elif warning:
            s = _S_LEVEL_OUT
        elif not flying:
            s = _S_LANDED
    elif s == _S_LANDED:
        if flying:
            s = _S_FLYING
    elif s == _S_LEVEL_OUT:
        if timeout:
            s = _S_FREE_FALL
        elif not warning:
            s = _S_FLYING
    elif s == _S_FREE_FALL:
        s = _S_LOCKED
    CI[j, CI_SUP_STATE] = s
    CI[j, CI_SUP_CAN_FLY] = 1 if _motors_allowed(s) else 0


@njit(**_INLINE)
def _motors_allowed(s: int) -> bool:
    return s == _S_READY or s == _S_FLYING or s == _S_LEVEL_OUT or s == _S_LANDED


@njit(cache=True, nogil=True, error_model="numpy")
def commander_tick(CC: np.ndarray, CCI: np.ndarray, TPS: np.ndarray, j: int, step: int,
                   px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                   roll: float, pitch: float, yaw: float, m1: int, m2: int, m3: int, m4: int,
                   SPO: np.ndarray, ln: int) -> bool:
    """``Commander.tick(step, step, StateEstimate((px, py, pz), (vx, vy, vz), (roll, pitch,
    yaw)), (m1, m2, m3, m4))`` of flight ``j``'s commander (its rows ``CC[j]``, ``CCI[j]``,
    ``TPS[j]``): the setpoint the controller gets into ``SPO[ln]`` (an SP row, every field
    written) and whether the motors may run. ``step`` is the tick (also the tick count
    ``now_ms``), a valid uint32; the state estimate as the Stabilizer receives it (float64),
    the motor outputs set at the previous tick.

    The arrays are indexed, never sliced, and used as borrowed ones (:func:`_borrow`): no
    reference counting in the per-tick path (``test_kernel_commander`` reads the code)."""
    C, CI, TP, SPO = _borrow(CC), _borrow(CCI), _borrow(TPS), _borrow(SPO)
    now = step & _U32
    CI[j, CI_LAST_STEP] = step
    if CI[j, CI_NEW] == 0:
        _get_setpoint_2021(C, CI, TP, j, now, px, py, pz, vx, vy, vz, yaw, SPO, ln)
        _remember_state(C, CI, j, px, py, pz, vx, vy, vz, roll, pitch, yaw)
        return True
    can_fly = CI[j, CI_SUP_CAN_FLY] != 0
    _hl_block(CI, j, not can_fly)
    if can_fly and step % _HL_DIVIDER == 0:
        written = _hl_update(C, CI, TP, j, now, px, py, pz, vx, vy, vz, yaw)
        if written != _HL_NONE and _PRIO_HIGHLEVEL >= CI[j, CI_PRIORITY]:
            # commanderSetSetpoint(&tempSetpoint, HIGHLEVEL): stored := a copy stamped now
            _null_sp(C, j, C_STORED, now)
            if written == _HL_PLAN:  # Setpoint.of_float32: the unwritten fields are 0
                _plan_fields(C, j, C, j, C_STORED)
                for i in range(3):
                    C[j, C_STORED + SP_JERK + i] = C[j, C_EV + EV_JERK + i]
            CI[j, CI_PRIORITY] = _PRIO_HIGHLEVEL
            CI[j, CI_HL_WROTE] = 1
    # commanderGetSetpoint (no watchdog)
    CI[j, CI_LAST_UPDATE] = np.int64(C[j, C_STORED + SP_TIMESTAMP])
    _remember_state(C, CI, j, px, py, pz, vx, vy, vz, roll, pitch, yaw)
    if step % _SUP_DIVIDER == 0:
        _supervisor_update(C, CI, j, now, m1, m2, m3, m4)
    s = CI[j, CI_SUP_STATE]
    if s == _S_READY or s == _S_LANDED or s == _S_FLYING:
        _copy_sp(C, j, C_STORED, SPO, ln, 0)
    elif s == _S_LEVEL_OUT:
        _copy_sp(C, j, C_STORED, SPO, ln, 0)
        _level_out(SPO, ln, 0)
    else:
        _null_sp(SPO, ln, 0, 0)
    return _motors_allowed(s)


# ================================================================ the bridge (Python)

def _sp_to_row(sp: Setpoint, row: np.ndarray, d: int) -> None:
    """A reference ``Setpoint`` into the SP row at ``row[d:]`` (``setpoint_fields`` order)."""
    row[d:d + N_SP] = [sp.timestamp, *sp.position, *sp.velocity, *sp.acceleration, *sp.jerk,
                       *sp.attitude, *sp.attitude_rate, *sp.attitude_quaternion, sp.thrust,
                       1 if sp.velocity_body else 0, *sp.mode]


_MODES = tuple(Mode(i) for i in range(3))


def row_to_setpoint(row: np.ndarray, d: int = 0) -> Setpoint:
    """The reference ``Setpoint`` of the SP row at ``row[d:]``: float32 scalars, ``Mode``s."""
    v = list(row[d:d + N_SP].astype(np.float32))   # numpy float32 scalars
    sp = Setpoint.__new__(Setpoint)
    sp.timestamp = int(row[d + SP_TIMESTAMP])
    sp.position = tuple(v[SP_POS:SP_POS + 3])
    sp.velocity = tuple(v[SP_VEL:SP_VEL + 3])
    sp.acceleration = tuple(v[SP_ACC:SP_ACC + 3])
    sp.jerk = tuple(v[SP_JERK:SP_JERK + 3])
    sp.attitude = tuple(v[SP_ATT:SP_ATT + 3])
    sp.attitude_rate = tuple(v[SP_RATE:SP_RATE + 3])
    sp.attitude_quaternion = tuple(v[SP_QUAT:SP_QUAT + 4])
    sp.thrust = v[SP_THRUST]
    sp.velocity_body = bool(row[d + SP_VBODY] != 0.0)
    sp.mode = tuple(_MODES[m] for m in row[d + SP_MODE:d + SP_MODE + 7].astype(np.int64)
                    .tolist())
    return sp


def new_commander_state(stabilizer: Stabilizer) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fresh ``(CC, CCI, TPS)`` of one flight (``j`` = 0: shapes ``(1, N_C)``, ``(1, N_CI)``,
    ``(1, TP_ROWS, TP_COLS)``) holding ``stabilizer``'s current per-tick state
    (:func:`load_state`)."""
    CC = np.zeros((1, N_C))
    CCI = np.zeros((1, N_CI), dtype=np.int64)
    TPS = np.zeros((1, TP_ROWS, TP_COLS))
    load_state(stabilizer, CC, CCI, TPS, 0)
    return CC, CCI, TPS


def load_state(stabilizer: Stabilizer, CC: np.ndarray, CCI: np.ndarray, TPS: np.ndarray,
               j: int) -> None:
    """The reference ``stabilizer``'s commander, supervisor and high-level commander (its
    planner and the trajectory it follows) into flight ``j``'s rows of ``CC``, ``CCI``,
    ``TPS``, the trajectory prepared for the direction it is flown in
    (:func:`~.kernel_traj.prepare_piecewise`): after every command the reference handled."""
    C, CI, TP = CC[j], CCI[j], TPS[j]
    cmd = stabilizer._commander
    hl = stabilizer._hl
    planner = hl._planner
    new = bool(cmd._new)
    CI[CI_NEW] = 1 if new else 0
    CI[CI_ENABLE_HL] = 1 if (cmd._enable_hl and cmd._hl is not None) else 0
    _sp_to_row(cmd._stored, C, C_STORED)
    CI[CI_PRIORITY] = cmd._priority
    CI[CI_LAST_UPDATE] = cmd._last_update
    state = cmd._last_state
    if state is None:
        CI[CI_HAS_STATE] = 0
        C[C_LAST_POS:C_LAST_ATT + 3] = 0.0
    else:
        CI[CI_HAS_STATE] = 1
        C[C_LAST_POS:C_LAST_POS + 3] = state.position
        C[C_LAST_VEL:C_LAST_VEL + 3] = state.velocity
        C[C_LAST_ATT:C_LAST_ATT + 3] = state.attitude_deg
    sup = cmd.supervisor
    if sup is None:
        CI[CI_IDLE_THRUST] = 0
        CI[CI_SUP_STATE] = _S_READY
        CI[CI_SUP_LATEST_THRUST] = 0
        CI[CI_SUP_CAN_FLY] = 1
    else:
        CI[CI_IDLE_THRUST] = sup._idle_thrust
        CI[CI_SUP_STATE] = int(sup._state)
        CI[CI_SUP_LATEST_THRUST] = sup._latest_thrust_tick
        CI[CI_SUP_CAN_FLY] = 1 if sup._can_fly else 0
    C[C_HL_POS:C_HL_YAW + 1] = [*hl._pos, *hl._vel, hl._yaw]
    CI[CI_BLOCKED] = 1 if hl._blocked else 0
    CI[CI_PLANNER] = int(planner.state)
    CI[CI_REVERSED] = 1 if planner.reversed else 0
    traj = planner.trajectory
    n = 0
    if traj is None:
        CI[CI_TRAJ] = TRAJ_NONE
        C[C_T_BEGIN] = 0.0
        C[C_TIMESCALE] = 1.0
        C[C_SHIFT:C_SHIFT + 3] = 0.0
        C[C_SHIFT_YAW] = 0.0
    else:
        CI[CI_TRAJ] = TRAJ_PLANNED if traj is planner.planned_trajectory else TRAJ_UPLOADED
        n = int(traj.n_pieces)
        if n > TP_ROWS:
            raise ValueError(f"n_pieces: {n} pieces do not fit the {TP_ROWS} rows of TP")
        C[C_T_BEGIN] = traj.t_begin
        C[C_TIMESCALE] = traj.timescale
        C[C_SHIFT:C_SHIFT + 3] = traj.shift
        C[C_SHIFT_YAW] = traj.shift_yaw
        pieces = traj.pieces[:n]
        TP[:n, :PIECE_DURATION] = np.array([piece.p for piece in pieces],
                                           dtype=np.float32).reshape(n, PIECE_DURATION)
        TP[:n, PIECE_DURATION] = [piece.duration for piece in pieces]
    CI[CI_N_PIECES] = n
    prepare_piecewise(TPS, CC, j, n, bool(CI[CI_REVERSED]), C_TRAJ)
    CI[CI_LAST_STEP] = -1 if stabilizer._last_tick is None else stabilizer._last_tick
    CI[CI_HL_WROTE] = 0


def store_state(CC: np.ndarray, CCI: np.ndarray, TPS: np.ndarray, j: int,
                stabilizer: Stabilizer) -> None:
    """The state flight ``j``'s ticks reached back into the reference ``stabilizer``: the
    commander's stored setpoint (a new object, also the Stabilizer's ``_stored_ref``; its
    ``source`` becomes ``"high_level"`` if a tick stored a high-level setpoint), priority,
    last update and last state estimate, the supervisor, the high-level commander's last
    setpoint and block flag, the planner's state and reversed flag, and the Stabilizer's last
    tick. Trajectories are not written (no tick changes them); ``TPS`` is unused."""
    C, CI = CC[j], CCI[j]
    cmd = stabilizer._commander
    hl = stabilizer._hl
    stored = row_to_setpoint(C, C_STORED)
    cmd._stored = stored
    stabilizer._stored_ref = stored
    if CI[CI_HL_WROTE]:
        stabilizer._source = "high_level"
    cmd._priority = int(CI[CI_PRIORITY])
    cmd._last_update = int(CI[CI_LAST_UPDATE])
    if CI[CI_HAS_STATE]:
        cmd._last_state = StateEstimate(tuple(C[C_LAST_POS:C_LAST_POS + 3].tolist()),
                                        tuple(C[C_LAST_VEL:C_LAST_VEL + 3].tolist()),
                                        tuple(C[C_LAST_ATT:C_LAST_ATT + 3].tolist()))
    else:
        cmd._last_state = None
    sup = cmd.supervisor
    if sup is not None:
        sup._state = SupervisorState(int(CI[CI_SUP_STATE]))
        sup._latest_thrust_tick = int(CI[CI_SUP_LATEST_THRUST])
        sup._can_fly = bool(CI[CI_SUP_CAN_FLY])
    v = list(C[C_HL_POS:C_HL_YAW + 1].astype(np.float32))
    hl._pos = tuple(v[0:3])
    hl._vel = tuple(v[3:6])
    hl._yaw = v[6]
    hl._blocked = bool(CI[CI_BLOCKED])
    hl._planner.state = PlannerState(int(CI[CI_PLANNER]))
    hl._planner.reversed = bool(CI[CI_REVERSED])
    last = int(CI[CI_LAST_STEP])
    if last >= 0:
        stabilizer._last_tick = last
        stabilizer._last_now = max(stabilizer._last_now, last)
