"""The one CDR array decoder (``cdr.decode_arrays``) reads back what any serialiser wrote.

Inputs come from three serialisers: the project's encoders, rosbags' ``serialize_cdr`` and
rclpy's ``serialize_message`` (what the recorder node receives; it may leave padding bytes
uninitialised). Expected values come from rosbags' per-message deserialiser.
"""

from __future__ import annotations

import numpy as np
import pytest

from crazyflie_sil.bag import RawTopic, cdr
from crazyflie_sil.bag.types import typestore

RNG = np.random.default_rng(11)
N = 40
T_NS = np.concatenate([[0, -1, 2**31 * 10**9 - 1], RNG.integers(0, 10**12, N - 3)])
ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
POSE = "geometry_msgs/msg/PoseStamped"
VECTOR3 = "geometry_msgs/msg/Vector3Stamped"
CLOCK = "rosgraph_msgs/msg/Clock"


def _decode(msgtype: str, msgs: list[bytes]) -> dict[str, np.ndarray]:
    raw = RawTopic.from_list(msgtype, range(len(msgs)), msgs)
    return dict(cdr.decode_arrays(msgtype, raw.buf, raw.offsets, raw.sizes))


def _batches() -> dict[str, np.ndarray]:
    q = RNG.normal(size=(N, 4))
    v = lambda k: RNG.normal(size=(N, k))  # noqa: E731
    return {
        CLOCK: cdr.encode_clock(T_NS),
        ODOMETRY: cdr.encode_odometry(T_NS, "world", "cf1/base_link", position=v(3),
                                      orientation=q, linear=v(3), angular=v(3),
                                      pose_covariance=v(36), twist_covariance=v(36)),
        JOINT_STATE: cdr.encode_joint_state(T_NS, "", ["m1", "m2", "m3"], velocity=v(3),
                                            effort=v(3)),
        IMU: cdr.encode_imu(T_NS, "cf1/imu", orientation=q, angular_velocity=v(3),
                            linear_acceleration=v(3), orientation_covariance=v(9)),
        POSE: cdr.encode_pose_stamped(T_NS, "world", v(3), q),
        VECTOR3: cdr.encode_vector3_stamped(T_NS, "cf1/base_link", v(3)),
    }


def _expected(msgtype: str, m) -> dict[str, list]:
    """The decoder's fields, taken from a rosbags message object."""
    xyz = lambda p: [p.x, p.y, p.z]  # noqa: E731
    xyzw = lambda p: [p.x, p.y, p.z, p.w]  # noqa: E731
    if msgtype == CLOCK:
        return {"stamp": m.clock.sec * 10**9 + m.clock.nanosec}
    out = {"stamp": m.header.stamp.sec * 10**9 + m.header.stamp.nanosec}
    if msgtype == ODOMETRY:
        out |= {"position": xyz(m.pose.pose.position), "orientation": xyzw(m.pose.pose.orientation),
                "pose_covariance": list(m.pose.covariance), "linear": xyz(m.twist.twist.linear),
                "angular": xyz(m.twist.twist.angular),
                "twist_covariance": list(m.twist.covariance)}
    elif msgtype == JOINT_STATE:
        out |= {k: list(getattr(m, k)) for k in ("position", "velocity", "effort")
                if len(getattr(m, k))}
    elif msgtype == IMU:
        for k in ("angular_velocity", "linear_acceleration"):
            out |= {k: xyz(getattr(m, k)), f"{k}_covariance": list(getattr(m, f"{k}_covariance"))}
        out |= {"orientation": xyzw(m.orientation),
                "orientation_covariance": list(m.orientation_covariance)}
    elif msgtype == POSE:
        out |= {"position": xyz(m.pose.position), "orientation": xyzw(m.pose.orientation)}
    elif msgtype == VECTOR3:
        out |= {"vector": xyz(m.vector)}
    return out


def _check(msgtype: str, msgs: list[bytes]) -> None:
    store = typestore()
    cols = _decode(msgtype, msgs)
    want = [_expected(msgtype, store.deserialize_cdr(m, msgtype)) for m in msgs]
    assert set(cols) == set(want[0])
    for name, col in cols.items():
        assert len(col) == len(msgs)
        assert col.tolist() == [w[name] for w in want], name


@pytest.mark.parametrize("msgtype", [CLOCK, ODOMETRY, JOINT_STATE, IMU, POSE, VECTOR3])
def test_every_layout_equals_rosbags(msgtype: str) -> None:
    rows = _batches()[msgtype]
    _check(msgtype, [r.tobytes() for r in rows])
    # rosbags' own serialiser: independent bytes for the same values
    store = typestore()
    again = [store.serialize_cdr(store.deserialize_cdr(r.tobytes(), msgtype), msgtype)
             for r in rows]
    _check(msgtype, [bytes(a) for a in again])


@pytest.mark.parametrize("msgtype", [ODOMETRY, JOINT_STATE, IMU, VECTOR3])
def test_messages_serialised_by_rclpy(msgtype: str) -> None:
    """What the recorder node receives from Fast DDS: rclpy's bytes, padding and all."""
    pytest.importorskip("rclpy")
    import importlib

    from rclpy.serialization import deserialize_message, serialize_message

    pkg, _, name = msgtype.split("/")
    cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    rows = _batches()[msgtype]
    msgs = [serialize_message(deserialize_message(r.tobytes(), cls)) for r in rows]
    _check(msgtype, msgs)


def test_layout_is_the_encoders_own() -> None:
    row = cdr.odometry(5, "world", "cf1", position=[1, 2, 3], orientation=[0, 0, 0, 1],
                       linear=[0, 0, 0], angular=[0, 0, 0])
    assert cdr.layout_args(ODOMETRY, row) == ("world", "cf1")
    assert cdr.layout_of(ODOMETRY, row) is cdr.LAYOUTS[ODOMETRY]("world", "cf1")
    js = cdr.joint_state(1, "f", ["a", "bb"], effort=[1.0, 2.0])
    assert cdr.layout_args(JOINT_STATE, js) == ("f", ("a", "bb"), (0, 0, 2))


def test_strings_that_change_within_a_topic() -> None:
    """Another writer may change a frame id: every layout is found, same-size ones too."""
    a = cdr.vector3_stamped(1, "world", [1.0, 2.0, 3.0])
    b = cdr.vector3_stamped(2, "cf1/base_link", [4.0, 5.0, 6.0])
    c = cdr.vector3_stamped(3, "wxrld", [7.0, 8.0, 9.0])  # same size as a, other bytes
    cols = _decode(VECTOR3, [a, b, c, a])
    assert cols["vector"].tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9], [1, 2, 3]]
    assert cols["stamp"].tolist() == [1, 2, 3, 1]


def test_sequence_lengths_that_change_are_nan_padded() -> None:
    msgs = [cdr.joint_state(1, "", ["m1"], effort=[1.0]),
            cdr.joint_state(2, "", ["m1", "m2"], effort=[2.0, 3.0], velocity=[4.0, 5.0]),
            cdr.joint_state(3, "", [], effort=[])]
    cols = _decode(JOINT_STATE, msgs)
    assert set(cols) == {"stamp", "velocity", "effort"}
    np.testing.assert_array_equal(cols["effort"], [[1, np.nan], [2, 3], [np.nan, np.nan]])
    np.testing.assert_array_equal(cols["velocity"], [[np.nan] * 2, [4, 5], [np.nan] * 2])


def test_trailing_padding_is_accepted_junk_is_not() -> None:
    msg = cdr.vector3_stamped(7, "w", [1.0, 2.0, 3.0])
    cols = _decode(VECTOR3, [msg, msg + b"\x00", msg + b"\x00\x00\x00"])
    assert cols["vector"].tolist() == [[1, 2, 3]] * 3
    with pytest.raises(ValueError, match="Vector3Stamped message 1"):
        _decode(VECTOR3, [msg, msg + bytes(8)])


@pytest.mark.parametrize("bad", [
    lambda m: m[:-4],                       # cut short
    lambda m: b"\x00\x00" + m[2:],          # big-endian encapsulation
    lambda m: m[:12] + b"\xff\x00\x00\x00" + m[16:],  # a string length past the end
    lambda m: m[:18] + b"x" + m[19:],       # frame_id without its NUL
])
def test_malformed_messages_are_clear_errors(bad) -> None:
    msg = cdr.pose_stamped(1, "wo", [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="PoseStamped"):
        _decode(POSE, [bad(msg)])


def test_types_without_a_fixed_layout_are_refused() -> None:
    with pytest.raises(ValueError, match="no array decoder for std_msgs/msg/String"):
        _decode("std_msgs/msg/String", [cdr.encode_string("x")])


def test_fields_decode_on_demand_and_string() -> None:
    rows = _batches()[ODOMETRY]
    raw = RawTopic.from_list(ODOMETRY, range(N), [r.tobytes() for r in rows])
    cols = raw.arrays()
    assert "twist_covariance" in cols and "velocity" not in cols and len(cols) == 7
    assert cols["position"] is cols["position"]  # decoded once
    assert cdr.decode_string(cdr.encode_string("héllo {}")) == "héllo {}"
    assert cdr.decode_string(cdr.encode_string("")) == ""
