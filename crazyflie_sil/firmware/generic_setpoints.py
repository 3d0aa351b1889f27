"""The streaming setpoint packets: ``crtp_commander_generic.c`` (port 7, the generic setpoints
and the meta commands) and ``crtp_commander_rpyt.c`` (port 3, the legacy roll/pitch/yaw-rate/
thrust packet), decoded into :class:`~.setpoint.Setpoint` exactly as the firmware decodes them,
and encoded exactly as cflib 0.1.34 (``cflib/crazyflie/commander.py``) sends them.

Why both halves: a user's script speaks cflib's units, the controller reads the firmware's
``setpoint_t``, and the two disagree in places only the pair explains — cflib negates the
legacy pitch; the firmware negates the legacy yaw rate; cflib negates the yaw rate of the
*legacy* generic packets so that the firmware's own negation cancels it; the full-state packet
carries cflib's deg/s × 1000 in a field the firmware reads as mrad/s. ``cflib_*_setpoint``
functions run a call's arguments through both (bytes on the wire in between), so a test or a
simulated radio gets the setpoint a real Crazyflie would act on.

Packet types (``enum packet_type``; payload after the type byte, little-endian):

======  =====================  =================================  ==================================
type    name                   payload                            setpoint (modes absolute/velocity)
======  =====================  =================================  ==================================
0       stop                   —                                  null setpoint (motors off)
1       velocity world legacy  vx vy vz yawrate (4 f32)           x y z vel, yaw vel (−)
2       z distance legacy      roll pitch yawrate z (4 f32)       z abs, roll pitch abs, yaw vel (−)
3       CPPM emulation         hdr u8, 4+n u16 channels           roll pitch abs (or rate), yaw vel
4       altitude hold          roll pitch yawrate vz (4 f32)      z vel, roll pitch abs, yaw vel (−)
5       hover legacy           vx vy yawrate z (4 f32)            x y vel (body), z abs, yaw vel (−)
6       full state             9 i16 mm, u32 quat, 3 i16 mrad/s   x y z abs, quat abs
7       position               x y z yaw (4 f32)                  x y z abs, yaw abs (deg)
8       velocity world         as 1                               as 1, +yawrate (2026.08)
9       z distance             as 2                               as 2, +yawrate (2026.08)
10      hover                  as 5                               as 5, +yawrate (2026.08)
11      manual                 roll pitch yawrate f32, u16, u8    roll pitch abs or rate, yaw vel
======  =====================  =================================  ==================================

Versions: 2021.06 has types 0–7, with the yaw rate of 1, 2, 4, 5 negated on arrival (commit
f6c0e73, 2018). 2026.08 keeps them (still negated: the old cflib keeps working) and adds 8, 9,
10 without the negation (firmware PR #1456, cflib PR #516, 2025) and 11 (firmware PR #1470).
A type the firmware does not know leaves the zeroed setpoint, i.e. it acts as *stop* (type 8 on
2021.06 does). cflib 0.1.34 picks 1/2/5 with −yawrate when the Crazyflie's CRTP protocol version
is ≤ 8 (2021.06: 4, guessed — any value ≤ 8 sends the same) and 8/9/10 with +yawrate
otherwise (2026.08: 12): both arrive as
``attitude_rate.yaw = +yawrate`` (deg/s, counter-clockwise positive).

Legacy RPYT (``crtpCommanderRpytDecodeSetpoint``, same in both versions): cflib sends roll,
−pitch, yawrate and the u16 thrust; thrust is locked (0) until a packet with thrust exactly 0
arrives, and locked again by any packet arriving while the commander's active priority is
DISABLE; thrust below 1000 gives 0, above 60000 is clamped to 60000 (2026.08 predates firmware
PR #1708, which changed these to 7000 and no clamp); the ``flightmode`` parameters select rate
or angle per axis (defaults: roll and pitch angle, yaw rate — the yaw rate negated, "legacy
rate input is inverted"), altitude hold, position hold, position set and plus/X mode. The RPYT
decoder does not clear the setpoint first: it shares ``crtp_commander.c``'s static setpoint with
the generic decoder (which does clear it), so fields it does not write keep the previous
packet's values — :class:`CrtpSetpointDecoder` keeps that struct.

Arithmetic is the firmware's float32 (:mod:`.cfloat`) in the C's order; cflib's side is
Python's double precision rounded to float32 by ``struct.pack('<f')`` as cflib does.
Malformed packets, which the firmware ``ASSERT``\\ s on (a reboot), raise ``ValueError``.

Guessed (the 2026.08 source of ``crtp_commander_generic.c`` was not available; PR threads and
cflib 0.1.34 were): the decoders of types 8–11 — 8/9/10 as 1/2/5 without the yaw negation;
11 (``manualDecoder``) as x, y, z disabled, roll/pitch absolute (or rates if the flag byte is
non-zero) from the packet as is (cflib already negated the pitch), yaw rate as is, thrust as
the u16 with no lock and no clamp; and that type 4 kept its negation in 2026.08.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence

import numpy as np

from .cfloat import M_PI_F, ZERO, cosf, f32, sinf
from .params import check_variant
from .setpoint import AXES, Mode, Setpoint

__all__ = [
    "CPPM_DEFAULTS", "CrtpSetpointDecoder", "FIRMWARE_PROTOCOL_VERSION", "FLIGHTMODE_DEFAULTS",
    "META_NOTIFY_SETPOINT_STOP", "TYPE_ALT_HOLD", "TYPE_CPPM_EMU", "TYPE_FULL_STATE",
    "TYPE_HOVER", "TYPE_HOVER_LEGACY", "TYPE_MANUAL", "TYPE_POSITION", "TYPE_STOP",
    "TYPE_VELOCITY_WORLD", "TYPE_VELOCITY_WORLD_LEGACY", "TYPE_ZDISTANCE",
    "TYPE_ZDISTANCE_LEGACY", "cflib_full_state_setpoint", "cflib_hover_setpoint",
    "cflib_manual_setpoint", "cflib_position_setpoint", "cflib_stop_setpoint",
    "cflib_velocity_world_setpoint", "cflib_zdistance_setpoint", "compress_quaternion",
    "decode_generic_setpoint", "decode_notify_setpoint_stop", "encode_full_state",
    "encode_hover", "encode_manual", "encode_notify_setpoint_stop", "encode_position",
    "encode_rpyt", "encode_stop", "encode_velocity_world", "encode_zdistance", "quatdecompress",
]

# ---- packet types (crtp_commander_generic.c ``enum packet_type``, cflib's TYPE_*) -------------
TYPE_STOP = 0
TYPE_VELOCITY_WORLD_LEGACY = 1
TYPE_ZDISTANCE_LEGACY = 2
TYPE_CPPM_EMU = 3
TYPE_ALT_HOLD = 4
TYPE_HOVER_LEGACY = 5
TYPE_FULL_STATE = 6
TYPE_POSITION = 7
TYPE_VELOCITY_WORLD = 8
TYPE_ZDISTANCE = 9
TYPE_HOVER = 10
TYPE_MANUAL = 11
META_NOTIFY_SETPOINT_STOP = 0
"""``metaNotifySetpointsStop``, the only meta command (port 7, channel 1)."""

_N_TYPES = {"2021.06": 8, "2026.08": 12}
"""``sizeof(packetDecoders) / sizeof(packetDecoders[0])``: types at or above are ignored."""

FIRMWARE_PROTOCOL_VERSION = {"2021.06": 4, "2026.08": 12}
"""The CRTP protocol version each firmware reports; cflib 0.1.34 sends the legacy generic
types (1, 2, 5, with −yawrate) to versions ≤ :data:`CFLIB_LEGACY_MAX_PROTOCOL`."""
CFLIB_LEGACY_MAX_PROTOCOL = 8

CPPM_DEFAULTS: dict[str, float] = {"cppm.rateRoll": 720.0, "cppm.ratePitch": 720.0,
                                   "cppm.rateYaw": 400.0, "cppm.angRoll": 50.0,
                                   "cppm.angPitch": 50.0}
"""The CPPM-emulation scalings (deg/s at full stick in rate mode, deg in level mode)."""

RATE, ANGLE = 0, 1  # RPYType
CAREFREE, PLUSMODE, XMODE = 0, 1, 2  # YawModeType
FLIGHTMODE_DEFAULTS: dict[str, int] = {
    "flightmode.althold": 0, "flightmode.poshold": 0, "flightmode.posSet": 0,
    "flightmode.yawMode": XMODE,  # DEFAULT_YAW_MODE
    "flightmode.stabModeRoll": ANGLE, "flightmode.stabModePitch": ANGLE,
    "flightmode.stabModeYaw": RATE,
}
"""The RPYT decoder's parameters (uint8) and their defaults."""

MIN_THRUST = 1000
MAX_THRUST = 60000
"""The RPYT thrust limits (2021.06 and 2026.08; PR #1708 changed them after 2026.08)."""

# ---- float32 constants ------------------------------------------------------------------------
_F1000 = f32(1000.0)
_F30 = f32(30.0)
_F32767 = f32(32767.0)
_F65535 = f32(65535.0)  # (float)UINT16_MAX
_F180 = f32(180.0)
_ONE = f32(1.0)
_NEG_ONE = f32(-1.0)  # the int -1 of ``-1 * getChannelUnitMultiplier(...)``, as float
_SQRT1_2 = f32(0.70710678118654752440)  # (float)M_SQRT1_2 (== (float)(1.0 / sqrt(2)))
_MASK9_F = f32(511.0)  # the unsigned mask (1 << 9) - 1 met by a float division
_MILLIRAD2DEG = _F180 / (M_PI_F * _F1000)  # 180.0f / ((float)M_PI * 1000.0f)
_PLUS_MODE_RAD = f32(45 * math.pi / 180)  # rotateYaw(setpoint, 45 * M_PI / 180): double → float
_NAN = f32(math.nan)

_ROLL, _PITCH, _YAW = 0, 1, 2
_X, _Y, _Z = 0, 1, 2
_U16 = 0xFFFF
_U32 = 0xFFFFFFFF


def _sqrtf(x: np.float32) -> np.float32:
    """``sqrtf``: correctly rounded, so the double root rounded once; NaN below 0 as in C."""
    if x < ZERO:
        return _NAN
    return f32(math.sqrt(x))


class _Fields:
    """A writable ``setpoint_t``: the decoders assign its fields one by one, as the C does.
    A new one is the memset-to-zero struct."""

    __slots__ = ("attitude", "attitude_rate", "attitude_quaternion", "thrust", "position",
                 "velocity", "acceleration", "jerk", "velocity_body", "mode")

    def __init__(self) -> None:
        self.attitude = [ZERO, ZERO, ZERO]
        self.attitude_rate = [ZERO, ZERO, ZERO]
        self.attitude_quaternion = [ZERO, ZERO, ZERO, ZERO]  # x, y, z, w (q0..q3)
        self.thrust = ZERO
        self.position = [ZERO, ZERO, ZERO]
        self.velocity = [ZERO, ZERO, ZERO]
        self.acceleration = [ZERO, ZERO, ZERO]
        self.jerk = [ZERO, ZERO, ZERO]
        self.velocity_body = False
        self.mode: dict[str, Mode] = dict.fromkeys(AXES, Mode.DISABLE)

    def setpoint(self) -> Setpoint:
        """The struct as a :class:`Setpoint` (timestamp 0: the commander stamps it)."""
        return Setpoint(attitude=self.attitude, attitude_rate=self.attitude_rate,
                        attitude_quaternion=self.attitude_quaternion, thrust=self.thrust,
                        position=self.position, velocity=self.velocity,
                        acceleration=self.acceleration, jerk=self.jerk,
                        velocity_body=self.velocity_body, mode=self.mode)


# ---- helpers: bytes ---------------------------------------------------------------------------
def _as_bytes(name: str, data: bytes | bytearray | memoryview) -> bytes:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ValueError(f"{name}: must be bytes, got {type(data).__name__}")
    return bytes(data)


def _check_size(name: str, data: bytes, size: int) -> None:
    """The decoders' ``ASSERT(datalen == sizeof(struct ...))``."""
    if len(data) != size:
        raise ValueError(f"{name}: payload must be {size} bytes after the type byte, "
                         f"got {len(data)}")


def _floats(data: bytes, n: int, offset: int = 0) -> tuple[np.float32, ...]:
    """``n`` little-endian float32 read from the packet (exact: struct gives the double of the
    float32)."""
    return tuple(f32(v) for v in struct.unpack_from(f"<{n}f", data, offset))


def _pack_f32(name: str, value: float) -> bytes:
    """cflib's ``struct.pack('<f', value)``: the double rounded to float32; a value beyond
    float32's range is refused there (OverflowError), here with a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    try:
        return struct.pack("<f", float(value))
    except OverflowError:
        raise ValueError(f"{name}: {value!r} is out of float32 range") from None


def _check_uint(name: str, value: object, bits: int) -> int:
    top = (1 << bits) - 1
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not 0 <= int(value) <= top:
        raise ValueError(f"{name}: must be an integer in 0…{top}, got {value!r}")
    return int(value)


# ---- decoders (one per firmware decoder; ``sp`` is the setpoint_t they write into) -----------
def _decode_velocity_world(sp: _Fields, data: bytes, negate_yaw: bool) -> None:
    """``velocityDecoder``: velocity in the world frame, yaw rate."""
    _check_size("velocity world", data, 16)
    vx, vy, vz, yawrate = _floats(data, 4)
    sp.mode["x"] = Mode.VELOCITY
    sp.mode["y"] = Mode.VELOCITY
    sp.mode["z"] = Mode.VELOCITY
    sp.velocity[_X] = vx
    sp.velocity[_Y] = vy
    sp.velocity[_Z] = vz
    sp.mode["yaw"] = Mode.VELOCITY
    sp.attitude_rate[_YAW] = -yawrate if negate_yaw else yawrate


def _decode_zdistance(sp: _Fields, data: bytes, negate_yaw: bool) -> None:
    """``zDistanceDecoder``: absolute height, roll and pitch angles (deg), yaw rate."""
    _check_size("z distance", data, 16)
    roll, pitch, yawrate, z = _floats(data, 4)
    sp.mode["z"] = Mode.ABS
    sp.position[_Z] = z
    sp.mode["yaw"] = Mode.VELOCITY
    sp.attitude_rate[_YAW] = -yawrate if negate_yaw else yawrate
    sp.mode["roll"] = Mode.ABS
    sp.mode["pitch"] = Mode.ABS
    sp.attitude[_ROLL] = roll
    sp.attitude[_PITCH] = pitch


def _channel_unit_multiplier(value: int, midpoint: int, channel_range: int) -> np.float32:
    """``getChannelUnitMultiplier``: ((float)value − (float)mid) / (float)range."""
    return (f32(value) - f32(midpoint)) / f32(channel_range)


def _decode_cppm(sp: _Fields, data: bytes, cppm: Mapping[str, np.float32]) -> None:
    """``cppmEmuDecoder``: RC channels 1000…2000 (midpoint 1500); aux channel 0 below 1500
    selects rate mode for roll and pitch, otherwise (or without aux channels) level mode."""
    if len(data) < 9:
        raise ValueError(f"CPPM: payload must be at least 9 bytes after the type byte, "
                         f"got {len(data)}")
    num_aux = data[0] & 0x0F  # hdr.numAuxChannels: the low 4 bits of the header byte
    _check_size("CPPM", data, 9 + 2 * num_aux)
    ch_roll, ch_pitch, ch_yaw, ch_thrust = struct.unpack_from("<4H", data, 1)
    aux0 = struct.unpack_from("<H", data, 9)[0] if num_aux >= 1 else 0
    self_level = not (num_aux >= 1 and aux0 < 1500)
    sp.mode["x"] = Mode.DISABLE
    sp.mode["y"] = Mode.DISABLE
    sp.mode["z"] = Mode.DISABLE
    sp.mode["yaw"] = Mode.VELOCITY
    sp.mode["roll"] = Mode.ABS if self_level else Mode.VELOCITY
    sp.mode["pitch"] = Mode.ABS if self_level else Mode.VELOCITY
    if self_level:
        sp.attitude[_ROLL] = (_NEG_ONE * _channel_unit_multiplier(ch_roll, 1500, 500)
                              * cppm["cppm.angRoll"])
        sp.attitude[_PITCH] = (_NEG_ONE * _channel_unit_multiplier(ch_pitch, 1500, 500)
                               * cppm["cppm.angPitch"])
    else:
        sp.attitude_rate[_ROLL] = (_NEG_ONE * _channel_unit_multiplier(ch_roll, 1500, 500)
                                   * cppm["cppm.rateRoll"])
        sp.attitude_rate[_PITCH] = (_NEG_ONE * _channel_unit_multiplier(ch_pitch, 1500, 500)
                                    * cppm["cppm.ratePitch"])
    sp.attitude_rate[_YAW] = (_NEG_ONE * _channel_unit_multiplier(ch_yaw, 1500, 500)
                              * cppm["cppm.rateYaw"])
    sp.thrust = _channel_unit_multiplier(ch_thrust, 1000, 1000) * _F65535
    if sp.thrust < ZERO:
        sp.thrust = ZERO


def _decode_alt_hold(sp: _Fields, data: bytes) -> None:
    """``altHoldDecoder``: vertical velocity, roll and pitch angles, yaw rate (negated)."""
    _check_size("altitude hold", data, 16)
    roll, pitch, yawrate, vz = _floats(data, 4)
    sp.mode["z"] = Mode.VELOCITY
    sp.velocity[_Z] = vz
    sp.mode["yaw"] = Mode.VELOCITY
    sp.attitude_rate[_YAW] = -yawrate
    sp.mode["roll"] = Mode.ABS
    sp.mode["pitch"] = Mode.ABS
    sp.attitude[_ROLL] = roll
    sp.attitude[_PITCH] = pitch


def _decode_hover(sp: _Fields, data: bytes, negate_yaw: bool) -> None:
    """``hoverDecoder``: absolute height, x/y velocity in the body (yaw) frame, yaw rate."""
    _check_size("hover", data, 16)
    vx, vy, yawrate, z = _floats(data, 4)
    sp.mode["z"] = Mode.ABS
    sp.position[_Z] = z
    sp.mode["yaw"] = Mode.VELOCITY
    sp.attitude_rate[_YAW] = -yawrate if negate_yaw else yawrate
    sp.mode["x"] = Mode.VELOCITY
    sp.mode["y"] = Mode.VELOCITY
    sp.velocity[_X] = vx
    sp.velocity[_Y] = vy
    sp.velocity_body = True


def quatdecompress(comp: int) -> tuple[np.float32, np.float32, np.float32, np.float32]:
    """``quatdecompress`` (``quatcompress.h``): the 32-bit compressed quaternion → (x, y, z, w).

    Bits 31–30 hold the index of the largest component (whose sign was made positive), then
    three 10-bit fields (sign bit, 9-bit magnitude in units of 1/√2 / 511), the last index
    lowest; the largest is √(1 − Σ others²)."""
    comp = _check_uint("quat", comp, 32)
    q = [ZERO, ZERO, ZERO, ZERO]
    i_largest = comp >> 30
    sum_squares = ZERO
    for i in range(3, -1, -1):
        if i != i_largest:
            mag = comp & 511
            negbit = (comp >> 9) & 0x1
            comp = comp >> 10
            q[i] = _SQRT1_2 * f32(mag) / _MASK9_F
            if negbit == 1:
                q[i] = -q[i]
            sum_squares = sum_squares + q[i] * q[i]
    q[i_largest] = _sqrtf(_ONE - sum_squares)
    return q[0], q[1], q[2], q[3]


def _decode_full_state(sp: _Fields, data: bytes) -> None:
    """``fullStateDecoder``: position (mm), velocity (mm/s), acceleration (mm/s²) as int16,
    the compressed quaternion, body rates as int16 mrad/s; x, y, z and quat absolute, roll,
    pitch, yaw disabled (the controller takes the attitude from the quaternion)."""
    _check_size("full state", data, 28)
    x, y, z, vx, vy, vz, ax, ay, az, quat, rr, pr, yr = struct.unpack("<9hi3h", data)
    for axis, i, p, v, a in (("x", _X, x, vx, ax), ("y", _Y, y, vy, ay), ("z", _Z, z, vz, az)):
        sp.mode[axis] = Mode.ABS  # the UNPACK(x) macro, once per axis
        sp.position[i] = f32(p) / _F1000
        sp.velocity[i] = f32(v) / _F1000
        sp.acceleration[i] = f32(a) / _F1000
        sp.jerk[i] = ZERO
    sp.attitude_rate[_ROLL] = _MILLIRAD2DEG * f32(rr)
    sp.attitude_rate[_PITCH] = _MILLIRAD2DEG * f32(pr)
    sp.attitude_rate[_YAW] = _MILLIRAD2DEG * f32(yr)
    sp.attitude_quaternion[:] = quatdecompress(quat & _U32)  # int32 field → uint32 argument
    sp.mode["quat"] = Mode.ABS
    sp.mode["roll"] = Mode.DISABLE
    sp.mode["pitch"] = Mode.DISABLE
    sp.mode["yaw"] = Mode.DISABLE


def _decode_position(sp: _Fields, data: bytes) -> None:
    """``positionDecoder``: absolute x, y, z (m) and yaw (deg). The firmware checks no length
    here (it reads 16 bytes whatever came); a shorter payload is refused, extra bytes ignored."""
    if len(data) < 16:
        raise ValueError(f"position: payload must be 16 bytes after the type byte, "
                         f"got {len(data)}")
    x, y, z, yaw = _floats(data, 4)
    sp.mode["x"] = Mode.ABS
    sp.mode["y"] = Mode.ABS
    sp.mode["z"] = Mode.ABS
    sp.position[_X] = x
    sp.position[_Y] = y
    sp.position[_Z] = z
    sp.mode["yaw"] = Mode.ABS
    sp.attitude[_YAW] = yaw


def _decode_manual(sp: _Fields, data: bytes) -> None:
    """``manualDecoder`` (2026.08, guessed from PR #1470 and cflib, see the module docstring):
    roll and pitch angles (deg) or, with the rate flag, rates (deg/s); yaw rate; thrust."""
    _check_size("manual", data, 15)
    roll, pitch, yawrate = _floats(data, 3)
    thrust, rate = struct.unpack_from("<HB", data, 12)
    sp.mode["x"] = Mode.DISABLE
    sp.mode["y"] = Mode.DISABLE
    sp.mode["z"] = Mode.DISABLE
    if rate:
        sp.mode["roll"] = Mode.VELOCITY
        sp.mode["pitch"] = Mode.VELOCITY
        sp.attitude_rate[_ROLL] = roll
        sp.attitude_rate[_PITCH] = pitch
    else:
        sp.mode["roll"] = Mode.ABS
        sp.mode["pitch"] = Mode.ABS
        sp.attitude[_ROLL] = roll
        sp.attitude[_PITCH] = pitch
    sp.mode["yaw"] = Mode.VELOCITY
    sp.attitude_rate[_YAW] = yawrate
    sp.thrust = f32(thrust)


def _resolve(defaults: Mapping[str, float], params: Mapping[str, float] | None,
             what: str) -> dict[str, float]:
    out = dict(defaults)
    for name, value in (params or {}).items():
        if name not in defaults:
            raise ValueError(f"{name}: not a {what} parameter (known: {', '.join(defaults)})")
        out[name] = value
    return out


def _cppm_params(params: Mapping[str, float] | None) -> dict[str, np.float32]:
    out = _resolve(CPPM_DEFAULTS, params, "CPPM")
    for name, value in out.items():
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise ValueError(f"{name}: must be a number, got {value!r}")
    return {name: f32(value) for name, value in out.items()}


def _generic_decode(sp: _Fields, data: bytes, variant: str,
                    cppm: Mapping[str, np.float32]) -> None:
    """``crtpCommanderGenericDecodeSetpoint`` after its memset: the type byte dispatches; an
    unknown type leaves the zeroed setpoint (which the caller still submits: a stop)."""
    if len(data) < 1:
        raise ValueError("payload: a generic setpoint needs at least the type byte")
    kind, body = data[0], data[1:]
    if kind >= _N_TYPES[variant]:
        return
    if kind == TYPE_STOP:
        return
    if kind == TYPE_VELOCITY_WORLD_LEGACY:
        _decode_velocity_world(sp, body, negate_yaw=True)
    elif kind == TYPE_ZDISTANCE_LEGACY:
        _decode_zdistance(sp, body, negate_yaw=True)
    elif kind == TYPE_CPPM_EMU:
        _decode_cppm(sp, body, cppm)
    elif kind == TYPE_ALT_HOLD:
        _decode_alt_hold(sp, body)
    elif kind == TYPE_HOVER_LEGACY:
        _decode_hover(sp, body, negate_yaw=True)
    elif kind == TYPE_FULL_STATE:
        _decode_full_state(sp, body)
    elif kind == TYPE_POSITION:
        _decode_position(sp, body)
    elif kind == TYPE_VELOCITY_WORLD:
        _decode_velocity_world(sp, body, negate_yaw=False)
    elif kind == TYPE_ZDISTANCE:
        _decode_zdistance(sp, body, negate_yaw=False)
    elif kind == TYPE_HOVER:
        _decode_hover(sp, body, negate_yaw=False)
    elif kind == TYPE_MANUAL:
        _decode_manual(sp, body)


def decode_generic_setpoint(data: bytes, variant: str = "2026.08",
                            cppm_params: Mapping[str, float] | None = None) -> Setpoint:
    """Decode a generic setpoint packet (port 7, channel 0; ``data`` = type byte + payload) as
    ``crtpCommanderGenericDecodeSetpoint`` does. ``cppm_params`` overrides
    :data:`CPPM_DEFAULTS` by name. Timestamp 0: the commander stamps it on acceptance."""
    variant = check_variant(variant)
    sp = _Fields()
    _generic_decode(sp, _as_bytes("data", data), variant, _cppm_params(cppm_params))
    return sp.setpoint()


def decode_notify_setpoint_stop(data: bytes) -> int:
    """A meta command packet (port 7, channel 1) → ``remainValidMillisecs`` of *notify
    setpoint stop*, the only meta command. (2021.06 passes it to
    ``commanderNotifySetpointsStop``; 2026.08 ignores it and calls ``commanderRelaxPriority``.)
    Other command numbers are ignored by the firmware: here a ValueError."""
    data = _as_bytes("data", data)
    if len(data) < 1 or data[0] != META_NOTIFY_SETPOINT_STOP:
        raise ValueError(f"data: not a notify-setpoint-stop meta command: {data.hex()}")
    _check_size("notify setpoint stop", data[1:], 4)
    return struct.unpack_from("<I", data, 1)[0]


class CrtpSetpointDecoder:
    """The decoding half of ``crtp_commander.c``'s ``commanderCrtpCB``: its static setpoint,
    shared by the RPYT decoder (which writes only some fields) and the generic decoder (which
    clears it first), with the RPYT decoder's statics — the thrust lock (initially locked) and
    the ``flightmode`` parameters (:data:`FLIGHTMODE_DEFAULTS`, overridable by name) — and the
    CPPM scalings (:data:`CPPM_DEFAULTS`).

    The firmware then submits every decoded setpoint with ``commanderSetSetpoint(&setpoint,
    COMMANDER_PRIORITY_CRTP)``: that is the caller's part (:class:`~.commander.Commander`)."""

    __slots__ = ("_variant", "_static", "_thrust_locked", "_flightmode", "_cppm")

    def __init__(self, variant: str = "2026.08",
                 params: Mapping[str, float] | None = None) -> None:
        self._variant = check_variant(variant)
        self._static = _Fields()
        self._thrust_locked = True
        self._flightmode = dict(FLIGHTMODE_DEFAULTS)
        self._cppm = _cppm_params(None)
        for name, value in (params or {}).items():
            self.set_param(name, value)

    @property
    def variant(self) -> str:
        return self._variant

    @property
    def thrust_locked(self) -> bool:
        """The RPYT decoder's ``thrustLocked``."""
        return self._thrust_locked

    def set_param(self, name: str, value: float) -> None:
        """Set a ``flightmode.*`` (uint8) or ``cppm.*`` (float) parameter, as the parameter
        port does at run time."""
        if name in CPPM_DEFAULTS:
            self._cppm = {**self._cppm, **_cppm_params({name: value})}
            return
        if name not in FLIGHTMODE_DEFAULTS:
            raise ValueError(f"{name}: not a flightmode or cppm parameter (known: "
                             f"{', '.join(list(FLIGHTMODE_DEFAULTS) + list(CPPM_DEFAULTS))})")
        self._flightmode[name] = _check_uint(name, value, 8)

    def decode_generic(self, data: bytes) -> Setpoint:
        """A generic setpoint packet (port 7, channel 0): the static setpoint is cleared, then
        decoded (:func:`decode_generic_setpoint`)."""
        self._static = _Fields()
        _generic_decode(self._static, _as_bytes("data", data), self._variant, self._cppm)
        return self._static.setpoint()

    def decode_rpyt(self, data: bytes, active_priority: int) -> Setpoint:
        """A legacy packet (port 3, channel 0: roll, pitch, yaw f32, thrust u16) decoded into the
        static setpoint by ``crtpCommanderRpytDecodeSetpoint``. ``active_priority`` is
        ``commanderGetActivePriority()`` at arrival: DISABLE (0) locks the thrust again."""
        data = _as_bytes("data", data)
        if len(data) < 14:  # the firmware casts pk->data without a length check
            raise ValueError(f"data: a legacy setpoint is 14 bytes, got {len(data)}")
        if isinstance(active_priority, bool) or not isinstance(active_priority, int):
            raise ValueError(f"active_priority: must be an int, got {active_priority!r}")
        roll, pitch, yaw = _floats(data, 3)
        thrust = struct.unpack_from("<H", data, 12)[0]
        fm = self._flightmode
        sp = self._static

        if active_priority == 0:  # COMMANDER_PRIORITY_DISABLE
            self._thrust_locked = True
        if thrust == 0:
            self._thrust_locked = False

        raw_thrust = thrust
        if self._thrust_locked or raw_thrust < MIN_THRUST:
            sp.thrust = ZERO
        else:
            sp.thrust = f32(min(raw_thrust, MAX_THRUST))

        if fm["flightmode.althold"]:
            sp.thrust = ZERO
            sp.mode["z"] = Mode.VELOCITY
            sp.velocity[_Z] = (f32(raw_thrust) - _F32767) / _F32767
        else:
            sp.mode["z"] = Mode.DISABLE

        if fm["flightmode.poshold"]:
            sp.mode["x"] = Mode.VELOCITY
            sp.mode["y"] = Mode.VELOCITY
            sp.mode["roll"] = Mode.DISABLE
            sp.mode["pitch"] = Mode.DISABLE
            sp.velocity[_X] = pitch / _F30
            sp.velocity[_Y] = roll / _F30
            sp.attitude[_ROLL] = ZERO
            sp.attitude[_PITCH] = ZERO
        elif fm["flightmode.posSet"] and thrust != 0:
            sp.mode["x"] = Mode.ABS
            sp.mode["y"] = Mode.ABS
            sp.mode["z"] = Mode.ABS
            sp.mode["roll"] = Mode.DISABLE
            sp.mode["pitch"] = Mode.DISABLE
            sp.mode["yaw"] = Mode.ABS
            sp.position[_X] = -pitch
            sp.position[_Y] = roll
            sp.position[_Z] = f32(thrust) / _F1000
            sp.attitude[_ROLL] = ZERO
            sp.attitude[_PITCH] = ZERO
            sp.attitude[_YAW] = yaw
            sp.thrust = ZERO
        else:
            sp.mode["x"] = Mode.DISABLE
            sp.mode["y"] = Mode.DISABLE
            if fm["flightmode.stabModeRoll"] == RATE:
                sp.mode["roll"] = Mode.VELOCITY
                sp.attitude_rate[_ROLL] = roll
                sp.attitude[_ROLL] = ZERO
            else:
                sp.mode["roll"] = Mode.ABS
                sp.attitude_rate[_ROLL] = ZERO
                sp.attitude[_ROLL] = roll
            if fm["flightmode.stabModePitch"] == RATE:
                sp.mode["pitch"] = Mode.VELOCITY
                sp.attitude_rate[_PITCH] = pitch
                sp.attitude[_PITCH] = ZERO
            else:
                sp.mode["pitch"] = Mode.ABS
                sp.attitude_rate[_PITCH] = ZERO
                sp.attitude[_PITCH] = pitch
            sp.velocity[_X] = ZERO
            sp.velocity[_Y] = ZERO

        if not fm["flightmode.posSet"]:
            if fm["flightmode.stabModeYaw"] == RATE:
                sp.attitude_rate[_YAW] = -yaw  # legacy rate input is inverted
                self._yaw_mode_update(sp)
                sp.mode["yaw"] = Mode.VELOCITY
            else:
                sp.mode["yaw"] = Mode.ABS
                sp.attitude_rate[_YAW] = ZERO
                sp.attitude[_YAW] = yaw
        return sp.setpoint()

    def _yaw_mode_update(self, sp: _Fields) -> None:
        """``yawModeUpdate``: plus mode rotates the roll/pitch *angle* setpoint by 45°;
        X mode (the default, and any other value) does nothing; carefree asserts."""
        mode = self._flightmode["flightmode.yawMode"]
        if mode == CAREFREE:
            raise ValueError("flightmode.yawMode: carefree (0) is not implemented by the "
                             "firmware (ASSERT(false) in yawModeUpdate)")
        if mode == PLUSMODE:  # rotateYaw(setpoint, 45 * M_PI / 180)
            cosy = cosf(_PLUS_MODE_RAD)
            siny = sinf(_PLUS_MODE_RAD)
            original_roll = sp.attitude[_ROLL]
            original_pitch = sp.attitude[_PITCH]
            sp.attitude[_ROLL] = original_roll * cosy - original_pitch * siny
            sp.attitude[_PITCH] = original_pitch * cosy + original_roll * siny

    def cflib_setpoint(self, roll: float, pitch: float, yawrate: float, thrust: int,
                       active_priority: int, client_xmode: bool = False) -> Setpoint:
        """What the firmware makes of cflib's ``send_setpoint(roll, pitch, yawrate, thrust)``
        (:func:`encode_rpyt`, then :meth:`decode_rpyt`)."""
        return self.decode_rpyt(encode_rpyt(roll, pitch, yawrate, thrust, client_xmode),
                                active_priority)


# ---- cflib 0.1.34's encoders (``Commander.send_*``): the bytes after the CRTP header ----------
def _legacy(protocol_version: int) -> bool:
    if isinstance(protocol_version, bool) or not isinstance(protocol_version, int):
        raise ValueError(f"protocol_version: must be an int, got {protocol_version!r}")
    return protocol_version <= CFLIB_LEGACY_MAX_PROTOCOL


def encode_rpyt(roll: float, pitch: float, yawrate: float, thrust: int,
                client_xmode: bool = False) -> bytes:
    """``send_setpoint`` (port 3, channel 0): ``<fffH`` roll, **−pitch**, yawrate, thrust.
    With cflib's client-side X mode the roll/pitch pair is first rotated:
    (0.707 (r − p), 0.707 (r + p))."""
    if isinstance(thrust, bool) or not isinstance(thrust, (int, np.integer)) \
            or not 0 <= thrust <= 0xFFFF:
        raise ValueError(f"thrust: must be an integer in 0…65535, got {thrust!r}")
    if client_xmode:
        roll, pitch = 0.707 * (roll - pitch), 0.707 * (roll + pitch)
    return (_pack_f32("roll", roll) + _pack_f32("pitch", -pitch) + _pack_f32("yawrate", yawrate)
            + struct.pack("<H", int(thrust)))


def encode_stop() -> bytes:
    """``send_stop_setpoint``: the type byte alone."""
    return struct.pack("<B", TYPE_STOP)


def encode_velocity_world(vx: float, vy: float, vz: float, yawrate: float,
                          protocol_version: int) -> bytes:
    """``send_velocity_world_setpoint``: legacy type 1 with −yawrate up to protocol 8, else
    type 8 with yawrate."""
    if _legacy(protocol_version):
        kind, yawrate = TYPE_VELOCITY_WORLD_LEGACY, -yawrate
    else:
        kind = TYPE_VELOCITY_WORLD
    return (bytes((kind,)) + _pack_f32("vx", vx) + _pack_f32("vy", vy) + _pack_f32("vz", vz)
            + _pack_f32("yawrate", yawrate))


def encode_zdistance(roll: float, pitch: float, yawrate: float, zdistance: float,
                     protocol_version: int) -> bytes:
    """``send_zdistance_setpoint``: legacy type 2 (−yawrate) up to protocol 8, else type 9.
    Roll and pitch go as given (no pitch negation here, unlike the legacy packet)."""
    if _legacy(protocol_version):
        kind, yawrate = TYPE_ZDISTANCE_LEGACY, -yawrate
    else:
        kind = TYPE_ZDISTANCE
    return (bytes((kind,)) + _pack_f32("roll", roll) + _pack_f32("pitch", pitch)
            + _pack_f32("yawrate", yawrate) + _pack_f32("zdistance", zdistance))


def encode_hover(vx: float, vy: float, yawrate: float, zdistance: float,
                 protocol_version: int) -> bytes:
    """``send_hover_setpoint``: legacy type 5 (−yawrate) up to protocol 8, else type 10."""
    if _legacy(protocol_version):
        kind, yawrate = TYPE_HOVER_LEGACY, -yawrate
    else:
        kind = TYPE_HOVER
    return (bytes((kind,)) + _pack_f32("vx", vx) + _pack_f32("vy", vy)
            + _pack_f32("yawrate", yawrate) + _pack_f32("zdistance", zdistance))


def compress_quaternion(quat: Sequence[float]) -> int:
    """cflib's ``compress_quaternion`` ([qx, qy, qz, qw], normalised in double precision first):
    the index of the largest |component| (the first one on ties), then per other component a
    sign bit (relative to the largest's sign) and ``int(511 · |q|/(1/√2) + 0.5)``."""
    if len(quat) != 4:
        raise ValueError(f"orientation: expected 4 values (qx, qy, qz, qw), got {len(quat)}")
    quat_n = np.array(quat, dtype=float) / np.linalg.norm(quat)
    if not np.all(np.isfinite(quat_n)):
        raise ValueError(f"orientation: cannot normalise {tuple(quat)}")
    i_largest = 0
    for i in range(1, 4):
        if abs(quat_n[i]) > abs(quat_n[i_largest]):
            i_largest = i
    negate = quat_n[i_largest] < 0
    m_sqrt1_2 = 1.0 / np.sqrt(2)
    comp = i_largest
    for i in range(4):
        if i != i_largest:
            negbit = int((quat_n[i] < 0) ^ negate)
            mag = int(((1 << 9) - 1) * (abs(quat_n[i]) / m_sqrt1_2) + 0.5)
            comp = (comp << 10) | (negbit << 9) | mag
    return comp


def _mm16(name: str, vec: Sequence[float]) -> tuple[int, int, int]:
    """cflib's ``vector_to_mm_16bit``: ``int(v · 1000)`` (truncation), packed as int16."""
    if len(vec) != 3:
        raise ValueError(f"{name}: expected 3 values, got {len(vec)}")
    out = []
    for v in vec:
        try:
            mm = int(v * 1000)
        except (ValueError, OverflowError):
            raise ValueError(f"{name}: {tuple(vec)} cannot be sent as int16 ×1000") from None
        if not -32768 <= mm <= 32767:
            raise ValueError(f"{name}: {tuple(vec)} does not fit the packet's int16 ×1000 "
                             f"(±32.767)")
        out.append(mm)
    return out[0], out[1], out[2]


def encode_full_state(pos: Sequence[float], vel: Sequence[float], acc: Sequence[float],
                      orientation: Sequence[float], rollrate: float, pitchrate: float,
                      yawrate: float) -> bytes:
    """``send_full_state_setpoint``: type 6, position/velocity/acceleration ×1000 as int16,
    :func:`compress_quaternion`, and the body rates ×1000 as int16 — cflib documents them in
    deg/s, the firmware reads mrad/s (so 1 deg/s sent arrives as 57.3 deg/s)."""
    x, y, z = _mm16("pos", pos)
    vx, vy, vz = _mm16("vel", vel)
    ax, ay, az = _mm16("acc", acc)
    rr, pr, yr = _mm16("rates", (rollrate, pitchrate, yawrate))
    return struct.pack("<BhhhhhhhhhIhhh", TYPE_FULL_STATE, x, y, z, vx, vy, vz, ax, ay, az,
                       compress_quaternion(orientation), rr, pr, yr)


def encode_position(x: float, y: float, z: float, yaw: float) -> bytes:
    """``send_position_setpoint``: type 7, x y z (m) yaw (deg)."""
    return (bytes((TYPE_POSITION,)) + _pack_f32("x", x) + _pack_f32("y", y)
            + _pack_f32("z", z) + _pack_f32("yaw", yaw))


def encode_manual(roll: float, pitch: float, yawrate: float, thrust_percentage: float,
                  rate: bool) -> bytes:
    """``send_setpoint_manual``: type 11, ``<fffHB`` roll, **−pitch**, yawrate,
    ``int(10001 + 0.01 · percent · 49999)``, rate flag."""
    if isinstance(thrust_percentage, bool) or not isinstance(
            thrust_percentage, (int, float, np.number)) or not 0 <= thrust_percentage <= 100:
        raise ValueError(f"thrust_percentage: must be between 0 and 100, got "
                         f"{thrust_percentage!r}")
    thrust = 10001 + 0.01 * thrust_percentage * (60000 - 10001)
    thrust_16 = int(thrust) & _U16
    return (bytes((TYPE_MANUAL,)) + _pack_f32("roll", roll) + _pack_f32("pitch", -pitch)
            + _pack_f32("yawrate", yawrate)
            + struct.pack("<HB", thrust_16, _check_uint("rate", int(rate), 8)))


def encode_notify_setpoint_stop(remain_valid_milliseconds: int = 0) -> bytes:
    """``send_notify_setpoint_stop`` (port 7, channel 1): ``<BI`` command 0, milliseconds."""
    ms = _check_uint("remain_valid_milliseconds", remain_valid_milliseconds, 32)
    return struct.pack("<BI", META_NOTIFY_SETPOINT_STOP, ms)


# ---- cflib call → firmware setpoint -------------------------------------------------------------
def cflib_stop_setpoint(variant: str = "2026.08") -> Setpoint:
    """The firmware's setpoint for cflib's ``send_stop_setpoint()``: the null setpoint."""
    return decode_generic_setpoint(encode_stop(), variant)


def cflib_velocity_world_setpoint(vx: float, vy: float, vz: float, yawrate: float,
                                  variant: str = "2026.08") -> Setpoint:
    """``send_velocity_world_setpoint(vx, vy, vz, yawrate)`` (m/s, deg/s) as decoded."""
    variant = check_variant(variant)
    return decode_generic_setpoint(
        encode_velocity_world(vx, vy, vz, yawrate, FIRMWARE_PROTOCOL_VERSION[variant]), variant)


def cflib_zdistance_setpoint(roll: float, pitch: float, yawrate: float, zdistance: float,
                             variant: str = "2026.08") -> Setpoint:
    """``send_zdistance_setpoint(roll, pitch, yawrate, zdistance)`` (deg, deg/s, m) as
    decoded."""
    variant = check_variant(variant)
    return decode_generic_setpoint(
        encode_zdistance(roll, pitch, yawrate, zdistance, FIRMWARE_PROTOCOL_VERSION[variant]),
        variant)


def cflib_hover_setpoint(vx: float, vy: float, yawrate: float, zdistance: float,
                         variant: str = "2026.08") -> Setpoint:
    """``send_hover_setpoint(vx, vy, yawrate, zdistance)`` (body m/s, deg/s, m) as decoded."""
    variant = check_variant(variant)
    return decode_generic_setpoint(
        encode_hover(vx, vy, yawrate, zdistance, FIRMWARE_PROTOCOL_VERSION[variant]), variant)


def cflib_full_state_setpoint(pos: Sequence[float], vel: Sequence[float],
                              acc: Sequence[float], orientation: Sequence[float],
                              rollrate: float, pitchrate: float, yawrate: float,
                              variant: str = "2026.08") -> Setpoint:
    """``send_full_state_setpoint(pos, vel, acc, [qx, qy, qz, qw], rollrate, pitchrate,
    yawrate)`` as decoded (mm resolution, 9-bit quaternion, rates ×57.3: see
    :func:`encode_full_state`)."""
    return decode_generic_setpoint(
        encode_full_state(pos, vel, acc, orientation, rollrate, pitchrate, yawrate), variant)


def cflib_position_setpoint(x: float, y: float, z: float, yaw: float,
                            variant: str = "2026.08") -> Setpoint:
    """``send_position_setpoint(x, y, z, yaw)`` (m, deg) as decoded."""
    return decode_generic_setpoint(encode_position(x, y, z, yaw), variant)


def cflib_manual_setpoint(roll: float, pitch: float, yawrate: float, thrust_percentage: float,
                          rate: bool, variant: str = "2026.08") -> Setpoint:
    """``send_setpoint_manual(roll, pitch, yawrate, thrust_percentage, rate)`` as decoded
    (2021.06 does not know type 11: a stop)."""
    return decode_generic_setpoint(
        encode_manual(roll, pitch, yawrate, thrust_percentage, rate), variant)
