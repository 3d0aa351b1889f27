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

The bridge: :func:`load_state` copies the reference objects' state into one flight's ``C``
(float64), ``CI`` (int64) and ``TP`` (the followed trajectory's pieces) after each command
the reference handled; :func:`store_state` writes the per-tick-mutable part back before the
next command is handed to the reference, so that its command methods see exactly the state
the kernel reached. These two are the only code outside the firmware modules that touch the
reference objects' private attributes.

Not kept: 2026.08's ``Commander._temp`` (``stabilizer.c``'s scratch ``tempSetpoint``), which
the per-tick path writes but nothing reads (the 2026.08 high-level commander ignores the
struct it is given).
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
    PIECE_FLOATS,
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
    degrees,
    piecewise_eval,
    piecewise_eval_reversed,
    piecewise_is_finished,
    radians,
    traj_eval_invalid,
)
from crazyflie_sil.firmware.commander import SupervisorState
from crazyflie_sil.firmware.planner import PlannerState
from crazyflie_sil.firmware.setpoint import Mode, Setpoint
from crazyflie_sil.firmware.stabilizer import Stabilizer, StateEstimate

__all__ = ["C_EV", "C_HL_POS", "C_HL_VEL", "C_HL_YAW", "C_LAST_ATT", "C_LAST_POS",
           "C_LAST_VEL", "C_SHIFT", "C_SHIFT_YAW", "C_STORED", "C_TIMESCALE", "C_T_BEGIN",
           "CI_BLOCKED", "CI_ENABLE_HL", "CI_HAS_STATE", "CI_HL_WROTE", "CI_IDLE_THRUST",
           "CI_LAST_STEP", "CI_LAST_UPDATE", "CI_N_PIECES", "CI_NEW", "CI_PLANNER",
           "CI_PRIORITY", "CI_REVERSED", "CI_SUP_CAN_FLY", "CI_SUP_LATEST_THRUST",
           "CI_SUP_STATE", "CI_TRAJ", "N_C", "N_CI", "TP_ROWS", "TRAJ_NONE", "TRAJ_PLANNED",
           "TRAJ_UPLOADED", "commander_tick", "load_state", "new_commander_state",
           "row_to_setpoint", "store_state"]

# ---------------------------------------------------------------- float state C[:]
C_STORED = 0                # the commander's stored setpoint (Commander._stored): an SP row
C_LAST_POS = C_STORED + N_SP  # 32: the last state estimate given to get_setpoint (float64):
C_LAST_VEL = C_LAST_POS + 3   # 35:   position m, velocity m/s,
C_LAST_ATT = C_LAST_VEL + 3   # 38:   attitude deg (roll, pitch, yaw); see CI_HAS_STATE
C_HL_POS = C_LAST_ATT + 3     # 41: the high-level commander's last setpoint: position,
C_HL_VEL = C_HL_POS + 3       # 44:   velocity (float32 values),
C_HL_YAW = C_HL_VEL + 3       # 47:   yaw (rad, float32)
C_T_BEGIN = C_HL_YAW + 1      # 48: the followed trajectory's t_begin (s, float32),
C_TIMESCALE = C_T_BEGIN + 1   # 49:   timescale (float32),
C_SHIFT = C_TIMESCALE + 1     # 50:   shift x, y, z (m, float32),
C_SHIFT_YAW = C_SHIFT + 3     # 53:   shift_yaw (rad, float32)
C_EV = C_SHIFT_YAW + 1        # 54: scratch: the tick's trajectory evaluation (an EV row)
N_C = (C_EV + N_EV + 7) // 8 * 8  # 72, whole cache lines

# ---------------------------------------------------------------- int state CI[:]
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
CI_N_PIECES = 13            # its n_pieces (rows of TP)
CI_LAST_STEP = 14           # the last step commander_tick ran (-1: none; Stabilizer._last_tick)
CI_HL_WROTE = 15            # 1: a tick since load_state stored a high-level setpoint
N_CI = 16

TRAJ_NONE, TRAJ_PLANNED, TRAJ_UPLOADED = 0, 1, 2
TP_ROWS = 32
"""Rows of ``TP``: the followed trajectory's pieces, ``PIECE_FLOATS`` each (x[8] y[8] z[8]
yaw[8] duration); an uploaded trajectory has at most 31 (the 4096-byte memory)."""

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


# ================================================================ setpoint rows

@njit(cache=True, nogil=True, error_model="numpy")
def _copy_sp(src: np.ndarray, s: int, dst: np.ndarray, d: int) -> None:
    for i in range(N_SP):
        dst[d + i] = src[s + i]


@njit(cache=True, nogil=True, error_model="numpy")
def _null_sp(dst: np.ndarray, d: int, timestamp: int) -> None:
    """``null_setpoint(timestamp)``: every value +0, every mode disabled."""
    for i in range(N_SP):
        dst[d + i] = 0.0
    dst[d + SP_TIMESTAMP] = timestamp


@njit(cache=True, nogil=True, error_model="numpy")
def _level_out(dst: np.ndarray, d: int) -> None:
    """``level_out`` of the row at ``d``, in place."""
    dst[d + _MX] = _M_DISABLE
    dst[d + _MY] = _M_DISABLE
    dst[d + _MROLL] = _M_ABS
    dst[d + _MPITCH] = _M_ABS
    dst[d + _MYAW] = _M_VELOCITY
    dst[d + SP_ATT] = _F0
    dst[d + SP_ATT + 1] = _F0
    dst[d + SP_RATE + 2] = _F0


@njit(cache=True, nogil=True, error_model="numpy")
def _plan_fields(C: np.ndarray, dst: np.ndarray, d: int) -> None:
    """The fields both variants take from the evaluation at ``C[C_EV:]``: position, velocity,
    acceleration, attitude yaw ``degrees(ev.yaw)``, the body rates ``degrees(ω)`` and the modes
    x, y, z, yaw absolute (roll, pitch, quat disabled)."""
    e = C_EV
    for i in range(3):
        dst[d + SP_POS + i] = C[e + EV_POS + i]
        dst[d + SP_VEL + i] = C[e + EV_VEL + i]
        dst[d + SP_ACC + i] = C[e + EV_ACC + i]
        dst[d + SP_RATE + i] = degrees(_f32(C[e + EV_OMEGA + i]))
    dst[d + SP_ATT + 2] = degrees(_f32(C[e + EV_YAW]))
    dst[d + _MX] = _M_ABS
    dst[d + _MY] = _M_ABS
    dst[d + _MZ] = _M_ABS
    dst[d + _MROLL] = _M_DISABLE
    dst[d + _MPITCH] = _M_DISABLE
    dst[d + _MYAW] = _M_ABS
    dst[d + _MQUAT] = _M_DISABLE


# ================================================================ the high-level commander

@njit(cache=True, nogil=True, error_model="numpy")
def _hl_block(CI: np.ndarray, do_block: bool) -> None:
    """``HighLevelCommander.block``: blocking stops a running plan (→ IDLE)."""
    if do_block and CI[CI_BLOCKED] == 0:
        if CI[CI_PLANNER] != _P_DISABLED and CI[CI_PLANNER] != _P_IDLE:
            CI[CI_PLANNER] = _P_IDLE
    CI[CI_BLOCKED] = 1 if do_block else 0


@njit(cache=True, nogil=True, error_model="numpy")
def _plan_is_finished(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, t: float) -> bool:
    """``Planner.is_finished``."""
    if CI[CI_TRAJ] == TRAJ_NONE:
        return True
    return piecewise_is_finished(TP, CI[CI_N_PIECES], C[C_T_BEGIN], C[C_TIMESCALE], t)


@njit(cache=True, nogil=True, error_model="numpy")
def _plan_eval(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, t: float) -> None:
    """``Planner.eval`` into ``C[C_EV:]``."""
    ev = C[C_EV:C_EV + N_EV]
    if CI[CI_TRAJ] == TRAJ_NONE:
        traj_eval_invalid(ev)
    elif CI[CI_REVERSED] != 0:
        piecewise_eval_reversed(TP, CI[CI_N_PIECES], C[C_T_BEGIN], C[C_TIMESCALE],
                                C[C_SHIFT], C[C_SHIFT + 1], C[C_SHIFT + 2], t, ev)
    else:
        piecewise_eval(TP, CI[CI_N_PIECES], C[C_T_BEGIN], C[C_TIMESCALE], C[C_SHIFT],
                       C[C_SHIFT + 1], C[C_SHIFT + 2], C[C_SHIFT_YAW], t, ev)


@njit(cache=True, nogil=True, error_model="numpy")
def _hl_update(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, now: int, px: float, py: float,
               pz: float, vx: float, vy: float, vz: float, yaw_deg: float) -> int:
    """``HighLevelCommander.update`` at ``hl_time(now)``: ``_HL_NULL`` (IDLE: the null
    setpoint), ``_HL_NONE`` (DISABLED, or an invalid evaluation: not written) or ``_HL_PLAN``
    (the evaluation is in ``C[C_EV:]``, remembered as the last setpoint)."""
    t = np.float64(_f32(np.float64(now * 1000) / 1e6))  # firmware_time(now · 1000)
    state = CI[CI_PLANNER]
    # current_goal(t): a finished landing → IDLE (its evaluation is not used then)
    if state == _P_LANDING and _plan_is_finished(C, CI, TP, t):
        state = _P_IDLE
        CI[CI_PLANNER] = _P_IDLE
    if state == _P_IDLE or state == _P_DISABLED:
        C[C_HL_POS] = _f32(px)        # tell_state
        C[C_HL_POS + 1] = _f32(py)
        C[C_HL_POS + 2] = _f32(pz)
        C[C_HL_VEL] = _f32(vx)
        C[C_HL_VEL + 1] = _f32(vy)
        C[C_HL_VEL + 2] = _f32(vz)
        C[C_HL_YAW] = radians(_f32(yaw_deg))
        return _HL_NULL if state == _P_IDLE else _HL_NONE
    if state != _P_FLYING and state != _P_LANDING:  # (no other state is reached)
        traj_eval_invalid(C[C_EV:C_EV + N_EV])
    else:
        _plan_eval(C, CI, TP, t)
    e = C_EV + EV_POS
    if np.isnan(C[e]) or np.isnan(C[e + 1]) or np.isnan(C[e + 2]):
        CI[CI_PLANNER] = _P_DISABLED
        return _HL_NONE
    for i in range(3):
        C[C_HL_POS + i] = C[e + i]
        C[C_HL_VEL + i] = C[C_EV + EV_VEL + i]
    C[C_HL_YAW] = C[C_EV + EV_YAW]
    return _HL_PLAN


# ================================================================ one stabilizer tick

@njit(cache=True, nogil=True, error_model="numpy")
def _remember_state(C: np.ndarray, CI: np.ndarray, px: float, py: float, pz: float,
                    vx: float, vy: float, vz: float, roll: float, pitch: float,
                    yaw: float) -> None:
    C[C_LAST_POS] = px
    C[C_LAST_POS + 1] = py
    C[C_LAST_POS + 2] = pz
    C[C_LAST_VEL] = vx
    C[C_LAST_VEL + 1] = vy
    C[C_LAST_VEL + 2] = vz
    C[C_LAST_ATT] = roll
    C[C_LAST_ATT + 1] = pitch
    C[C_LAST_ATT + 2] = yaw
    CI[CI_HAS_STATE] = 1


@njit(cache=True, nogil=True, error_model="numpy")
def _get_setpoint_2021(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, now: int, px: float,
                       py: float, pz: float, vx: float, vy: float, vz: float, yaw: float,
                       OUT: np.ndarray) -> None:
    """2021.06's ``Commander.get_setpoint`` with its watchdog (the state is remembered by the
    caller)."""
    ts = np.int64(C[C_STORED + SP_TIMESTAMP])
    CI[CI_LAST_UPDATE] = ts
    age = (now - ts) & _U32
    _copy_sp(C, C_STORED, OUT, 0)
    if age > _WDT_SHUTDOWN:
        enable = CI[CI_ENABLE_HL] != 0
        if enable:
            if _hl_update(C, CI, TP, now, px, py, pz, vx, vy, vz, yaw) == _HL_PLAN:
                # HighLevelAdapter: the plan's fields written into a copy of the stored one
                _plan_fields(C, OUT, 0)
        if not enable or CI[CI_PLANNER] == _P_IDLE:
            _null_sp(OUT, 0, 0)
    elif age > _WDT_STABILIZE:
        CI[CI_PRIORITY] = _PRIO_DISABLE
        _level_out(OUT, 0)


@njit(cache=True, nogil=True, error_model="numpy")
def _supervisor_update(C: np.ndarray, CI: np.ndarray, now: int, m1: int, m2: int, m3: int,
                       m4: int) -> None:
    """``SupervisorWatchdog.update`` on a 25 Hz step, with the stored setpoint."""
    idle = CI[CI_IDLE_THRUST]
    if m1 > idle or m2 > idle or m3 > idle or m4 > idle:
        CI[CI_SUP_LATEST_THRUST] = now
    latest = CI[CI_SUP_LATEST_THRUST]
    flying = latest != 0 and ((now - latest) & _U32) < _FLYING_HYSTERESIS
    age = (now - np.int64(C[C_STORED + SP_TIMESTAMP])) & _U32
    warning = age > _WDT_STABILIZE
    timeout = age > _WDT_SHUTDOWN
    s = CI[CI_SUP_STATE]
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
    CI[CI_SUP_STATE] = s
    CI[CI_SUP_CAN_FLY] = 1 if _motors_allowed(s) else 0


@njit(cache=True, nogil=True, error_model="numpy")
def _motors_allowed(s: int) -> bool:
    return s == _S_READY or s == _S_FLYING or s == _S_LEVEL_OUT or s == _S_LANDED


@njit(cache=True, nogil=True, error_model="numpy")
def commander_tick(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, step: int, px: float,
                   py: float, pz: float, vx: float, vy: float, vz: float, roll: float,
                   pitch: float, yaw: float, m1: int, m2: int, m3: int, m4: int,
                   OUT: np.ndarray) -> bool:
    """``Commander.tick(step, step, StateEstimate((px, py, pz), (vx, vy, vz), (roll, pitch,
    yaw)), (m1, m2, m3, m4))`` of the reference Stabilizer's commander: the setpoint the
    controller gets into ``OUT`` (an SP row) and whether the motors may run. ``step`` is the
    tick (also the tick count ``now_ms``), a valid uint32; the state estimate as the
    Stabilizer receives it (float64), the motor outputs set at the previous tick."""
    now = step & _U32
    CI[CI_LAST_STEP] = step
    if CI[CI_NEW] == 0:
        _get_setpoint_2021(C, CI, TP, now, px, py, pz, vx, vy, vz, yaw, OUT)
        _remember_state(C, CI, px, py, pz, vx, vy, vz, roll, pitch, yaw)
        return True
    can_fly = CI[CI_SUP_CAN_FLY] != 0
    _hl_block(CI, not can_fly)
    if can_fly and step % _HL_DIVIDER == 0:
        written = _hl_update(C, CI, TP, now, px, py, pz, vx, vy, vz, yaw)
        if written != _HL_NONE and _PRIO_HIGHLEVEL >= CI[CI_PRIORITY]:
            # commanderSetSetpoint(&tempSetpoint, HIGHLEVEL): stored := a copy stamped now
            _null_sp(C, C_STORED, now)
            if written == _HL_PLAN:  # Setpoint.of_float32: the unwritten fields are 0
                _plan_fields(C, C, C_STORED)
                for i in range(3):
                    C[C_STORED + SP_JERK + i] = C[C_EV + EV_JERK + i]
            CI[CI_PRIORITY] = _PRIO_HIGHLEVEL
            CI[CI_HL_WROTE] = 1
    # commanderGetSetpoint (no watchdog)
    CI[CI_LAST_UPDATE] = np.int64(C[C_STORED + SP_TIMESTAMP])
    _remember_state(C, CI, px, py, pz, vx, vy, vz, roll, pitch, yaw)
    if step % _SUP_DIVIDER == 0:
        _supervisor_update(C, CI, now, m1, m2, m3, m4)
    s = CI[CI_SUP_STATE]
    if s == _S_READY or s == _S_LANDED or s == _S_FLYING:
        _copy_sp(C, C_STORED, OUT, 0)
    elif s == _S_LEVEL_OUT:
        _copy_sp(C, C_STORED, OUT, 0)
        _level_out(OUT, 0)
    else:
        _null_sp(OUT, 0, 0)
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
    """Fresh ``(C, CI, TP)`` holding ``stabilizer``'s current per-tick state
    (:func:`load_state`)."""
    C = np.zeros(N_C)
    CI = np.zeros(N_CI, dtype=np.int64)
    TP = np.zeros((TP_ROWS, PIECE_FLOATS))
    load_state(stabilizer, C, CI, TP)
    return C, CI, TP


def load_state(stabilizer: Stabilizer, C: np.ndarray, CI: np.ndarray, TP: np.ndarray) -> None:
    """The reference ``stabilizer``'s commander, supervisor and high-level commander (its
    planner and the trajectory it follows) into ``C``, ``CI``, ``TP``: after every command the
    reference handled."""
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
    if traj is None:
        CI[CI_TRAJ] = TRAJ_NONE
        CI[CI_N_PIECES] = 0
        C[C_T_BEGIN] = 0.0
        C[C_TIMESCALE] = 1.0
        C[C_SHIFT:C_SHIFT + 3] = 0.0
        C[C_SHIFT_YAW] = 0.0
    else:
        CI[CI_TRAJ] = TRAJ_PLANNED if traj is planner.planned_trajectory else TRAJ_UPLOADED
        n = int(traj.n_pieces)
        if n > TP_ROWS:
            raise ValueError(f"n_pieces: {n} pieces do not fit the {TP_ROWS} rows of TP")
        CI[CI_N_PIECES] = n
        C[C_T_BEGIN] = traj.t_begin
        C[C_TIMESCALE] = traj.timescale
        C[C_SHIFT:C_SHIFT + 3] = traj.shift
        C[C_SHIFT_YAW] = traj.shift_yaw
        pieces = traj.pieces[:n]
        TP[:n, :PIECE_DURATION] = np.array([piece.p for piece in pieces],
                                           dtype=np.float32).reshape(n, PIECE_DURATION)
        TP[:n, PIECE_DURATION] = [piece.duration for piece in pieces]
    CI[CI_LAST_STEP] = -1 if stabilizer._last_tick is None else stabilizer._last_tick
    CI[CI_HL_WROTE] = 0


def store_state(C: np.ndarray, CI: np.ndarray, TP: np.ndarray, stabilizer: Stabilizer) -> None:
    """The state the kernel's ticks reached back into the reference ``stabilizer``: the
    commander's stored setpoint (a new object, also the Stabilizer's ``_stored_ref``; its
    ``source`` becomes ``"high_level"`` if a tick stored a high-level setpoint), priority,
    last update and last state estimate, the supervisor, the high-level commander's last
    setpoint and block flag, the planner's state and reversed flag, and the Stabilizer's last
    tick. Trajectories are not written (no tick changes them); ``TP`` is unused."""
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
