"""The run's streams, declared once: topic, message type, rate, producer, consumers, fields.

Why one table: a recorded stream used to be spelled out in nine places (topic names, the
nodes' publishers and subscriptions, the recorder's list, the fast path's packed row and its
column slices, the loader, the synthetic bags). Everything now derives from :data:`STREAMS`:

- :class:`crazyflie_sil.topics.Topics` — the fully qualified names (``Topics("cf1").odom``);
- ``nodes/wire.py`` — the relative names and each stream's CDR template; ``nodes/base.py`` —
  a node's publishers and subscriptions (QoS from ``latched``, the readers a publisher waits
  for from ``consumers``, the writers a subscription waits for from ``producer``);
- ``nodes/recorder.py`` — what the recorder subscribes to, and how many messages the plant's
  end status implies (from ``rate``);
- :data:`TELEMETRY` — the fast path's per-tick record (a numpy structured dtype) whose
  fields are the ``fields`` of every per-tick stream, and ``sim/recording.py``'s encoding of
  whole blocks of it into those streams' messages;
- ``analysis/load.py`` — which topics the report reads and the :class:`Series` each fills.

Adding a recorded per-tick topic is therefore: one :class:`Stream` here, its producer node
filling it, and the fast loop (or kernel) filling its telemetry field.

Only stock message types go on the wire, so every ROS tool reads every topic; the project's
own ``crazyflie_sil/msg/RunRecord`` (``msg_defs/``) exists only in bags. Frames are symbolic
here: ``world``, or ``base`` for the vehicle's ``<ns>/base_link``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from crazyflie_sil.bag import cdr

# -- message types --------------------------------------------------------------------------
CLOCK = "rosgraph_msgs/msg/Clock"
ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
STRING = "std_msgs/msg/String"
RUN_RECORD = "crazyflie_sil/msg/RunRecord"

MOTOR_NAMES = ("m1", "m2", "m3", "m4")
SETPOINT_JOINTS = (
    "timestamp", "position.x", "position.y", "position.z", "velocity.x", "velocity.y",
    "velocity.z", "acceleration.x", "acceleration.y", "acceleration.z", "jerk.x", "jerk.y",
    "jerk.z", "attitude.roll", "attitude.pitch", "attitude.yaw", "attitude_rate.roll",
    "attitude_rate.pitch", "attitude_rate.yaw", "quaternion.x", "quaternion.y",
    "quaternion.z", "quaternion.w", "thrust", "velocity_body", "mode.x", "mode.y", "mode.z",
    "mode.roll", "mode.pitch", "mode.yaw", "mode.quat", "planner.state",
    "commander.priority")
"""The joints of ``controller/setpoint``: ``firmware.stabilizer.setpoint_fields``' keys (a
test keeps them equal), then the planner's state and the commander's priority."""
WORLD_FRAME = "world"
BASE = "base"  # symbolic: the vehicle's <ns>/base_link

# -- rates ------------------------------------------------------------------------------------
TICK = "tick"                    # every plant tick (one message per t_k)
POSITION_TICK = "position tick"  # the 100 Hz position ticks (sim.timing.is_position_tick)
ON_CHANGE = "on change"          # rare JSON state (latched)
START_END = "start+end"          # the run record: once at the start, once at the end

#: roles of the node graph (``SimNode.NODE_NAME``)
ROLES = ("plant", "sensors", "commander", "controller", "recorder")

#: value conversions the fast path applies when a telemetry field becomes a message field
#: (implemented in ``sim/recording.py``; the nodes compute the same per message)
CONVERSIONS = (
    "",                 # copied as is
    "xyzw",             # quaternion w, x, y, z (the project's order) → ROS x, y, z, w
    "firmware_angles",  # firmware (roll, legacy pitch, yaw) deg or deg/s → standard rad(/s)
    "setpoint_xyz",     # commander setpoint (x, y, z, yaw_deg) → position x, y, z
    "setpoint_yaw",     # commander setpoint (x, y, z, yaw_deg) → orientation x, y, z, w
    "specific_force",   # recovered world velocity (+ true attitude, the tick before) → IMU
)


@dataclass(frozen=True)
class Field:
    """One telemetry field and the message field (``slot``) it fills.

    ``name`` is the field of the per-tick record :data:`TELEMETRY` (two streams may read the
    same one: ``odom`` and ``imu`` share the estimate's orientation); ``slot`` is the numeric
    field of the message's CDR layout (``bag.cdr.CdrLayout``); ``width`` is the telemetry
    field's number of values (1 = a scalar); ``convert`` names a :data:`CONVERSIONS` entry.
    """

    name: str
    slot: str
    width: int
    convert: str = ""


@dataclass(frozen=True)
class Stream:
    """One topic of a run."""

    key: str                 # attribute name in Topics and key of STREAMS
    topic: str               # relative to the vehicle namespace, or absolute ("/clock")
    msgtype: str
    rate: str                # TICK, POSITION_TICK, ON_CHANGE, START_END
    producer: str            # the node role that publishes it (the fast loop stands in)
    consumers: tuple[str, ...] = ()  # node roles that read it (the recorder not counted)
    fields: tuple[Field, ...] = ()   # telemetry → message, for TICK / POSITION_TICK streams
    frame: str = ""          # header frame_id: WORLD_FRAME or BASE ("" if no header)
    child_frame: str = ""    # Odometry's child_frame_id
    joints: tuple[str, ...] = ()     # JointState names
    latched: bool = False    # latched QoS (a late joiner gets it) instead of the stream QoS
    recorded: bool = True    # in every bag of a run
    graph_only: bool = False  # only the node graph has it (its bags, not the fast path's)
    plans: str = ""          # "" every plan; "sequence": sequence plans' runs only
    telemetry: bool = True   # a TICK/POSITION_TICK stream's values come from TELEMETRY
    load: tuple[tuple[str, str], ...] = ()  # (message slot or "*", FlightData series name)
    why: str = ""

    def absolute(self, namespace: str) -> str:
        """The fully qualified topic name in ``namespace``."""
        if self.topic.startswith("/"):
            return self.topic
        ns = namespace.strip("/")
        return f"/{ns}/{self.topic}" if ns else f"/{self.topic}"

    def in_plan(self, sequence: bool) -> bool:
        """Whether a run of a waypoint (``sequence`` False) or a sequence plan has it."""
        return not self.plans or (self.plans == "sequence") == sequence

    @property
    def per_tick(self) -> bool:
        """Carried by the per-tick telemetry (TICK or POSITION_TICK, unless ``telemetry`` is
        false: ``commands`` is node-graph plumbing, a sequence plan's ``setpoint`` is
        encoded message by message)."""
        return self.rate in (TICK, POSITION_TICK) and self.telemetry

    def frame_id(self, base_frame: str) -> str:
        return base_frame if self.frame == BASE else self.frame

    def child_frame_id(self, base_frame: str) -> str:
        return base_frame if self.child_frame == BASE else self.child_frame


def _f(name: str, slot: str, width: int, convert: str = "") -> Field:
    return Field(name, slot, width, convert)



_TABLE = (
    Stream("clock", "/clock", CLOCK, TICK, "plant",
           why="simulated time t_k; the plant owns it"),
    Stream("ground_truth_odom", "ground_truth/odom", ODOMETRY, TICK, "plant", ("sensors",),
           (_f("position", "position", 3), _f("quaternion", "orientation", 4, "xyzw"),
            _f("linear", "linear", 3), _f("omega", "angular", 3)),
           WORLD_FRAME, BASE, load=(("*", "truth"),),
           why="the plant's state: pose in world, twist in the body frame"),
    Stream("ground_truth_rotors", "ground_truth/rotors", JOINT_STATE, TICK, "plant", (),
           (_f("rotor_speed", "velocity", 4), _f("rotor_thrust", "effort", 4)),
           BASE, joints=MOTOR_NAMES,
           load=(("velocity", "rotor_speed"), ("effort", "rotor_thrust")),
           why="rotor speed rad/s in velocity, rotor thrust N in effort"),
    Stream("odom", "odom", ODOMETRY, TICK, "sensors", ("controller", "commander"),
           (_f("est_position", "position", 3), _f("est_orientation", "orientation", 4, "xyzw"),
            _f("est_linear", "linear", 3), _f("est_angular", "angular", 3)),
           WORLD_FRAME, BASE, load=(("*", "estimate"),),
           why="the state estimate the firmware flies on"),
    Stream("imu", "imu", IMU, TICK, "sensors", (),
           (_f("est_orientation", "orientation", 4, "xyzw"),
            _f("est_angular", "angular_velocity", 3),
            _f("velocity_world", "linear_acceleration", 3, "specific_force")),
           BASE,
           why="specific force from Δv of the world velocity the sensors recovered (telemetry "
               "field velocity_world) and the true attitude"),
    Stream("cmd_position", "cmd_position", POSE_STAMPED, POSITION_TICK, "commander",
           ("controller", "plant"),
           (_f("setpoint", "position", 4, "setpoint_xyz"),
            _f("setpoint", "orientation", 4, "setpoint_yaw")),
           WORLD_FRAME, load=(("*", "setpoint"),),
           why="the commander's setpoint (x, y, z, yaw_deg); yaw as a quaternion. In a "
               "sequence plan's run the controller publishes it: the position and yaw of "
               "the setpoint the drone's commander handed its controller (whatever its "
               "modes), and nobody but the recorder reads it"),
    Stream("commands", "commands", STRING, POSITION_TICK, "commander", ("controller", "plant"),
           latched=False, recorded=False, graph_only=True, plans="sequence", telemetry=False,
           why="a sequence plan's ground station → drone: JSON {tick, t, commands: [{ms, "
               "plan_t, name, args}]} on every position tick (an empty list most ticks; "
               "the lockstep waits for it), each command a Stabilizer method with cflib's "
               "arguments, due at firmware millisecond ms"),
    Stream("setpoint", "controller/setpoint", JOINT_STATE, POSITION_TICK, "controller", (),
           (_f("setpoint_full", "position", len(SETPOINT_JOINTS)),), WORLD_FRAME,
           joints=SETPOINT_JOINTS, plans="sequence", telemetry=False,
           load=(("position", "setpoint_full"),),
           why="a sequence plan's active setpoint, whole: every setpoint_t field and mode "
               "the firmware's commander handed the controller (firmware units: m, m/s, "
               "deg, deg/s; stab_mode_t 0 disable, 1 absolute, 2 velocity), then the "
               "high-level commander's planner state and the commander's active priority; "
               "one joint per value, in position"),
    Stream("events", "events", STRING, ON_CHANGE, "controller", (), plans="sequence",
           load=(("*", "events"),),
           why="the drone's answer to each command it was sent: JSON {t, plan_t, command, "
               "args, accepted, reason, planner}, logged at the tick it was handled"),
    Stream("velocity_setpoint", "controller/velocity_setpoint", VECTOR3_STAMPED, POSITION_TICK,
           "controller", (), (_f("velocity_setpoint", "vector", 3),), WORLD_FRAME,
           load=(("vector", "velocity_sp"),),
           why="the position loop's output, m/s world"),
    Stream("motors", "motors", JOINT_STATE, TICK, "controller", ("plant",),
           (_f("pwm", "effort", 4),), BASE, joints=MOTOR_NAMES, load=(("effort", "motors"),),
           why="the four PWM counts after power distribution (effort, as float64)"),
    Stream("attitude_setpoint", "controller/attitude_setpoint", VECTOR3_STAMPED, TICK,
           "controller", (), (_f("attitude_setpoint", "vector", 3, "firmware_angles"),),
           WORLD_FRAME, load=(("vector", "attitude_sp"),),
           why="attitudeDesired; telemetry in firmware deg with legacy pitch, the message in "
               "standard rad"),
    Stream("rate_setpoint", "controller/rate_setpoint", VECTOR3_STAMPED, TICK, "controller",
           (), (_f("rate_setpoint", "vector", 3, "firmware_angles"),), BASE,
           load=(("vector", "rate_sp"),),
           why="rateDesired; firmware deg/s with legacy pitch → standard rad/s"),
    Stream("thrust", "controller/thrust", JOINT_STATE, TICK, "controller", (),
           (_f("thrust", "effort", 1),), BASE, joints=("thrust",), load=(("effort", "thrust"),),
           why="control.thrust, the firmware's thrust command before mixing, PWM counts as "
               "float. JointState as for motors: stamped (a header, so it is logged at t_k "
               "like every stream), effort in PWM counts like motors' effort; one joint "
               "named thrust"),
    Stream("flight_status", "flight_status", STRING, ON_CHANGE, "commander", ("plant",),
           latched=True, load=(("*", "status"),),
           why="JSON {status, waypoint, of, t} on every change"),
    Stream("plant_status", "plant/status", STRING, ON_CHANGE, "plant",
           ("sensors", "commander", "controller", "recorder"), latched=True, graph_only=True,
           why="JSON run state: running at t_0, ended with cause, reason and published counts"),
    Stream("flight_result", "flight_result", STRING, ON_CHANGE, "commander", ("recorder",),
           latched=True, graph_only=True,
           why="JSON summary once the flight has ended (the recorder's end RunRecord)"),
    Stream("run_record", "run_record", RUN_RECORD, START_END, "recorder", latched=True,
           load=(("*", "run_record"),),
           why="bag-only: config, seed, version at the start; the result at the end"),
    Stream("ready", "graph/ready", STRING, ON_CHANGE, "plant", latched=True, recorded=False,
           graph_only=True,
           why="start-up handshake of every node (JSON {role, node}); not recorded"),
)


class _Streams:
    """The table by key (``STREAMS.odom`` or ``STREAMS["odom"]``), iterated in order.

    The order is the recording order: topics are registered in it, and within one tick the
    fast path writes its messages in it.
    """

    def __init__(self, table: tuple[Stream, ...]) -> None:
        self._by_key = {s.key: s for s in table}
        if len(self._by_key) != len(table):
            raise ValueError("streams: duplicate key")
        self._table = table

    def __getattr__(self, key: str) -> Stream:
        try:
            return self.__dict__["_by_key"][key]
        except KeyError:
            raise AttributeError(key) from None

    def __getitem__(self, key: str) -> Stream:
        return self._by_key[key]

    def __iter__(self) -> Iterator[Stream]:
        return iter(self._table)

    def __len__(self) -> int:
        return len(self._table)

    def recorded(self, graph: bool, sequence: bool = False) -> tuple[Stream, ...]:
        """What a bag holds: the fast path's (``graph`` False) or the node graph's, for a
        waypoint or a ``sequence`` plan."""
        return tuple(s for s in self._table if s.recorded and (graph or not s.graph_only)
                     and s.in_plan(sequence))

    def per_tick(self) -> tuple[Stream, ...]:
        return tuple(s for s in self._table if s.per_tick)


STREAMS = _Streams(_TABLE)


def _telemetry_dtype() -> np.dtype:
    widths: dict[str, int] = {}
    for s in STREAMS.per_tick():
        for f in s.fields:
            if f.convert not in CONVERSIONS:
                raise ValueError(f"{s.key}.{f.name}: unknown conversion {f.convert!r}")
            if widths.setdefault(f.name, f.width) != f.width:
                raise ValueError(f"telemetry field {f.name}: widths {widths[f.name]} and "
                                 f"{f.width} in two streams")
    fields: list[tuple] = [("k", "<i8"), ("position_tick", "?")]
    fields += [(n, "<f8") if w == 1 else (n, "<f8", (w,)) for n, w in widths.items()]
    return np.dtype(fields, align=True)


TELEMETRY = _telemetry_dtype()
"""One record per plant tick: ``k`` (the tick), ``position_tick`` (True on the 100 Hz
position ticks, the only rows the POSITION_TICK streams take: ``setpoint`` and
``velocity_setpoint`` hold anything, NaN, on the other rows), then every field of every
per-tick stream, in table order, in the units the producer computes them (firmware degrees
and legacy pitch for the controller's setpoints). float64 throughout; aligned (C struct
layout) so a compiled kernel can fill it field by field."""


def telemetry_fields() -> tuple[tuple[str, int], ...]:
    """(name, width) of the float fields of :data:`TELEMETRY`, in order (width 1 = scalar)."""
    out = []
    for name in TELEMETRY.names[2:]:
        shape = TELEMETRY[name].shape
        out.append((name, shape[0] if shape else 1))
    return tuple(out)


def cdr_layout(stream: Stream, base_frame: str) -> cdr.CdrLayout:
    """The CDR layout of ``stream``'s messages (frames, joint names, sequence lengths)."""
    make = cdr.LAYOUTS[stream.msgtype]
    if stream.msgtype == ODOMETRY:
        return make(stream.frame_id(base_frame), stream.child_frame_id(base_frame))
    if stream.msgtype == JOINT_STATE:
        widths = {f.slot: f.width for f in stream.fields}
        counts = tuple(widths.get(slot, 0) for slot in ("position", "velocity", "effort"))
        return make(stream.frame_id(base_frame), stream.joints, counts)
    if stream.frame:
        return make(stream.frame_id(base_frame))
    return make()
