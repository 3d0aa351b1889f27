"""The nodes' raw-CDR codecs against rclpy's own (de)serialisation, and the fast path's.

Why: the nodes publish and read raw bytes to stay inside the real-time budget; these tests pin
that the bytes are standard CDR every ROS tool decodes, that messages from any other
publisher (other frame ids) decode, and that the values equal what the fast path records.
"""

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from crazyflie_sil.bag import cdr
from crazyflie_sil.model.frames import euler_to_quat
from crazyflie_sil.nodes import wire
from crazyflie_sil.topics import Topics

ENC = wire.Encoders("cf1/base_link")
T = 12_345_678_000  # 12.345678 s


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_topic_names_match_the_core_table():
    t = Topics("cf1")
    rel = {t.clock: wire.CLOCK, t.ground_truth_odom: wire.GT_ODOM,
           t.ground_truth_rotors: wire.GT_ROTORS, t.odom: wire.ODOM, t.imu: wire.IMU,
           t.cmd_position: wire.CMD_POSITION, t.motors: wire.MOTORS,
           t.velocity_setpoint: wire.VELOCITY_SETPOINT,
           t.attitude_setpoint: wire.ATTITUDE_SETPOINT, t.rate_setpoint: wire.RATE_SETPOINT,
           t.flight_status: wire.FLIGHT_STATUS, t.run_record: wire.RUN_RECORD}
    for absolute, relative in rel.items():
        assert absolute == (relative if relative.startswith("/") else f"/cf1/{relative}")


def test_odometry_roundtrip_through_rclpy():
    pos, quat, lin, ang = (1.0, -2.5, 0.3), (0.9, 0.1, -0.2, 0.3), (0.01, 0.2, -3.0), \
        (1e-9, -4.0, 7.5)
    raw = ENC.odometry(T, pos, quat, lin, ang)
    msg = deserialize_message(raw, Odometry)
    assert _stamp(msg) == T
    assert (msg.header.frame_id, msg.child_frame_id) == ("world", "cf1/base_link")
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == pos and (o.w, o.x, o.y, o.z) == quat
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    assert (v.x, v.y, v.z) == lin and (w.x, w.y, w.z) == ang
    assert list(msg.pose.covariance) == [0.0] * 36
    t, pose, twist = wire.decode_odometry(raw)
    assert t == T and pose == (*pos, *quat[1:], quat[0]) and twist == (*lin, *ang)


def test_decoders_read_messages_of_other_publishers():
    """Other frame ids shift every offset: the decoders walk the strings."""
    m = Odometry()
    m.header.stamp.sec, m.header.stamp.nanosec = 3, 4
    m.header.frame_id, m.child_frame_id = "map_with_a_long_name", "x"
    m.pose.pose.position.x, m.pose.pose.orientation.w = 1.5, 1.0
    m.twist.twist.angular.z = -2.0
    t, pose, twist = wire.decode_odometry(serialize_message(m))
    assert t == 3_000_000_004 and pose[0] == 1.5 and pose[6] == 1.0 and twist[5] == -2.0

    j = JointState(name=["a", "bb", "ccc", "dddd"], position=[1.0], velocity=[],
                   effort=[10.0, 20.0, 30.0, 40.0])
    j.header.frame_id = "odd"
    j.header.stamp.sec = 1
    assert wire.decode_joint_effort(serialize_message(j)) == (1_000_000_000,
                                                              (10.0, 20.0, 30.0, 40.0))
    ps = PoseStamped()
    ps.header.frame_id = "w"
    ps.pose.position.y = 2.0
    ps.pose.orientation.w = 1.0
    assert wire.decode_pose_stamped(serialize_message(ps))[1] == (0.0, 2.0, 0.0, 0.0, 0.0,
                                                                  0.0, 1.0)


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, -90.0, 179.0])
def test_setpoint_pose_and_yaw(yaw_deg):
    raw = ENC.pose_setpoint(T, (1.0, 2.0, 0.5, yaw_deg))
    msg = deserialize_message(raw, PoseStamped)
    q = euler_to_quat(0.0, 0.0, math.radians(yaw_deg))
    o = msg.pose.orientation
    assert (msg.pose.position.x, msg.pose.position.y, msg.pose.position.z) == (1.0, 2.0, 0.5)
    assert (o.w, o.x, o.y, o.z) == q
    _, p = wire.decode_pose_stamped(raw)
    yaw = wire.yaw_deg_of(*p[3:])
    assert yaw == pytest.approx(yaw_deg, abs=1e-12)
    if yaw_deg == 0.0:
        assert yaw == 0.0  # exact: the report's plans keep tick-for-tick equality


def test_other_messages_decode_with_rclpy():
    assert deserialize_message(ENC.clock(T), Clock).clock.nanosec == 345_678_000
    js = deserialize_message(ENC.motors(T, (1, 2, 65535, 0)), JointState)
    assert list(js.name) == ["m1", "m2", "m3", "m4"] and list(js.effort) == [1, 2, 65535, 0]
    assert list(js.position) == [] and list(js.velocity) == []
    rot = deserialize_message(ENC.rotors(T, (1.0, 2.0, 3.0, 4.0), (0.1, 0.2, 0.3, 0.4)),
                              JointState)
    assert list(rot.velocity) == [1.0, 2.0, 3.0, 4.0] and list(rot.effort)[3] == 0.4
    imu = deserialize_message(ENC.imu(T, (1.0, 0.0, 0.0, 0.0), (0.1, 0.2, 0.3),
                                      (0.0, 0.0, 9.81)), Imu)
    assert imu.orientation.w == 1.0 and imu.angular_velocity.y == 0.2
    assert imu.linear_acceleration.z == 9.81 and imu.header.frame_id == "cf1/base_link"
    v = deserialize_message(ENC.vector_body(T, (1.0, 2.0, 3.0)), Vector3Stamped)
    assert (v.vector.x, v.header.frame_id) == (1.0, "cf1/base_link")
    assert wire.stamp_of(ENC.clock(T)) == T


def test_same_layout_and_values_as_the_fast_path_encoders():
    """Our single-message encoders and the fast path's batch encoders agree field by field."""
    t = np.array([T])
    pos, quat, lin, ang = (1.0, 2.0, 3.0), (0.5, 0.5, 0.5, 0.5), (4.0, 5.0, 6.0), (7.0, 8.0, 9.0)
    batch = cdr.encode_odometry(t, frame_id="world", child_frame_id="cf1/base_link",
                                position=[pos], orientation=[quat[1:] + quat[:1]],
                                linear=[lin], angular=[ang])[0].tobytes()
    assert wire.decode_odometry(batch) == wire.decode_odometry(ENC.odometry(T, pos, quat, lin,
                                                                            ang))
    assert len(batch) == len(ENC.odometry(T, pos, quat, lin, ang))


def test_firmware_angles_to_ros_matches_the_recording_arithmetic():
    deg = np.array([[10.0, -7.5, 123.456], [-0.1, 0.2, 1e-7]])
    rec = deg * (math.pi / 180.0)
    rec[:, 1] *= -1.0  # what sim/recording.py does, vectorised
    for row, expect in zip(deg, rec, strict=True):
        assert wire.firmware_angles_to_ros(tuple(row)) == tuple(expect)
