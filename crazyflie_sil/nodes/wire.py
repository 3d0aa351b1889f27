"""What goes on the wire between the nodes: topic names, QoS, and fast CDR codecs.

Why hand-written codecs: a tick of the graph moves about a dozen messages, and rclpy's
generated (de)serialisation costs ~10–50 µs per message (design.md §8: ~50 µs to deserialise
one Odometry), which would eat the whole real-time budget. The nodes therefore publish and
subscribe *raw* CDR bytes. Encoding copies a constant template row (built with the very
:class:`~crazyflie_sil.bag.cdr.CdrLayout` the fast path records with, so both paths emit the
same layout) and packs the numeric fields with :mod:`struct`; decoding walks the header
strings, so messages from any other publisher (different frame ids, ``ros2 topic pub``,
a test's scripted peer using rclpy messages) decode correctly too. Only stock types go on the
wire, so every ROS tool can read every topic.

Values are packed as IEEE doubles unchanged, so a decoded field is bit-identical to what the
publisher computed — the determinism contract (design.md §6) depends on it.
"""

import importlib
import json
import math
import struct
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from crazyflie_sil.bag import cdr
from crazyflie_sil.model.frames import euler_to_quat
from crazyflie_sil.streams import STREAMS, Stream, cdr_layout

# -- topic names, relative to the node namespace (the table: crazyflie_sil.streams) ------
S = STREAMS
CLOCK = S.clock.topic
GT_ODOM = S.ground_truth_odom.topic
GT_ROTORS = S.ground_truth_rotors.topic
ODOM = S.odom.topic
IMU = S.imu.topic
CMD_POSITION = S.cmd_position.topic
MOTORS = S.motors.topic
VELOCITY_SETPOINT = S.velocity_setpoint.topic
ATTITUDE_SETPOINT = S.attitude_setpoint.topic
RATE_SETPOINT = S.rate_setpoint.topic
FLIGHT_STATUS = S.flight_status.topic
FLIGHT_RESULT = S.flight_result.topic
"""The commander's summary once the flight has ended (streams.STREAMS.flight_result)."""
PLANT_STATUS = S.plant_status.topic
"""The plant's run state: ``running`` at t_0 and ``ended`` with the last tick, the cause
(complete, timeout, crashed, stalled, interrupted), a reason naming what went wrong, and the
counts it published."""
RUN_RECORD = S.run_record.topic
READY = S.ready.topic
"""A node's start handshake — both ends of its topics are matched. The plant publishes t_0
only when every node of the run has announced itself. Start-up plumbing, not recorded."""


def msg_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name`` (the stream table names types by string)."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


# -- QoS (design.md §5.5) ---------------------------------------------------------------
#: Handshake and data topics: reliable, keep-all. A keep-all writer holds every sample until
#: all matched readers have it, so the recorder cannot miss one (back-pressure, not loss).
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: Rare state topics (flight_status, flight_result, plant/status): a late joiner gets them.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

_NS = 1_000_000_000
STAMP = struct.Struct("<iI")
_STAMP = STAMP
_U32 = struct.Struct("<I")
_D3 = struct.Struct("<3d")
_D4 = struct.Struct("<4d")
_D6 = struct.Struct("<6d")
_D7 = struct.Struct("<7d")
_RAD = math.pi / 180.0
_DEG = 180.0 / math.pi


class WireError(ValueError):
    """A message that is not the CDR this node expects (truncated, big-endian, wrong type)."""


def stamp_of(data: bytes) -> int:
    """Header stamp (or Clock) of raw CDR in ns: sec/nanosec right after the 4-byte header."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * _NS + nsec


# -- decoding helpers (offsets are absolute; CDR aligns relative to byte 4) --------------
def _skip_string(data: bytes, off: int) -> int:
    off = (off + 3) & ~3
    (n,) = _U32.unpack_from(data, off)
    return off + 4 + n


def _align8(off: int) -> int:
    return ((off + 3) & ~7) + 4


def _after_header(data: bytes) -> int:
    if data[1] != 1:
        raise WireError("not little-endian CDR")
    return _skip_string(data, 12)


def decode_odometry(data: bytes) -> tuple[int, tuple[float, ...], tuple[float, ...]]:
    """(stamp ns, pose 7: px py pz qx qy qz qw, twist 6: vx vy vz wx wy wz) of an Odometry."""
    off = _align8(_skip_string(data, _after_header(data)))
    pose = _D7.unpack_from(data, off)
    twist = _D6.unpack_from(data, off + 56 + 288)
    return stamp_of(data), pose, twist


def decode_pose_stamped(data: bytes) -> tuple[int, tuple[float, ...]]:
    """(stamp, px py pz qx qy qz qw) of a PoseStamped."""
    off = _align8(_after_header(data))
    return stamp_of(data), _D7.unpack_from(data, off)


def decode_joint_effort(data: bytes) -> tuple[int, tuple[float, ...]]:
    """(stamp, effort values) of a JointState, skipping names, position and velocity."""
    off = _after_header(data)
    off = (off + 3) & ~3
    (n,) = _U32.unpack_from(data, off)
    off += 4
    for _ in range(n):
        off = _skip_string(data, off)
    for _ in range(2):  # position, velocity
        off = (off + 3) & ~3
        (n,) = _U32.unpack_from(data, off)
        off += 4
        if n:
            off = _align8(off) + 8 * n
    off = (off + 3) & ~3
    (n,) = _U32.unpack_from(data, off)
    off += 4
    if not n:
        return stamp_of(data), ()
    off = _align8(off)
    return stamp_of(data), struct.unpack_from(f"<{n}d", data, off)


def yaw_deg_of(qx: float, qy: float, qz: float, qw: float) -> float:
    """Setpoint yaw in degrees from a PoseStamped orientation (ZYX yaw).

    Exact for yaw 0 (the report's plans); for other yaws the round trip through the
    quaternion may differ from the commander's number in the last bit (see the report).
    """
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)) * _DEG


# -- encoders ---------------------------------------------------------------------------
class _Template:
    """A message's constant bytes plus the absolute offsets of its variable fields."""

    __slots__ = ("raw", "off")

    def __init__(self, layout: cdr.CdrLayout) -> None:
        self.raw = layout.template.tobytes()
        self.off = dict(layout.offsets)

    def new(self, t_ns: int) -> bytearray:
        buf = bytearray(self.raw)
        sec, nsec = divmod(t_ns, _NS)
        _STAMP.pack_into(buf, 4, sec, nsec)
        return buf


class Encoders:
    """Raw-CDR encoders for one vehicle frame (``<ns>/base_link``); one instance per node.

    Every stream of the table has a template (:meth:`encode` packs any of them by slot
    name); the named methods are the hot paths of the five nodes.
    """

    def __init__(self, base_frame: str) -> None:
        self.base_frame = base_frame
        self._templates: dict[str, _Template] = {}
        self._clock = self.template(S.clock)
        self._odom = self.template(S.ground_truth_odom)
        self._rotors = self.template(S.ground_truth_rotors)
        self._motors = self.template(S.motors)
        self._imu = self.template(S.imu)
        self._pose = self.template(S.cmd_position)
        self._vec_world = self.template(S.velocity_setpoint)
        self._vec_body = self.template(S.rate_setpoint)
        assert self.template(S.odom).raw == self._odom.raw
        assert self.template(S.attitude_setpoint).raw == self._vec_world.raw
        o = self._odom.off
        assert o["orientation"] == o["position"] + 24 and o["angular"] == o["linear"] + 24

    def template(self, stream: Stream) -> _Template:
        tpl = self._templates.get(stream.key)
        if tpl is None:
            tpl = self._templates[stream.key] = _Template(cdr_layout(stream, self.base_frame))
        return tpl

    def encode(self, stream: Stream, t_ns: int, **slots: Sequence[float]) -> bytes:
        """Any per-tick stream's message: each keyword a numeric slot of its layout, packed
        as IEEE doubles unchanged (``encode(STREAMS.thrust, t, effort=(thrust,))``)."""
        tpl = self.template(stream)
        buf = tpl.new(t_ns)
        for slot, values in slots.items():
            struct.pack_into(f"<{len(values)}d", buf, tpl.off[slot], *values)
        return bytes(buf)

    def packer(self, stream: Stream, slot: str, width: int = 1) -> Callable[..., bytes]:
        """:meth:`encode` of one ``width``-double slot, prepared once for a hot path:
        ``packer(STREAMS.thrust, "effort")(t_ns, thrust)``."""
        tpl = self.template(stream)
        pack = struct.Struct(f"<{width}d").pack_into
        off = tpl.off[slot]

        def encode(t_ns: int, *values: float) -> bytes:
            buf = tpl.new(t_ns)
            pack(buf, off, *values)
            return bytes(buf)

        return encode

    def clock(self, t_ns: int) -> bytes:
        return bytes(self._clock.new(t_ns))

    def odometry(self, t_ns: int, position: Sequence[float], orientation_wxyz: Sequence[float],
                 linear: Sequence[float], angular: Sequence[float]) -> bytes:
        """nav_msgs/Odometry: pose in ``world``, twist in the body frame, covariances 0."""
        tpl = self._odom
        buf = tpl.new(t_ns)
        w, x, y, z = orientation_wxyz
        _D7.pack_into(buf, tpl.off["position"], position[0], position[1], position[2],
                      x, y, z, w)
        _D6.pack_into(buf, tpl.off["linear"], linear[0], linear[1], linear[2],
                      angular[0], angular[1], angular[2])
        return bytes(buf)

    def rotors(self, t_ns: int, speed: Sequence[float], thrust: Sequence[float]) -> bytes:
        """ground_truth/rotors: velocity = rotor speed rad/s, effort = thrust N."""
        tpl = self._rotors
        buf = tpl.new(t_ns)
        _D4.pack_into(buf, tpl.off["velocity"], *speed)
        _D4.pack_into(buf, tpl.off["effort"], *thrust)
        return bytes(buf)

    def motors(self, t_ns: int, pwm: Sequence[int]) -> bytes:
        """motors: effort = PWM counts (as float64, like the fast path records them)."""
        tpl = self._motors
        buf = tpl.new(t_ns)
        _D4.pack_into(buf, tpl.off["effort"], float(pwm[0]), float(pwm[1]), float(pwm[2]),
                      float(pwm[3]))
        return bytes(buf)

    def imu(self, t_ns: int, orientation_wxyz: Sequence[float],
            angular_velocity: Sequence[float], linear_acceleration: Sequence[float]) -> bytes:
        tpl = self._imu
        buf = tpl.new(t_ns)
        w, x, y, z = orientation_wxyz
        _D4.pack_into(buf, tpl.off["orientation"], x, y, z, w)
        _D3.pack_into(buf, tpl.off["angular_velocity"], *angular_velocity)
        _D3.pack_into(buf, tpl.off["linear_acceleration"], *linear_acceleration)
        return bytes(buf)

    def pose_setpoint(self, t_ns: int, setpoint: Sequence[float]) -> bytes:
        """cmd_position from (x, y, z, yaw_deg), orientation as recording.py builds it."""
        tpl = self._pose
        buf = tpl.new(t_ns)
        w, x, y, z = euler_to_quat(0.0, 0.0, setpoint[3] * _RAD)
        _D7.pack_into(buf, tpl.off["position"], setpoint[0], setpoint[1], setpoint[2],
                      x, y, z, w)
        return bytes(buf)

    def vector_world(self, t_ns: int, v: Sequence[float]) -> bytes:
        tpl = self._vec_world
        buf = tpl.new(t_ns)
        _D3.pack_into(buf, tpl.off["vector"], *v)
        return bytes(buf)

    def vector_body(self, t_ns: int, v: Sequence[float]) -> bytes:
        tpl = self._vec_body
        buf = tpl.new(t_ns)
        _D3.pack_into(buf, tpl.off["vector"], *v)
        return bytes(buf)


def firmware_angles_to_ros(deg: Sequence[float]) -> tuple[float, float, float]:
    """Firmware (roll, legacy pitch, yaw) in deg or deg/s → standard-sign rad (or rad/s).

    The same arithmetic as the fast path's recording (``x · π/180``, pitch negated), so the
    controller/* topics decode to the values the fast path records.
    """
    return (deg[0] * _RAD, -(deg[1] * _RAD), deg[2] * _RAD)


@cache
def encoders(base_frame: str) -> Encoders:
    return Encoders(base_frame)


def dumps(data: dict) -> str:
    """JSON for the status topics (compact, stable key order)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False)
