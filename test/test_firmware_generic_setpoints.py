"""The streaming setpoint packets: cflib 0.1.34's encoding and the firmware's decoding
(crtp_commander_generic.c, crtp_commander_rpyt.c), values hand-computed."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from crazyflie_sil.firmware import generic_setpoints as g
from crazyflie_sil.firmware.commander import Commander
from crazyflie_sil.firmware.setpoint import AXES, Mode, Setpoint, null_setpoint

V, A, D = Mode.VELOCITY, Mode.ABS, Mode.DISABLE
F = np.float32
VARIANTS = ["2021.06", "2026.08"]


def modes(sp: Setpoint) -> dict[str, Mode]:
    return dict(zip(AXES, sp.mode, strict=True))


def only(**set_modes: Mode) -> dict[str, Mode]:
    """The mode dict with the given axes set and the others disabled."""
    out = dict.fromkeys(AXES, D)
    out.update(set_modes)
    return out


def is_null(sp: Setpoint) -> bool:
    ref = null_setpoint()
    return all(getattr(sp, f) == getattr(ref, f) for f in Setpoint.__slots__)


# ---- hover, velocity world, z distance, position, stop ----------------------------------------
@pytest.mark.parametrize("variant", VARIANTS)
def test_hover_at_yawrate_30(variant: str) -> None:
    sp = g.cflib_hover_setpoint(0.4, -0.3, 30.0, 0.5, variant)
    assert modes(sp) == only(x=V, y=V, z=A, yaw=V)
    assert sp.velocity == (F(0.4), F(-0.3), 0.0)  # cflib's double rounded once to float32
    assert sp.position == (0.0, 0.0, F(0.5))
    assert sp.velocity_body
    assert sp.attitude_rate == (0.0, 0.0, F(30.0))  # counter-clockwise, on both versions
    assert sp.attitude == (0.0, 0.0, 0.0) and sp.thrust == 0.0


def test_cflib_picks_the_hover_type_by_protocol_version() -> None:
    legacy = g.encode_hover(0.4, -0.3, 30.0, 0.5, 4)  # 2021.06: type 5 with −yawrate
    assert legacy[0] == g.TYPE_HOVER_LEGACY
    assert struct.unpack("<4f", legacy[1:])[2] == -30.0
    new = g.encode_hover(0.4, -0.3, 30.0, 0.5, 12)  # 2026.08: type 10 with +yawrate
    assert new[0] == g.TYPE_HOVER and struct.unpack("<4f", new[1:])[2] == 30.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_a_legacy_hover_packet_from_an_old_cflib_turns_the_other_way(variant: str) -> None:
    old = bytes((g.TYPE_HOVER_LEGACY,)) + struct.pack("<4f", 0.0, 0.0, 30.0, 0.5)
    assert g.decode_generic_setpoint(old, variant).attitude_rate[2] == F(-30.0)


def test_the_new_types_are_unknown_to_2021_and_act_as_stop() -> None:
    new = g.encode_hover(0.4, -0.3, 30.0, 0.5, 12)
    assert is_null(g.decode_generic_setpoint(new, "2021.06"))
    assert is_null(g.cflib_manual_setpoint(5.0, 10.0, 20.0, 50.0, False, "2021.06"))
    for variant in VARIANTS:
        assert is_null(g.decode_generic_setpoint(bytes((200,)) + bytes(16), variant))


@pytest.mark.parametrize("variant", VARIANTS)
def test_velocity_world(variant: str) -> None:
    sp = g.cflib_velocity_world_setpoint(0.5, -0.25, 0.125, -45.0, variant)
    assert modes(sp) == only(x=V, y=V, z=V, yaw=V)
    assert sp.velocity == (F(0.5), F(-0.25), F(0.125))
    assert sp.attitude_rate == (0.0, 0.0, F(-45.0))
    assert not sp.velocity_body


@pytest.mark.parametrize("variant", VARIANTS)
def test_zdistance_roll_pitch_absolute_without_pitch_negation(variant: str) -> None:
    sp = g.cflib_zdistance_setpoint(5.0, -3.0, 10.0, 0.4, variant)
    assert modes(sp) == only(z=A, roll=A, pitch=A, yaw=V)
    assert sp.attitude == (F(5.0), F(-3.0), 0.0)
    assert sp.attitude_rate == (0.0, 0.0, F(10.0))
    assert sp.position == (0.0, 0.0, F(0.4))


@pytest.mark.parametrize("variant", VARIANTS)
def test_position_yaw_in_degrees(variant: str) -> None:
    sp = g.cflib_position_setpoint(1.0, -2.0, 0.5, 90.0, variant)
    assert modes(sp) == only(x=A, y=A, z=A, yaw=A)
    assert sp.position == (F(1.0), F(-2.0), F(0.5))
    assert sp.attitude == (0.0, 0.0, F(90.0))


@pytest.mark.parametrize("variant", VARIANTS)
def test_stop_is_the_null_setpoint(variant: str) -> None:
    assert g.encode_stop() == b"\x00"
    assert is_null(g.cflib_stop_setpoint(variant))


@pytest.mark.parametrize("variant", VARIANTS)
def test_alt_hold_negates_the_yaw_rate(variant: str) -> None:
    packet = bytes((g.TYPE_ALT_HOLD,)) + struct.pack("<4f", 2.0, -1.0, 12.0, 0.3)
    sp = g.decode_generic_setpoint(packet, variant)
    assert modes(sp) == only(z=V, roll=A, pitch=A, yaw=V)
    assert sp.velocity == (0.0, 0.0, F(0.3))
    assert sp.attitude == (F(2.0), F(-1.0), 0.0) and sp.attitude_rate[2] == F(-12.0)


# ---- full state: int16 millimetres, compressed quaternion -----------------------------------
def test_full_state_int16_millimetre_round_trip() -> None:
    packet = g.encode_full_state((1.2345, -0.5, 2.0), (0.1, -0.0015, 0.0), (0.0, -0.0004, 9.81),
                                 (0.0, 0.0, 0.5, math.sqrt(3) / 2), 10.0, 0.0, -1.0)
    fields = struct.unpack("<B9hI3h", packet)
    assert fields[0] == g.TYPE_FULL_STATE
    # int(v · 1000), truncated: 1234.5 → 1234, −1.5 → −1, −0.4 → 0
    assert fields[1:10] == (1234, -500, 2000, 100, -1, 0, 0, 0, 9810)
    assert fields[11:] == (10000, 0, -1000)
    sp = g.decode_generic_setpoint(packet)
    assert modes(sp) == only(x=A, y=A, z=A, quat=A)
    assert sp.position == (F(1234) / F(1000), F(-0.5), F(2.0))
    assert abs(float(sp.position[0]) - 1.234) < 1e-7  # 1 mm below what was asked
    assert sp.velocity == (F(100) / F(1000), F(-1) / F(1000), 0.0)
    assert sp.acceleration == (0.0, 0.0, F(9810) / F(1000))
    # cflib sends deg/s × 1000, the firmware reads mrad/s: 10 deg/s arrives as 572.96 deg/s
    assert sp.attitude_rate[0] == F(180.0) / (F(math.pi) * F(1000.0)) * F(10000)
    assert abs(float(sp.attitude_rate[0]) - 10000 * 0.180 / math.pi) < 1e-3
    assert abs(float(sp.attitude_rate[2]) + 57.29578) < 1e-4


def test_full_state_quaternion_compression() -> None:
    # yaw 60°: (0, 0, ½, √3/2). Largest is w (index 3); z: int(511 · 0.5 · √2 + 0.5) = 361
    comp = g.compress_quaternion((0.0, 0.0, 0.5, math.sqrt(3) / 2))
    assert comp == (3 << 30) | 361
    q = g.quatdecompress(comp)
    # −q is the same rotation: the largest is sent positive (the zeros become −0)
    flipped = g.compress_quaternion((0.0, 0.0, -0.5, -math.sqrt(3) / 2))
    assert flipped == comp | (1 << 29) | (1 << 19)
    assert g.quatdecompress(flipped) == q
    z = F(0.70710678118654752440) * F(361) / F(511)
    assert q == (0.0, 0.0, z, F(math.sqrt(1.0 - z * z)))
    assert abs(float(q[2]) - 0.5) < 0.5 * 0.7071 / 511 + 1e-7  # half a quantisation step
    # identity: i_largest 3, all magnitudes 0
    assert g.compress_quaternion((0.0, 0.0, 0.0, 1.0)) == 0xC0000000
    assert g.quatdecompress(0xC0000000) == (0.0, 0.0, 0.0, 1.0)
    sp = g.cflib_full_state_setpoint((0, 0, 0), (0, 0, 0), (0, 0, 0),
                                     (0.0, 0.0, 0.5, math.sqrt(3) / 2), 0, 0, 0)
    assert sp.attitude_quaternion == q  # (x, y, z, w)


def test_quatdecompress_bit_layout_and_signs() -> None:
    # largest x (index 0); fields for y (highest), z, w (lowest): y −511, z +0, w +100
    comp = (0 << 30) | ((1 << 9 | 511) << 20) | (0 << 10) | 100
    x, y, z, w = g.quatdecompress(comp)
    assert y == -F(0.70710678118654752440) and z == 0.0
    assert w == F(0.70710678118654752440) * F(100) / F(511)
    assert x == F(math.sqrt(F(1.0) - (F(0.0) + y * y + z * z + w * w)))


def test_full_state_out_of_int16_range_is_refused() -> None:
    with pytest.raises(ValueError, match="^pos:"):
        g.encode_full_state((40.0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0, 1), 0, 0, 0)
    with pytest.raises(ValueError, match="^rates:"):
        g.encode_full_state((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0, 1), 40.0, 0, 0)
    with pytest.raises(ValueError, match="^orientation:"):
        g.encode_full_state((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0, 0), 0, 0, 0)


# ---- legacy RPYT -------------------------------------------------------------------------------
def test_legacy_thrust_lock() -> None:
    d = g.CrtpSetpointDecoder()
    assert d.thrust_locked
    assert d.cflib_setpoint(0, 0, 0, 30000, active_priority=2).thrust == 0.0  # locked
    assert d.thrust_locked
    d.cflib_setpoint(0, 0, 0, 1, active_priority=2)  # only an exact 0 unlocks
    assert d.thrust_locked
    assert d.cflib_setpoint(0, 0, 0, 0, active_priority=2).thrust == 0.0  # unlocks
    assert not d.thrust_locked
    assert d.cflib_setpoint(0, 0, 0, 30000, active_priority=2).thrust == F(30000)
    assert d.cflib_setpoint(0, 0, 0, 999, active_priority=2).thrust == 0.0  # below 1000
    assert not d.thrust_locked  # … but only an exact 0 unlocks, and < 1000 does not relock
    assert d.cflib_setpoint(0, 0, 0, 1000, active_priority=2).thrust == F(1000)
    assert d.cflib_setpoint(0, 0, 0, 65535, active_priority=2).thrust == F(60000)  # clamp
    # a packet arriving while the active priority is DISABLE locks again
    assert d.cflib_setpoint(0, 0, 0, 30000, active_priority=0).thrust == 0.0
    assert d.thrust_locked


def test_legacy_thrust_relocks_after_the_2021_watchdog_reset_the_priority() -> None:
    c = Commander("2021.06")
    d = g.CrtpSetpointDecoder("2021.06")
    for t, thrust in ((0, 0), (10, 30000)):
        c.set_setpoint(d.cflib_setpoint(0, 0, 0, thrust, c.active_priority), 1, t)
    assert c.get_setpoint(None, 20).thrust == F(30000)
    c.get_setpoint(None, 600)  # 590 ms without a packet: level out, priority DISABLE
    assert c.active_priority == 0
    sp = d.cflib_setpoint(0, 0, 0, 30000, c.active_priority)
    assert sp.thrust == 0.0 and d.thrust_locked


def test_legacy_default_modes_pitch_and_yaw_signs() -> None:
    d = g.CrtpSetpointDecoder()
    d.cflib_setpoint(0, 0, 0, 0, 2)
    sp = d.cflib_setpoint(5.0, 10.0, 20.0, 30000, 2)
    assert modes(sp) == only(roll=A, pitch=A, yaw=V)
    assert sp.attitude == (F(5.0), F(-10.0), 0.0)  # cflib negates the pitch
    assert sp.attitude_rate == (0.0, 0.0, F(-20.0))  # the firmware negates the yaw rate
    assert g.encode_rpyt(5.0, 10.0, 20.0, 30000) == struct.pack("<fffH", 5.0, -10.0, 20.0, 30000)


def test_legacy_rate_and_angle_modes_from_flightmode_parameters() -> None:
    d = g.CrtpSetpointDecoder(params={"flightmode.stabModeRoll": 0, "flightmode.stabModePitch": 0,
                                      "flightmode.stabModeYaw": 1})
    sp = d.cflib_setpoint(100.0, 50.0, 45.0, 0, 2)
    assert modes(sp) == only(roll=V, pitch=V, yaw=A)
    assert sp.attitude_rate == (F(100.0), F(-50.0), 0.0)
    assert sp.attitude == (0.0, 0.0, F(45.0))  # yaw angle mode: absolute degrees


def test_legacy_althold_poshold_posset() -> None:
    d = g.CrtpSetpointDecoder(params={"flightmode.althold": 1})
    sp = d.cflib_setpoint(0.0, 0.0, 0.0, 49151, 2)
    assert modes(sp)["z"] == V and sp.thrust == 0.0
    assert sp.velocity[2] == (F(49151) - F(32767)) / F(32767)  # ≈ +0.5 m/s
    d = g.CrtpSetpointDecoder(params={"flightmode.poshold": 1})
    sp = d.cflib_setpoint(6.0, 3.0, 0.0, 0, 2)
    assert modes(sp) == only(x=V, y=V, yaw=V)
    assert sp.velocity == (F(-3.0) / F(30.0), F(6.0) / F(30.0), 0.0)
    d = g.CrtpSetpointDecoder(params={"flightmode.posSet": 1})
    sp = d.cflib_setpoint(0.75, 1.25, 90.0, 1500, 2)
    assert modes(sp) == only(x=A, y=A, z=A, yaw=A)
    assert sp.position == (F(1.25), F(0.75), F(1500) / F(1000))  # x = −(−pitch), y = roll
    assert sp.attitude == (0.0, 0.0, F(90.0)) and sp.thrust == 0.0


def test_legacy_plus_mode_rotates_the_angles_and_carefree_asserts() -> None:
    d = g.CrtpSetpointDecoder(params={"flightmode.yawMode": 1})
    sp = d.cflib_setpoint(10.0, 0.0, 0.0, 0, 2)
    a = F(45 * math.pi / 180)
    cos_a, sin_a = F(math.cos(a)), F(math.sin(a))
    assert sp.attitude[0] == F(10.0) * cos_a - F(0.0) * sin_a
    assert sp.attitude[1] == F(0.0) * cos_a + F(10.0) * sin_a
    d.set_param("flightmode.yawMode", 0)
    with pytest.raises(ValueError, match="^flightmode.yawMode:"):
        d.cflib_setpoint(10.0, 0.0, 0.0, 0, 2)


def test_legacy_packets_share_the_static_setpoint_with_generic_ones() -> None:
    d = g.CrtpSetpointDecoder()
    d.decode_generic(g.encode_full_state((1.0, 2.0, 3.0), (0, 0, 0), (0, 0, 0),
                                         (0, 0, 0, 1), 0, 0, 0))
    sp = d.cflib_setpoint(1.0, 0.0, 0.0, 0, 2)  # RPYT writes only some fields
    assert modes(sp)["quat"] == A  # left from the full-state packet
    assert sp.position == (F(1.0), F(2.0), F(3.0))
    d.decode_generic(g.encode_hover(0.1, 0.0, 0.0, 0.3, 12))
    assert d.cflib_setpoint(1.0, 0.0, 0.0, 0, 2).velocity_body
    sp = d.decode_generic(g.encode_position(0.0, 0.0, 1.0, 0.0))  # generic clears first
    assert not sp.velocity_body and modes(sp) == only(x=A, y=A, z=A, yaw=A)


# ---- CPPM emulation, manual --------------------------------------------------------------------
def test_cppm_level_and_rate_modes() -> None:
    packet = bytes((g.TYPE_CPPM_EMU, 0)) + struct.pack("<4H", 2000, 1250, 1750, 1500)
    sp = g.decode_generic_setpoint(packet)
    assert modes(sp) == only(roll=A, pitch=A, yaw=V)
    assert sp.attitude == (F(-50.0), F(25.0), 0.0)  # roll, pitch inverted: ±1 stick · 50°
    assert sp.attitude_rate == (0.0, 0.0, F(-200.0))  # 0.5 · 400 deg/s, inverted
    assert sp.thrust == F(32767.5)  # (1500 − 1000) / 1000 · 65535
    packet = bytes((g.TYPE_CPPM_EMU, 1)) + struct.pack("<5H", 1000, 1500, 1500, 900, 1000)
    sp = g.decode_generic_setpoint(packet, cppm_params={"cppm.rateRoll": 360.0})
    assert modes(sp) == only(roll=V, pitch=V, yaw=V)  # aux 0 below 1500: rate mode
    assert sp.attitude_rate == (F(360.0), 0.0, 0.0) and sp.thrust == 0.0  # negative → 0
    with pytest.raises(ValueError, match="^CPPM:"):
        g.decode_generic_setpoint(packet[:-2])


@pytest.mark.parametrize("rate", [False, True])
def test_manual_2026(rate: bool) -> None:
    sp = g.cflib_manual_setpoint(5.0, 10.0, 20.0, 50.0, rate)
    assert sp.thrust == F(35000)  # int(10001 + 0.5 · 49999) = int(35000.5)
    att = (F(5.0), F(-10.0))  # cflib negates the pitch
    if rate:
        assert modes(sp) == only(roll=V, pitch=V, yaw=V)
        assert sp.attitude_rate == (*att, F(20.0)) and sp.attitude == (0.0, 0.0, 0.0)
    else:
        assert modes(sp) == only(roll=A, pitch=A, yaw=V)
        assert sp.attitude == (*att, 0.0) and sp.attitude_rate == (0.0, 0.0, F(20.0))


# ---- meta command, malformed packets, cflib's checks ----------------------------------------
def test_notify_setpoint_stop_round_trip() -> None:
    packet = g.encode_notify_setpoint_stop(250)
    assert packet == b"\x00\xfa\x00\x00\x00"
    assert g.decode_notify_setpoint_stop(packet) == 250
    with pytest.raises(ValueError, match="^data:"):
        g.decode_notify_setpoint_stop(b"\x01\x00\x00\x00\x00")


def test_malformed_packets_and_bad_arguments_raise() -> None:
    with pytest.raises(ValueError, match="^hover:"):
        g.decode_generic_setpoint(g.encode_hover(0, 0, 0, 0.5, 12)[:-1])
    with pytest.raises(ValueError, match="^payload:"):
        g.decode_generic_setpoint(b"")
    with pytest.raises(ValueError, match="^thrust:"):
        g.encode_rpyt(0, 0, 0, 70000)
    with pytest.raises(ValueError, match="^thrust_percentage:"):
        g.encode_manual(0, 0, 0, 101, False)
    with pytest.raises(ValueError, match="^vx:"):
        g.encode_velocity_world(1e39, 0, 0, 0, 12)
    with pytest.raises(ValueError, match="^flightmode.stabModeRol:"):
        g.CrtpSetpointDecoder(params={"flightmode.stabModeRol": 0})
    with pytest.raises(ValueError, match="^data:"):
        g.CrtpSetpointDecoder().decode_rpyt(b"\x00" * 13, 2)
    with pytest.raises(ValueError, match="^variant:"):
        g.cflib_hover_setpoint(0, 0, 0, 0.5, "2022.01")
