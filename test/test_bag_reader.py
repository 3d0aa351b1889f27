"""The one bag reader (``bag.reader.read_raw``) returns what independent readers see.

Bags are written by the project's ``BagWriter`` (and by rosbags' writer, for another layout);
the independent readers are ``mcap``'s ``make_reader`` and rosbags' ``AnyReader``. Every
path is checked: the indexed one, the scanner fallback (forced, compressed chunks, cut
files, channels inside chunks) and rosbags for sqlite3 bags; and the package reads all of
them without ``mcap`` installed.
"""

from __future__ import annotations

import struct
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from crazyflie_sil.bag import BagWriter, RunRecord, cdr, reader
from crazyflie_sil.bag.reader import read_bag, read_raw, read_run_records, read_topic_arrays
from crazyflie_sil.errors import ConfigError

REPO = Path(__file__).resolve().parents[1]
TICK = 2_000_000
TICKS = 1200
START = RunRecord("start", "0.1.0", "2026.08", "lab4", "A", 3, "plan: {name: A}")


def _write(path: Path, **kw) -> Path:
    """Four topics at two rates, an empty one, a run record; flushed in several chunks."""
    w = BagWriter(path, chunk_bytes=16 << 10, **kw)
    ids = {t: w.add_topic(t, m) for t, m in (
        ("/clock", "rosgraph_msgs/msg/Clock"), ("/cf1/odom", "nav_msgs/msg/Odometry"),
        ("/cf1/motors", "sensor_msgs/msg/JointState"), ("/cf1/status", "std_msgs/msg/String"),
        ("/cf1/empty", "geometry_msgs/msg/PoseStamped"),
        ("/cf1/run_record", "crazyflie_sil/msg/RunRecord"))}
    w.write(ids["/cf1/run_record"], 0, START.to_cdr())
    rng = np.random.default_rng(5)
    for k in range(0, TICKS, 100):
        t = (k + np.arange(100)) * TICK
        w.write_many(ids["/clock"], t, cdr.encode_clock(t))
        w.write_many(ids["/cf1/odom"], t, cdr.encode_odometry(
            t, "world", "cf1", position=rng.normal(size=(100, 3)), orientation=[0, 0, 0, 1],
            linear=rng.normal(size=(100, 3)), angular=np.zeros(3)))
        w.write_many(ids["/cf1/motors"], t[::5], cdr.encode_joint_state(
            t[::5], "", ["m1", "m2"], effort=rng.uniform(0, 6e4, (20, 2))))
        w.write(ids["/cf1/status"], int(t[0]), cdr.encode_string(f"tick {k}"))
        w.flush()
    w.close()
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    return _write(tmp_path_factory.mktemp("reader") / "bag")


def _mcap_messages(file: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic (log_time, data) in log-time order, file order for equal times."""
    out = defaultdict(list)
    with file.open("rb") as f:
        for _, ch, m in make_reader(f).iter_messages(log_time_order=False):
            out[ch.topic].append((m.log_time, m.data))
    return {k: sorted(v, key=lambda x: x[0]) for k, v in out.items()}  # sort is stable


def _ours(topics) -> dict[str, list[tuple[int, bytes]]]:
    return {k: list(zip(v.t_ns.tolist(), v.messages(), strict=True))
            for k, v in topics.items() if len(v)}


def test_indexed_read_equals_mcap_reader(bag: Path) -> None:
    topics, complete, notes = read_raw(bag)
    assert complete and notes == []
    assert _ours(topics) == _mcap_messages(next(bag.glob("*.mcap")))
    assert topics["/cf1/odom"].msgtype == "nav_msgs/msg/Odometry"
    assert "float64[36] covariance" in topics["/cf1/odom"].msgdef  # the stored schema
    assert len(topics["/cf1/empty"]) == 0  # declared, never written
    only, _, _ = read_raw(bag, keep=lambda t: t.endswith("/motors"))
    assert list(only) == ["/cf1/motors"]


def test_scanner_fallback_equals_indexed_read(bag: Path, monkeypatch) -> None:
    fast, _, _ = read_raw(bag)

    def no_index(*_a, **_k):
        raise reader._Fallback("forced")

    monkeypatch.setattr(reader, "_read_indexed", no_index)
    slow, complete, _ = read_raw(bag)
    assert complete and _ours(slow) == _ours(fast)
    assert {k: v.msgtype for k, v in slow.items()} == {k: v.msgtype for k, v in fast.items()}


def test_compressed_chunks(tmp_path: Path) -> None:
    path = _write(tmp_path / "z", compression="lz4", chunk_crc=True)
    topics, complete, _ = read_raw(path)
    assert complete and _ours(topics) == _mcap_messages(next(path.glob("*.mcap")))


def test_cut_file_reads_every_complete_chunk(bag: Path, tmp_path: Path) -> None:
    src = next(bag.glob("*.mcap"))
    data = src.read_bytes()
    cut = tmp_path / src.name
    cut.write_bytes(data[: len(data) * 2 // 3])
    full = _ours(read_raw(bag)[0])
    topics, complete, notes = read_raw(cut)
    assert not complete and len(notes) == 1 and "ends early" in notes[0]
    got = _ours(topics)
    assert 0.4 * len(full["/clock"]) < len(got["/clock"]) < len(full["/clock"])
    for topic, msgs in got.items():
        assert msgs == full[topic][: len(msgs)], topic
    odom = read_topic_arrays(cut, "/cf1/odom")  # the array views work on it too
    assert len(odom["t"]) == len(got["/cf1/odom"])
    assert [r.phase for r in read_run_records(cut)] == ["start"]


def _records(data: bytes) -> list[tuple[int, int]]:
    """(opcode, start) of each MCAP record."""
    out, pos = [], 8
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        out.append((op, pos))
        pos += 9 + length
    return out


def test_bag_written_by_rosbags(tmp_path: Path) -> None:
    """rosbags' MCAP writer puts Schema/Channel records inside chunks and in the summary
    only, not before them in the data section: the scanner's case, closed or cut."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from crazyflie_sil.bag.types import type_info

    path = tmp_path / "rb"
    t = np.arange(300, dtype=np.int64) * TICK
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        info = type_info("nav_msgs/msg/Odometry")
        conn = w.add_connection("/cf1/odom", info.msgtype, msgdef=info.msgdef,
                                rihs01=info.type_hash)
        pos = np.outer(t, [1, 2, 3]) * 1e-9
        rows = cdr.encode_odometry(t, "world", "cf1", position=pos,
                                   orientation=[0, 0, 0, 1], linear=np.zeros(3),
                                   angular=np.zeros(3))
        for ti, row in zip(t.tolist(), rows, strict=True):
            w.write(conn, ti, row.tobytes())
    topics, complete, _ = read_raw(path)
    with AnyReader([path]) as r:
        want = [(ts, bytes(raw)) for _, ts, raw in r.messages()]
    assert complete and _ours(topics) == {"/cf1/odom": want}
    np.testing.assert_array_equal(read_topic_arrays(path, "/cf1/odom")["position"], pos)

    data = next(path.glob("*.mcap")).read_bytes()
    ops = _records(data)
    assert [op for op, _ in ops].count(0x04) == 1  # the one Channel record is in the summary
    cut = next(start for op, start in ops if op == 0x0C)  # after the chunk, before Metadata
    (tmp_path / "cut.mcap").write_bytes(data[:cut])
    topics, complete, _ = read_raw(tmp_path / "cut.mcap")
    assert not complete and _ours(topics) == {"/cf1/odom": want}


def test_sqlite3_bag_goes_through_rosbags(tmp_path: Path) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from crazyflie_sil.bag.types import type_info

    path = tmp_path / "sq"
    with Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3) as w:
        info = type_info("rosgraph_msgs/msg/Clock")
        conn = w.add_connection("/clock", info.msgtype, msgdef=info.msgdef,
                                rihs01=info.type_hash)
        for ti in (3, 1, 2):
            w.write(conn, ti, cdr.clock(ti * 10))
    assert not list(path.glob("*.mcap"))
    clock = read_topic_arrays(path, "/clock")
    assert clock["t"].tolist() == [1, 2, 3] and clock["clock"].tolist() == [10, 20, 30]


def test_typed_views(bag: Path) -> None:
    items = list(read_bag(bag, topics=["/cf1/status", "/cf1/motors"]))
    assert [t for _, t, _ in items] == sorted(t for _, t, _ in items)
    status = [m.data for topic, _, m in items if topic == "/cf1/status"]
    assert status == [f"tick {k}" for k in range(0, TICKS, 100)]
    motors = read_topic_arrays(bag, "/cf1/motors")
    assert motors["names"] == ["m1", "m2"] and motors["position"].shape == (TICKS // 5, 0)
    records = read_run_records(bag)
    assert [(r.phase, r.seed, r.config_yaml) for r in records] == [("start", 3, START.config_yaml)]
    with pytest.raises(KeyError, match=r"'/nope' not in bag .*/cf1/odom"):
        read_topic_arrays(bag, "/nope")


def test_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"definitely not an mcap file")
    with pytest.raises(ConfigError, match="not a readable MCAP file"):
        read_raw(tmp_path / "x.mcap")
    (tmp_path / "d").mkdir()
    with pytest.raises(ConfigError, match="not a bag") as err:
        read_raw(tmp_path / "d", arg="--compare")
    assert err.value.field == "--compare"


def test_reads_without_mcap_installed(bag: Path, tmp_path: Path) -> None:
    """The runtime package does not import mcap / mcap_ros2 (test-only dependencies)."""
    src = next(bag.glob("*.mcap"))
    cut = tmp_path / src.name
    cut.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    code = f"""
import sys
sys.modules["mcap"] = sys.modules["mcap_ros2"] = None  # import mcap → ImportError
from crazyflie_sil.bag.reader import read_raw, read_bag, read_topic_arrays
from crazyflie_sil.analysis.load import load_bag
import crazyflie_sil.cli
for path in ({str(bag)!r}, {str(cut)!r}):
    topics, complete, _ = read_raw(path)
    assert len(read_topic_arrays(path, "/cf1/odom")["position"]) == len(topics["/cf1/odom"])
    assert sum(1 for _ in read_bag(path, ["/cf1/status"])) == len(topics["/cf1/status"])
    print(complete, len(topics["/clock"]))
assert not any(m == "mcap" or m.startswith(("mcap.", "mcap_ros2")) for m in sys.modules
               if sys.modules[m] is not None)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO, check=False)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split()
    assert lines[0] == "True" and lines[2] == "False" and 0 < int(lines[3]) < int(lines[1])
