"""The vectorised CDR encoders produce messages that real decoders read back exactly.

Two independent decoders: rosbags (pure Python, what analysis uses) and rclpy's
``deserialize_message`` with the real generated ROS types (what every ROS tool uses). Values
are compared after decoding, never raw bytes (rclpy leaves padding bytes uninitialised).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.bag import cdr
from crazyflie_sil.bag.runrecord import (
    RUN_RECORD_MSG,
    RunRecord,
    decode_run_record,
    encode_run_record,
)
from crazyflie_sil.bag.types import UnknownMessageType, type_info, typestore

REPO = Path(__file__).resolve().parents[1]
N = 64
RNG = np.random.default_rng(7)
# include 0, a negative time (sec < 0, nanosec > 0) and a large one
T_NS = np.concatenate([[0, -1, 1_999_999_999, 2**31 * 10**9 - 1], RNG.integers(0, 10**12, N - 4)])


def _rows_ok(rows: np.ndarray, n: int = N) -> None:
    assert rows.dtype == np.uint8 and rows.ndim == 2 and rows.shape[0] == n
    assert (rows[:, :4] == np.frombuffer(cdr.ENCAPSULATION_HEADER, np.uint8)).all()


def _stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _rclpy():
    pytest.importorskip("rclpy")
    from rclpy.serialization import deserialize_message

    return deserialize_message


# --------------------------------------------------------------------------------------
# per type: build a batch, decode every row with both decoders


def test_clock() -> None:
    rows = cdr.encode_clock(T_NS)
    _rows_ok(rows)
    assert rows.shape[1] == 12
    store = typestore()
    for t, row in zip(T_NS, rows, strict=True):
        msg = store.deserialize_cdr(row.tobytes(), "rosgraph_msgs/msg/Clock")
        assert _stamp_ns(msg.clock) == t
        assert 0 <= msg.clock.nanosec < 10**9
    deser = _rclpy()
    from rosgraph_msgs.msg import Clock

    for t, row in zip(T_NS, rows, strict=True):
        assert _stamp_ns(deser(row.tobytes(), Clock).clock) == t


def _odom_inputs(n: int = N) -> dict:
    q = RNG.normal(size=(n, 4))
    return {
        "position": RNG.normal(size=(n, 3)),
        "orientation": q / np.linalg.norm(q, axis=1, keepdims=True),
        "linear": RNG.normal(size=(n, 3)),
        "angular": RNG.normal(size=(n, 3)),
        "pose_covariance": RNG.normal(size=(n, 36)),
        "twist_covariance": np.arange(36.0),  # constant for all rows
    }


@pytest.mark.parametrize("frame", [("world", "cf1"), ("", ""), ("odom_frame_x", "a")])
def test_odometry(frame: tuple[str, str]) -> None:
    f = _odom_inputs()
    rows = cdr.encode_odometry(T_NS, frame_id=frame[0], child_frame_id=frame[1], **f)
    _rows_ok(rows)
    store = typestore()
    for i, row in enumerate(rows):
        m = store.deserialize_cdr(row.tobytes(), "nav_msgs/msg/Odometry")
        assert _stamp_ns(m.header.stamp) == T_NS[i]
        assert (m.header.frame_id, m.child_frame_id) == frame
        p, q = m.pose.pose.position, m.pose.pose.orientation
        assert [p.x, p.y, p.z] == f["position"][i].tolist()
        assert [q.x, q.y, q.z, q.w] == f["orientation"][i].tolist()
        v, w = m.twist.twist.linear, m.twist.twist.angular
        assert [v.x, v.y, v.z] == f["linear"][i].tolist()
        assert [w.x, w.y, w.z] == f["angular"][i].tolist()
        assert m.pose.covariance.tolist() == f["pose_covariance"][i].tolist()
        assert m.twist.covariance.tolist() == f["twist_covariance"].tolist()

    deser = _rclpy()
    from nav_msgs.msg import Odometry

    for i, row in enumerate(rows):
        m = deser(row.tobytes(), Odometry)
        assert _stamp_ns(m.header.stamp) == T_NS[i]
        assert (m.header.frame_id, m.child_frame_id) == frame
        p, q = m.pose.pose.position, m.pose.pose.orientation
        assert [p.x, p.y, p.z] == f["position"][i].tolist()
        assert [q.x, q.y, q.z, q.w] == f["orientation"][i].tolist()
        v, w = m.twist.twist.linear, m.twist.twist.angular
        assert [v.x, v.y, v.z] == f["linear"][i].tolist()
        assert [w.x, w.y, w.z] == f["angular"][i].tolist()
        assert np.asarray(m.pose.covariance).tolist() == f["pose_covariance"][i].tolist()
        assert np.asarray(m.twist.covariance).tolist() == f["twist_covariance"].tolist()


def test_odometry_default_covariance_is_zero() -> None:
    f = _odom_inputs(3)
    del f["pose_covariance"], f["twist_covariance"]
    rows = cdr.encode_odometry(T_NS[:3], frame_id="world", child_frame_id="cf1", **f)
    m = typestore().deserialize_cdr(rows[2].tobytes(), "nav_msgs/msg/Odometry")
    assert not m.pose.covariance.any() and not m.twist.covariance.any()


@pytest.mark.parametrize(
    "present",
    [
        ("velocity", "effort"),  # ground_truth/rotors
        ("effort",),  # motors (PWM)
        ("position", "velocity", "effort"),
        (),
    ],
)
def test_joint_state(present: tuple[str, ...]) -> None:
    names = ["m1", "m2", "m3", "m4"]
    values = {k: RNG.normal(size=(N, 4)) for k in present}
    rows = cdr.encode_joint_state(T_NS, names=names, frame_id="cf1", **values)
    _rows_ok(rows)
    store = typestore()
    deser = _rclpy()
    from sensor_msgs.msg import JointState

    for i, row in enumerate(rows):
        for m in (
            store.deserialize_cdr(row.tobytes(), "sensor_msgs/msg/JointState"),
            deser(row.tobytes(), JointState),
        ):
            assert _stamp_ns(m.header.stamp) == T_NS[i]
            assert m.header.frame_id == "cf1"
            assert list(m.name) == names
            for field in ("position", "velocity", "effort"):
                got = np.asarray(getattr(m, field), dtype=float).tolist()
                want = values[field][i].tolist() if field in values else []
                assert got == want, field


def test_joint_state_odd_name_lengths_align() -> None:
    """Names of length 1..5 move the float64 data across every alignment case."""
    names = ["a", "bb", "ccc", "dddd", "eeeee"]
    eff = RNG.normal(size=(4, 5))
    rows = cdr.encode_joint_state(T_NS[:4], names=names, frame_id="xyz", effort=eff)
    deser = _rclpy()
    from sensor_msgs.msg import JointState

    for i, row in enumerate(rows):
        m = deser(row.tobytes(), JointState)
        assert list(m.name) == names
        assert np.asarray(m.effort).tolist() == eff[i].tolist()
        assert len(m.position) == 0 and len(m.velocity) == 0


def test_joint_state_single_joint() -> None:
    eff = RNG.normal(size=(N, 1))
    rows = cdr.encode_joint_state(T_NS, names=["m1"], effort=eff)
    for i, row in enumerate(rows):
        m = typestore().deserialize_cdr(row.tobytes(), "sensor_msgs/msg/JointState")
        assert m.effort.tolist() == eff[i].tolist()


def test_imu() -> None:
    q = RNG.normal(size=(N, 4))
    av, la = RNG.normal(size=(N, 3)), RNG.normal(size=(N, 3))
    oc = np.full(9, -1.0)  # REP-145 "no orientation"
    ac, lc = RNG.normal(size=(N, 9)), np.eye(3).ravel() * 0.01
    rows = cdr.encode_imu(
        T_NS,
        frame_id="cf1/imu",
        orientation=q,
        angular_velocity=av,
        linear_acceleration=la,
        orientation_covariance=oc,
        angular_velocity_covariance=ac,
        linear_acceleration_covariance=lc,
    )
    _rows_ok(rows)
    store = typestore()
    deser = _rclpy()
    from sensor_msgs.msg import Imu

    for i, row in enumerate(rows):
        for m in (
            store.deserialize_cdr(row.tobytes(), "sensor_msgs/msg/Imu"),
            deser(row.tobytes(), Imu),
        ):
            assert _stamp_ns(m.header.stamp) == T_NS[i]
            assert m.header.frame_id == "cf1/imu"
            o = m.orientation
            assert [o.x, o.y, o.z, o.w] == q[i].tolist()
            a, b = m.angular_velocity, m.linear_acceleration
            assert [a.x, a.y, a.z] == av[i].tolist()
            assert [b.x, b.y, b.z] == la[i].tolist()
            assert np.asarray(m.orientation_covariance).tolist() == oc.tolist()
            assert np.asarray(m.angular_velocity_covariance).tolist() == ac[i].tolist()
            assert np.asarray(m.linear_acceleration_covariance).tolist() == lc.tolist()


def test_pose_stamped_and_vector3_stamped() -> None:
    p, q, v = RNG.normal(size=(N, 3)), RNG.normal(size=(N, 4)), RNG.normal(size=(N, 3))
    poses = cdr.encode_pose_stamped(T_NS, frame_id="world", position=p, orientation=q)
    vecs = cdr.encode_vector3_stamped(T_NS, frame_id="cf1", vector=v)
    _rows_ok(poses)
    _rows_ok(vecs)
    store = typestore()
    deser = _rclpy()
    from geometry_msgs.msg import PoseStamped, Vector3Stamped

    for i in range(N):
        for m in (
            store.deserialize_cdr(poses[i].tobytes(), "geometry_msgs/msg/PoseStamped"),
            deser(poses[i].tobytes(), PoseStamped),
        ):
            assert _stamp_ns(m.header.stamp) == T_NS[i] and m.header.frame_id == "world"
            pp, qq = m.pose.position, m.pose.orientation
            assert [pp.x, pp.y, pp.z] == p[i].tolist()
            assert [qq.x, qq.y, qq.z, qq.w] == q[i].tolist()
        for m in (
            store.deserialize_cdr(vecs[i].tobytes(), "geometry_msgs/msg/Vector3Stamped"),
            deser(vecs[i].tobytes(), Vector3Stamped),
        ):
            assert _stamp_ns(m.header.stamp) == T_NS[i] and m.header.frame_id == "cf1"
            assert [m.vector.x, m.vector.y, m.vector.z] == v[i].tolist()


@pytest.mark.parametrize("text", ["", "a", "flying", "landed ✓ ünïcode", "x" * 1001])
def test_string(text: str) -> None:
    raw = cdr.encode_string(text)
    assert typestore().deserialize_cdr(raw, "std_msgs/msg/String").data == text
    deser = _rclpy()
    from std_msgs.msg import String

    assert deser(raw, String).data == text


def test_single_message_wrappers_equal_batch_rows() -> None:
    f = {k: v[0] for k, v in _odom_inputs(1).items()}
    batch = cdr.encode_odometry(T_NS[:1], frame_id="w", child_frame_id="c", **f)
    assert cdr.odometry(int(T_NS[0]), frame_id="w", child_frame_id="c", **f) == batch[0].tobytes()
    assert cdr.clock(5) == cdr.encode_clock([5])[0].tobytes()
    js = cdr.joint_state(3, names=["m1"], effort=[7.0])
    m = typestore().deserialize_cdr(js, "sensor_msgs/msg/JointState")
    assert m.effort.tolist() == [7.0] and m.velocity.size == 0
    imu = cdr.imu(
        1,
        frame_id="i",
        orientation=[0, 0, 0, 1],
        angular_velocity=[1, 2, 3],
        linear_acceleration=[4, 5, 6],
    )
    assert typestore().deserialize_cdr(imu, "sensor_msgs/msg/Imu").linear_acceleration.z == 6
    ps = cdr.pose_stamped(1, frame_id="w", position=[1, 2, 3], orientation=[0, 0, 0, 1])
    assert typestore().deserialize_cdr(ps, "geometry_msgs/msg/PoseStamped").pose.position.y == 2
    v3 = cdr.vector3_stamped(1, frame_id="w", vector=[1, 2, 3])
    assert typestore().deserialize_cdr(v3, "geometry_msgs/msg/Vector3Stamped").vector.z == 3


def test_empty_batches() -> None:
    assert cdr.encode_clock(np.zeros(0, np.int64)).shape == (0, 12)
    f = {k: np.zeros((0, np.shape(v)[-1])) for k, v in _odom_inputs(1).items()}
    assert cdr.encode_odometry([], frame_id="w", child_frame_id="c", **f).shape[0] == 0
    assert cdr.encode_joint_state([], names=["m1"], effort=np.zeros((0, 1))).shape[0] == 0


def test_bad_inputs_are_clear_errors() -> None:
    with pytest.raises(ValueError, match="position"):
        cdr.encode_pose_stamped(
            [1, 2], frame_id="w", position=np.zeros((2, 4)), orientation=np.zeros((2, 4))
        )
    with pytest.raises(ValueError, match="NUL"):
        cdr.encode_string("a\x00b")
    with pytest.raises(ValueError, match="int32"):
        cdr.encode_clock([2**31 * 10**9])
    with pytest.raises(ValueError, match="effort"):
        cdr.encode_joint_state([1, 2, 3], names=["m1"], effort=np.zeros((2, 1)))


# --------------------------------------------------------------------------------------
# RunRecord and type knowledge


def test_run_record_definition_matches_msg_defs_file() -> None:
    assert (REPO / "msg_defs" / "RunRecord.msg").read_text(encoding="utf-8") == RUN_RECORD_MSG


def test_run_record_roundtrip() -> None:
    rec = RunRecord(
        phase="end",
        package_version="0.1.0",
        firmware_variant="2021.06",
        profile="lab4",
        plan="A",
        seed=4_000_000_000,
        config_yaml="vehicle:\n  mass: 0.0286\nfirmware:\n  posCtlPid.xKp: 2.0\n",
        result_yaml="status: finished\nflight_time: 12.5\n",
    )
    raw = rec.to_cdr()
    assert decode_run_record(raw) == rec
    m = typestore().deserialize_cdr(raw, "crazyflie_sil/msg/RunRecord")
    assert (m.phase, m.seed, m.config_yaml, m.result_yaml) == (
        rec.phase,
        rec.seed,
        rec.config_yaml,
        rec.result_yaml,
    )
    # rosbags' own serializer agrees on the byte layout (no padding junk on either side)
    assert typestore().serialize_cdr(m, "crazyflie_sil/msg/RunRecord").tobytes() == raw
    with pytest.raises(ValueError, match="phase"):
        encode_run_record("middle", "", "", "", "", 0, "")
    with pytest.raises(ValueError, match="seed"):
        encode_run_record("start", "", "", "", "", -1, "")


STOCK = [
    "rosgraph_msgs/msg/Clock",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/Imu",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/Vector3Stamped",
    "std_msgs/msg/String",
]


@pytest.mark.parametrize("msgtype", STOCK)
def test_type_hash_matches_installed_ros_packages(msgtype: str) -> None:
    """The RIHS01 hashes written to bags equal the ones rosidl generated for the wheels."""
    import sys

    pkg, _, name = msgtype.split("/")
    candidates = [Path(p) / "share" / pkg / "msg" / f"{name}.json" for p in (sys.prefix,)]
    found = [c for c in candidates if c.exists()]
    if not found:
        pytest.skip(f"{pkg} type description not installed")
    desc = json.loads(found[0].read_text())
    want = next(h["hash_string"] for h in desc["type_hashes"] if h["type_name"] == msgtype)
    assert type_info(msgtype).type_hash == want


def test_unknown_type_is_a_clear_error() -> None:
    with pytest.raises(UnknownMessageType, match="malformed"):
        type_info("nav_msgs/Odometry")
    with pytest.raises(UnknownMessageType, match="unknown message type 'nav_msgs/msg/Odom'"):
        type_info("nav_msgs/msg/Odom")


def test_positional_strings_form() -> None:
    """Strings may be positional (t, frame_id[, child_frame_id | names]); shapes stay keywords."""
    t = T_NS[:2]
    store = typestore()
    odom = cdr.encode_odometry(
        t,
        "world",
        "cf1",
        position=np.ones(3),
        orientation=[0, 0, 0, 1],
        linear=np.zeros(3),
        angular=np.zeros(3),
    )
    assert store.deserialize_cdr(odom[1].tobytes(), "nav_msgs/msg/Odometry").child_frame_id == "cf1"
    js = cdr.encode_joint_state(t, "cf1", ["m1", "m2"], effort=np.ones((2, 2)))
    assert list(store.deserialize_cdr(js[0].tobytes(), "sensor_msgs/msg/JointState").name) == [
        "m1",
        "m2",
    ]
    pose = cdr.encode_pose_stamped(t, "world", np.ones((2, 3)), [0, 0, 0, 1])
    assert (
        store.deserialize_cdr(pose[0].tobytes(), "geometry_msgs/msg/PoseStamped").pose.orientation.w
        == 1
    )
    vec = cdr.encode_vector3_stamped(t, "world", [[1, 2, 3], [4, 5, 6]])
    assert store.deserialize_cdr(vec[1].tobytes(), "geometry_msgs/msg/Vector3Stamped").vector.x == 4
    imu = cdr.encode_imu(
        t,
        "cf1",
        orientation=[0, 0, 0, 1],
        angular_velocity=np.zeros(3),
        linear_acceleration=[0, 0, 9.81],
    )
    assert store.deserialize_cdr(imu[0].tobytes(), "sensor_msgs/msg/Imu").header.frame_id == "cf1"
    with pytest.raises(TypeError):
        cdr.encode_odometry(t, "world", "cf1", np.ones(3))  # numeric fields are keyword-only
    assert cdr.encode_run_record is encode_run_record
