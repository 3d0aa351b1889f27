"""A bag with every recorded type, written in bulk and one by one, reads back exactly.

Read with both rosbags (``AnyReader``) and the MCAP reference reader (``mcap`` +
``mcap_ros2`` decoders, which rebuild types from the schema text alone), and checked against
the file structure itself: metadata.yaml vs MCAP Statistics vs the writer's counts, chunk and
message indexes, time order, sequence numbers.
"""

from __future__ import annotations

import struct
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as Rosbag2Reader

from crazyflie_sil.bag import (
    BagWriter,
    BagWriterError,
    RunRecord,
    UnknownMessageType,
    cdr,
    qos_profile,
    read_bag,
    read_run_records,
    read_topic_arrays,
    type_info,
    typestore,
)

NAMES = ["m1", "m2", "m3", "m4"]
TICK = 2_000_000  # ns
TICKS = 1600  # 3.2 s of flight, ~10k messages
T0 = 1_000_000_000  # runs need not start at zero


class Recorder:
    """Writes through a BagWriter and remembers what each message should be."""

    def __init__(self, writer: BagWriter) -> None:
        self.w = writer
        self.ids: dict[str, int] = {}
        self.types: dict[str, str] = {}
        self.written: list[tuple[int, int, str, bytes]] = []  # (t, write index, topic, raw)

    def add(self, topic: str, msgtype: str, qos: str | None = None) -> None:
        self.ids[topic] = self.w.add_topic(topic, msgtype, qos)
        self.types[topic] = msgtype

    def one(self, topic: str, t: int, raw: bytes) -> None:
        self.w.write(self.ids[topic], t, raw)
        self.written.append((t, len(self.written), topic, raw))

    def many(self, topic: str, t: np.ndarray, rows: np.ndarray) -> None:
        self.w.write_many(self.ids[topic], t, rows)
        for ti, row in zip(t.tolist(), rows, strict=True):
            self.written.append((ti, len(self.written), topic, row.tobytes()))

    def expected_order(self) -> list[tuple[int, int, str, bytes]]:
        return sorted(self.written, key=lambda x: (x[0], x[1]))


RUN_START = RunRecord("start", "0.1.0", "2021.06", "lab4", "A", 42, "posCtlPid:\n  xKp: 2.0\n")
RUN_END = RunRecord(
    "end",
    "0.1.0",
    "2021.06",
    "lab4",
    "A",
    42,
    "posCtlPid:\n  xKp: 2.0\n",
    "status: finished\nflight_time: 3.2\n",
)


def write_run(path: Path, ticks: int = TICKS, flush_every: int = 250, chunk_bytes: int = 64 << 10):
    """A 3.2 s run of the full topic mix; returns (Recorder, closed writer)."""
    rng = np.random.default_rng(1)
    custom = {"seed": "42", "firmware_variant": "2021.06", "profile": "lab4", "plan": "A"}
    w = BagWriter(path, custom_data=custom, chunk_bytes=chunk_bytes)
    rec = Recorder(w)
    rec.add("/clock", "rosgraph_msgs/msg/Clock", qos_profile("best_effort", depth=1))
    rec.add("/cf1/ground_truth/odom", "nav_msgs/msg/Odometry")
    rec.add("/cf1/ground_truth/rotors", "sensor_msgs/msg/JointState")
    rec.add("/cf1/odom", "nav_msgs/msg/Odometry")
    rec.add("/cf1/imu", "sensor_msgs/msg/Imu")
    rec.add("/cf1/motors", "sensor_msgs/msg/JointState")
    rec.add("/cf1/cmd_position", "geometry_msgs/msg/PoseStamped")
    rec.add("/cf1/controller/desired_velocity", "geometry_msgs/msg/Vector3Stamped")
    rec.add("/cf1/flight_status", "std_msgs/msg/String", qos_profile(durability="transient_local"))
    rec.add("/cf1/run", "crazyflie_sil/msg/RunRecord", qos_profile(durability="transient_local"))

    rec.one("/cf1/run", T0, RUN_START.to_cdr())
    rec.one("/cf1/flight_status", T0, cdr.encode_string("idle"))
    statuses = ["takeoff", "waypoint 1", "hold", "waypoint 22", "landing", "landed"]
    for start in range(0, ticks, flush_every):
        k = np.arange(start, min(start + flush_every, ticks))
        t = T0 + k * TICK
        n = len(t)
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        pos, vel, rate = rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
        rec.many("/clock", t, cdr.encode_clock(t))
        rec.many(
            "/cf1/ground_truth/odom",
            t,
            cdr.encode_odometry(
                t,
                frame_id="world",
                child_frame_id="cf1",
                position=pos,
                orientation=q,
                linear=vel,
                angular=rate,
            ),
        )
        rec.many(
            "/cf1/ground_truth/rotors",
            t,
            cdr.encode_joint_state(
                t,
                names=NAMES,
                velocity=rng.uniform(0, 3000, (n, 4)),
                effort=rng.uniform(0, 0.2, (n, 4)),
            ),
        )
        # the recorder-node path: single raw messages, interleaved per tick
        for i in range(n):
            ti = int(t[i])
            rec.one(
                "/cf1/odom",
                ti,
                cdr.odometry(
                    ti,
                    frame_id="world",
                    child_frame_id="cf1",
                    position=pos[i] + 0.01,
                    orientation=q[i],
                    linear=vel[i],
                    angular=rate[i],
                    pose_covariance=np.eye(6).ravel() * 1e-4,
                ),
            )
            if k[i] % 5 == 0:
                rec.one(
                    "/cf1/cmd_position",
                    ti,
                    cdr.pose_stamped(
                        ti, frame_id="world", position=[0, 0, k[i] / 1000], orientation=[0, 0, 0, 1]
                    ),
                )
            if k[i] % 97 == 0:
                rec.one("/cf1/flight_status", ti, cdr.encode_string(statuses[k[i] % 6]))
        rec.many(
            "/cf1/imu",
            t,
            cdr.encode_imu(
                t,
                frame_id="cf1",
                orientation=q,
                angular_velocity=rate,
                linear_acceleration=rng.normal(size=(n, 3)),
            ),
        )
        rec.many(
            "/cf1/motors",
            t,
            cdr.encode_joint_state(t, names=NAMES, effort=rng.uniform(0, 65535, (n, 4))),
        )
        t5 = t[k % 5 == 0]
        rec.many(
            "/cf1/controller/desired_velocity",
            t5,
            cdr.encode_vector3_stamped(t5, frame_id="world", vector=rng.normal(size=(len(t5), 3))),
        )
        w.flush()
    t_end = T0 + (ticks - 1) * TICK
    rec.one("/cf1/run", t_end, RUN_END.to_cdr())
    w.close({"status": "finished"})
    return rec, w


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("bags") / "run1"
    rec, w = write_run(path)
    return path, rec, w


def canon(value: object) -> object:
    """A plain-Python view of a decoded message, the same for rosbags and mcap_ros2 objects."""
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        return [canon(v) for v in list(value)]
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    slots = getattr(value, "__slots__", None) or getattr(value, "__dataclass_fields__", None)
    names = [n for n in (slots or vars(value)) if not n.startswith("_")]
    return {n: canon(getattr(value, n)) for n in names}


def test_counts_agree_everywhere(run) -> None:
    path, rec, w = run
    expected: dict[str, int] = defaultdict(int)
    for _, _, topic, _ in rec.written:
        expected[topic] += 1
    assert 9_000 < len(rec.written) < 12_000
    assert w.counts == dict(expected)

    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "kilted"
    assert info["message_count"] == len(rec.written)
    meta_counts = {
        x["topic_metadata"]["name"]: x["message_count"] for x in info["topics_with_message_count"]
    }
    assert meta_counts == dict(expected)
    times = [t for t, *_ in rec.written]
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert info["duration"]["nanoseconds"] == max(times) - min(times)
    assert info["files"] == [
        {
            "path": info["relative_file_paths"][0],
            "starting_time": info["starting_time"],
            "duration": info["duration"],
            "message_count": info["message_count"],
        }
    ]
    assert (path / info["relative_file_paths"][0]).is_file()
    assert info["custom_data"] == {
        "seed": "42",
        "firmware_variant": "2021.06",
        "profile": "lab4",
        "plan": "A",
        "status": "finished",
    }
    for topic in info["topics_with_message_count"]:
        md = topic["topic_metadata"]
        assert md["serialization_format"] == "cdr"
        assert md["type_description_hash"] == type_info(md["type"]).type_hash
        assert isinstance(md["offered_qos_profiles"], list) and md["offered_qos_profiles"]

    with path.joinpath(info["relative_file_paths"][0]).open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    stats = summary.statistics
    assert stats.message_count == len(rec.written)
    by_topic = {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()}
    assert by_topic == dict(expected)
    assert stats.message_start_time == min(times) and stats.message_end_time == max(times)
    assert stats.chunk_count == len(summary.chunk_indexes) > 10  # 64 KiB chunks
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}


@pytest.mark.slow
def test_rosbags_reader_reads_everything_in_time_order(run) -> None:
    path, rec, _ = run
    with Rosbag2Reader(path) as r:
        assert r.message_count == len(rec.written)
        assert r.ros_distro == "kilted"
        assert r.storage.metadata.custom["seed"] == "42"
        assert {c.topic: c.msgcount for c in r.connections} == {
            t: sum(1 for x in rec.written if x[2] == t) for t in rec.ids
        }

    per_topic: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    for t, _, topic, raw in rec.expected_order():
        per_topic[topic].append((t, raw))
    store = typestore()
    got: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    last = -1
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            assert t >= last
            last = t
            got[conn.topic].append((t, bytes(raw)))
            msg = reader.deserialize(raw, conn.msgtype)  # types rebuilt from the bag's schemas
            assert canon(msg) == canon(store.deserialize_cdr(bytes(raw), conn.msgtype))
    assert got == per_topic


@pytest.mark.slow
def test_mcap_reference_reader_file_order_and_values(run) -> None:
    path, rec, _ = run
    expected = rec.expected_order()
    store = typestore()
    mcap_file = next(path.glob("*.mcap"))
    seqs: dict[str, list[int]] = defaultdict(list)
    with mcap_file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        decoded = list(reader.iter_decoded_messages(log_time_order=False))
    assert len(decoded) == len(expected)
    for (schema, channel, message, obj), (t, _, topic, raw) in zip(decoded, expected, strict=True):
        assert (channel.topic, message.log_time, message.publish_time) == (topic, t, t)
        assert message.data == raw
        assert schema.name == rec.types[topic]
        assert canon(obj) == canon(store.deserialize_cdr(raw, schema.name))
        seqs[topic].append(message.sequence)
    for topic, s in seqs.items():
        assert s == list(range(1, len(s) + 1)), topic


def test_run_record_in_both_readers(run) -> None:
    path, _, _ = run
    records = read_run_records(path)
    assert [r.phase for r in records] == ["start", "end"]
    assert records[1].result_yaml == RUN_END.result_yaml and records[0].seed == 42
    with next(path.glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/cf1/run"])]
    assert [m.phase for m in msgs] == ["start", "end"]
    assert msgs[0].config_yaml == RUN_START.config_yaml and msgs[1].seed == 42


def test_message_and_chunk_indexes_point_at_the_right_records(run) -> None:
    path, _, _ = run
    data = next(path.glob("*.mcap")).read_bytes()
    chunk: Chunk | None = None
    n_indexed = 0
    with next(path.glob("*.mcap")).open("rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                chunk = record
            elif isinstance(record, MessageIndex):
                assert chunk is not None
                last = -1
                for log_time, offset in record.records:
                    op, _, cid, _, t = struct.unpack_from("<BQHIQ", chunk.data, offset)
                    assert (op, cid, t) == (0x05, record.channel_id, log_time)
                    assert log_time >= last
                    last = log_time
                    n_indexed += 1
    with next(path.glob("*.mcap")).open("rb") as f:
        summary = make_reader(f).get_summary()
    assert n_indexed == summary.statistics.message_count
    for ci in summary.chunk_indexes:
        assert data[ci.chunk_start_offset] == 0x06
        (length,) = struct.unpack_from("<Q", data, ci.chunk_start_offset + 1)
        assert length + 9 == ci.chunk_length
        for cid, off in ci.message_index_offsets.items():
            assert data[off] == 0x07 and struct.unpack_from("<H", data, off + 9)[0] == cid


@pytest.mark.slow
def test_read_bag_and_topic_arrays(run) -> None:
    path, rec, _ = run
    items = list(read_bag(path, topics=["/cf1/cmd_position"]))
    assert len(items) == sum(1 for x in rec.written if x[2] == "/cf1/cmd_position")
    assert all(topic == "/cf1/cmd_position" for topic, _, _ in items)
    assert items[-1][2].pose.position.z == pytest.approx((TICKS - 5) / 1000)

    store = typestore()
    for topic in ("/cf1/ground_truth/odom", "/cf1/odom"):  # bulk-written and single-written
        arrays = read_topic_arrays(path, topic)
        raws = [raw for t, _, tp, raw in rec.expected_order() if tp == topic]
        msgs = [store.deserialize_cdr(r, "nav_msgs/msg/Odometry") for r in raws]
        assert arrays["msgtype"] == "nav_msgs/msg/Odometry"
        assert arrays["position"].shape == (len(msgs), 3)
        np.testing.assert_array_equal(
            arrays["position"],
            [
                [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                for m in msgs
            ],
        )
        np.testing.assert_array_equal(
            arrays["velocity"][:, 2], [m.twist.twist.linear.z for m in msgs]
        )
        np.testing.assert_array_equal(
            arrays["orientation"][:, 3], [m.pose.pose.orientation.w for m in msgs]
        )
        np.testing.assert_array_equal(arrays["t"], arrays["stamp"])
        assert np.all(np.diff(arrays["t"]) > 0)

    rotors = read_topic_arrays(path, "/cf1/ground_truth/rotors")
    assert rotors["names"] == NAMES
    assert rotors["velocity"].shape == (TICKS, 4) and rotors["position"].shape == (TICKS, 0)
    motors = read_topic_arrays(path, "/cf1/motors")
    assert motors["effort"].shape == (TICKS, 4) and motors["velocity"].shape == (TICKS, 0)
    vec = read_topic_arrays(path, "/cf1/controller/desired_velocity")
    assert vec["vector"].shape == (TICKS // 5, 3)
    clock = read_topic_arrays(path, "/clock")
    np.testing.assert_array_equal(clock["clock"], clock["t"])
    imu = read_topic_arrays(path, "/cf1/imu")
    assert imu["linear_acceleration"].shape == (TICKS, 3)
    status = read_topic_arrays(path, "/cf1/flight_status")
    assert status["messages"][0].data == "idle"
    with pytest.raises(KeyError, match="/nope"):
        read_topic_arrays(path, "/nope")


def test_topic_arrays_slow_path_equals_fast_path(tmp_path: Path) -> None:
    """Odometry whose frame id changes mid-topic cannot use the fixed layout; same result."""
    w = BagWriter(tmp_path / "b")
    tid = w.add_topic("/o", "nav_msgs/msg/Odometry")
    f = {
        "position": np.arange(9.0).reshape(3, 3),
        "orientation": [0, 0, 0, 1],
        "linear": np.ones((3, 3)),
        "angular": np.zeros((3, 3)),
    }
    w.write_many(
        tid, [1, 2, 3], cdr.encode_odometry([1, 2, 3], frame_id="ab", child_frame_id="c", **f)
    )
    w.write_many(
        tid, [4, 5, 6], cdr.encode_odometry([4, 5, 6], frame_id="xy", child_frame_id="c", **f)
    )
    w.close()
    arrays = read_topic_arrays(tmp_path / "b", "/o")
    np.testing.assert_array_equal(arrays["position"], np.vstack([f["position"]] * 2))
    np.testing.assert_array_equal(arrays["stamp"], [1, 2, 3, 4, 5, 6])


def test_equal_stamps_keep_write_order_across_topics(tmp_path: Path) -> None:
    w = BagWriter(tmp_path / "b", chunk_bytes=100)
    a = w.add_topic("/a", "rosgraph_msgs/msg/Clock")
    b = w.add_topic("/b", "rosgraph_msgs/msg/Clock")
    w.write_many(b, [5, 5, 7], cdr.encode_clock([1, 2, 3]))
    w.write(a, 5, cdr.clock(4))
    w.write_many(a, [3, 7], cdr.encode_clock([5, 6]))
    w.write(b, 3, cdr.clock(7))
    w.close()
    with next((tmp_path / "b").glob("*.mcap")).open("rb") as f:
        order = [
            (c.topic, m.log_time, m.data)
            for _, c, m in make_reader(f).iter_messages(log_time_order=False)
        ]
    want = [
        ("/a", 3, 5),
        ("/b", 3, 7),
        ("/b", 5, 1),
        ("/b", 5, 2),
        ("/a", 5, 4),
        ("/b", 7, 3),
        ("/a", 7, 6),
    ]
    assert order == [(tp, t, cdr.clock(c)) for tp, t, c in want]


def test_close_twice_context_manager_and_misuse(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b") as w:
        tid = w.add_topic("/a", "std_msgs/msg/String")
        assert w.add_topic("/a", "std_msgs/msg/String") == tid  # same topic again: same id
        w.write(tid, 1, cdr.encode_string("x"))
        with pytest.raises(UnknownMessageType, match="nav_msgs/msg/Odometri"):
            w.add_topic("/b", "nav_msgs/msg/Odometri")
        with pytest.raises(UnknownMessageType, match="malformed"):
            w.add_topic("/b", "Odometry")
        with pytest.raises(ValueError, match="already added"):
            w.add_topic("/a", "rosgraph_msgs/msg/Clock")
        with pytest.raises(ValueError, match="fully qualified"):
            w.add_topic("odom", "rosgraph_msgs/msg/Clock")
        with pytest.raises(BagWriterError, match="unknown topic id"):
            w.write(99, 1, b"")
        with pytest.raises(BagWriterError, match="2-D uint8"):
            w.write_many(tid, [1], np.zeros((1, 4), np.float64))
        with pytest.raises(BagWriterError, match="times for"):
            w.write_many(tid, [1, 2], np.zeros((1, 4), np.uint8))
        with pytest.raises(ValueError, match=">= 0"):
            w.write(tid, -5, cdr.encode_string("x"))
    assert w.closed
    w.close()  # harmless
    w.close({"late": "ignored"})
    with pytest.raises(BagWriterError, match="closed"):
        w.write(tid, 2, cdr.encode_string("y"))
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "b")
    assert [m.data for _, _, m in read_bag(tmp_path / "b")] == ["x"]


def test_context_manager_closes_on_error(tmp_path: Path) -> None:
    with pytest.raises(KeyboardInterrupt), BagWriter(tmp_path / "b", {"seed": "1"}) as w:
        tid = w.add_topic("/c", "rosgraph_msgs/msg/Clock")
        w.write_many(tid, [1, 2], cdr.encode_clock([1, 2]))
        raise KeyboardInterrupt
    assert (tmp_path / "b" / "metadata.yaml").exists()
    assert len(list(read_bag(tmp_path / "b"))) == 2


def test_empty_bag_is_readable(tmp_path: Path) -> None:
    BagWriter(tmp_path / "e").close()
    with AnyReader([tmp_path / "e"]) as reader:
        assert reader.message_count == 0
    with next((tmp_path / "e").glob("*.mcap")).open("rb") as f:
        assert list(make_reader(f).iter_messages()) == []


def test_lz4_and_crc_chunks(tmp_path: Path) -> None:
    w = BagWriter(tmp_path / "z", chunk_bytes=4096, compression="lz4", chunk_crc=True)
    tid = w.add_topic("/c", "rosgraph_msgs/msg/Clock")
    t = np.arange(5000, dtype=np.int64)
    w.write_many(tid, t, cdr.encode_clock(t))
    w.close()
    with next((tmp_path / "z").glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert [m.log_time for _, _, m in reader.iter_messages()] == t.tolist()
    with AnyReader([tmp_path / "z"]) as reader:
        assert [ts for _, ts, _ in reader.messages()] == t.tolist()
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "y", compression="bz2")


def test_pending_data_is_bounded(tmp_path: Path) -> None:
    """A writer that is never flushed (recorder path) still writes chunks as it goes."""
    w = BagWriter(tmp_path / "b", chunk_bytes=4096)
    tid = w.add_topic("/c", "rosgraph_msgs/msg/Clock")
    w.max_pending_bytes = 10_000
    start = w.mcap_path.stat().st_size
    for i in range(1000):
        w.write(tid, i, cdr.clock(i))
    w._file.flush()
    assert w.mcap_path.stat().st_size > start + 30_000
    w.close()
    assert [t for _, t, _ in read_bag(tmp_path / "b")] == list(range(1000))
