"""Topic names and types of a run (design.md §4), in one place for the nodes and the fast path.

Only stock message types go on the wire, so every ROS tool reads every topic; the
project's own ``crazyflie_sil/msg/RunRecord`` (``msg_defs/``) exists only in bags.
"""

from __future__ import annotations

from dataclasses import dataclass

CLOCK = "rosgraph_msgs/msg/Clock"
ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
STRING = "std_msgs/msg/String"
RUN_RECORD = "crazyflie_sil/msg/RunRecord"

MOTOR_NAMES = ("m1", "m2", "m3", "m4")
WORLD_FRAME = "world"


@dataclass(frozen=True)
class Topics:
    """Fully qualified topic names for one vehicle namespace (``cf1`` by default)."""

    namespace: str = "cf1"

    def _ns(self, name: str) -> str:
        ns = self.namespace.strip("/")
        return f"/{ns}/{name}" if ns else f"/{name}"

    @property
    def base_frame(self) -> str:
        ns = self.namespace.strip("/")
        return f"{ns}/base_link" if ns else "base_link"

    clock = "/clock"

    @property
    def ground_truth_odom(self) -> str:
        return self._ns("ground_truth/odom")

    @property
    def ground_truth_rotors(self) -> str:
        return self._ns("ground_truth/rotors")

    @property
    def odom(self) -> str:
        return self._ns("odom")

    @property
    def imu(self) -> str:
        return self._ns("imu")

    @property
    def cmd_position(self) -> str:
        return self._ns("cmd_position")

    @property
    def motors(self) -> str:
        return self._ns("motors")

    @property
    def velocity_setpoint(self) -> str:
        return self._ns("controller/velocity_setpoint")

    @property
    def attitude_setpoint(self) -> str:
        return self._ns("controller/attitude_setpoint")

    @property
    def rate_setpoint(self) -> str:
        return self._ns("controller/rate_setpoint")

    @property
    def flight_status(self) -> str:
        return self._ns("flight_status")

    @property
    def run_record(self) -> str:
        return self._ns("run_record")

    def all(self) -> dict[str, str]:
        """Every recorded topic → its message type, in recording order."""
        return {
            self.clock: CLOCK,
            self.ground_truth_odom: ODOMETRY,
            self.ground_truth_rotors: JOINT_STATE,
            self.odom: ODOMETRY,
            self.imu: IMU,
            self.cmd_position: POSE_STAMPED,
            self.motors: JOINT_STATE,
            self.velocity_setpoint: VECTOR3_STAMPED,
            self.attitude_setpoint: VECTOR3_STAMPED,
            self.rate_setpoint: VECTOR3_STAMPED,
            self.flight_status: STRING,
            self.run_record: RUN_RECORD,
        }
