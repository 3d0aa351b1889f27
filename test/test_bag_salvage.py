"""A bag whose writer died (file cut mid-chunk, or a SIGKILLed process) is recovered.

Contract (design §6): after SIGKILL at most about the last flush interval is lost; salvage
keeps every complete chunk and rebuilds summary, footer and metadata.yaml.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from crazyflie_sil.bag import BagWriter, RunRecord, cdr, read_run_records, salvage
from crazyflie_sil.bag.salvage import SalvageError, scan_mcap

REPO = Path(__file__).resolve().parents[1]
TICK = 2_000_000


def _write_flushes(w: BagWriter, ids: dict[str, int], start: int, ticks: int) -> None:
    t = (start + np.arange(ticks)) * TICK
    q = np.tile([0.0, 0.0, 0.0, 1.0], (ticks, 1))
    pos = np.column_stack([t / 1e9, np.zeros(ticks), np.ones(ticks)])
    w.write_many(ids["/clock"], t, cdr.encode_clock(t))
    w.write_many(
        ids["/cf1/odom"],
        t,
        cdr.encode_odometry(
            t,
            frame_id="world",
            child_frame_id="cf1",
            position=pos,
            orientation=q,
            linear=pos,
            angular=pos,
        ),
    )
    w.write_many(
        ids["/cf1/motors"], t, cdr.encode_joint_state(t, names=["m1"], effort=t[:, None] / 1e6)
    )
    w.write(ids["/cf1/status"], int(t[0]), cdr.encode_string(f"tick {start}"))


def _open(path: Path, chunk_bytes: int = 8 << 10) -> tuple[BagWriter, dict[str, int]]:
    w = BagWriter(path, {"seed": "9", "plan": "B"}, chunk_bytes=chunk_bytes)
    ids = {
        "/clock": w.add_topic("/clock", "rosgraph_msgs/msg/Clock"),
        "/cf1/odom": w.add_topic("/cf1/odom", "nav_msgs/msg/Odometry"),
        "/cf1/motors": w.add_topic("/cf1/motors", "sensor_msgs/msg/JointState"),
        "/cf1/status": w.add_topic("/cf1/status", "std_msgs/msg/String"),
        "/cf1/run": w.add_topic("/cf1/run", "crazyflie_sil/msg/RunRecord"),
    }
    w.write(
        ids["/cf1/run"], 0, RunRecord("start", "0.1.0", "2026.08", "sysid", "B", 9, "a: 1").to_cdr()
    )
    return w, ids


def _read_all(path: Path) -> list[tuple[str, int, bytes]]:
    with AnyReader([path]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize("cut_extra", [0, 40, 3000])
def test_truncated_file_keeps_every_flushed_chunk(tmp_path: Path, cut_extra: int) -> None:
    """Copy the file without its tail, cut at / just after / well inside the next flush."""
    w, ids = _open(tmp_path / "full")
    snapshots = []
    for k in range(6):
        _write_flushes(w, ids, k * 100, 100)
        w.flush()
        snapshots.append((w._file.position, dict(w.counts)))
    _write_flushes(w, ids, 600, 100)
    w.flush()
    src = next((tmp_path / "full").glob("*.mcap"))
    data = src.read_bytes()
    w.close()

    pos, counts = snapshots[3]
    cut = pos + cut_extra
    assert cut < snapshots[4][0]
    # 3000 bytes into the next flush still lies inside its first 8 KiB chunk
    bag = tmp_path / "killed"
    bag.mkdir()
    (bag / src.name).write_bytes(data[:cut])
    with pytest.raises(Exception):  # noqa: B017 - unreadable as it is
        _read_all(bag)

    report = salvage(bag)
    assert not report.intact
    assert report.counts == counts
    assert report.messages == sum(counts.values())
    assert report.dropped_bytes == cut_extra
    assert (bag / (src.name + ".damaged")).stat().st_size == cut

    full = _read_all(tmp_path / "full")
    got = _read_all(bag)
    assert got == full[: len(got)]  # the same messages, in the same order, byte for byte
    with AnyReader([bag]) as reader:
        assert reader.message_count == sum(counts.values())
    with next(bag.glob("*.mcap")).open("rb") as f:
        stats = make_reader(f).get_summary().statistics
    assert stats.message_count == sum(counts.values())
    meta = (bag / "metadata.yaml").read_text()
    assert "salvaged: 'true'" in meta and "seed: '9'" in meta and "plan: B" in meta
    assert [r.phase for r in read_run_records(bag)] == ["start"]

    again = salvage(bag)  # now complete: left alone
    assert again.intact and again.counts == counts


def test_sigkilled_writer_process(tmp_path: Path) -> None:
    """A real process killed with SIGKILL after some flushes and some unflushed writes."""
    bag = tmp_path / "proc"
    child = textwrap.dedent(
        f"""
        import json, sys, time
        sys.path.insert(0, {str(REPO)!r})
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from pathlib import Path
        from test_bag_salvage import _open, _write_flushes
        w, ids = _open(Path({str(bag)!r}))
        for k in range(5):
            _write_flushes(w, ids, k * 250, 250)
            w.flush()
        flushed = dict(w.counts)
        _write_flushes(w, ids, 5 * 250, 200)  # pending only: lost by design
        print(json.dumps(flushed), flush=True)
        time.sleep(60)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", child], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        line = proc.stdout.readline()
        assert line, proc.stderr.read()
        flushed = json.loads(line)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()

    scan = scan_mcap(next(bag.glob("*.mcap")))
    assert not scan.complete and scan.custom_data == {"seed": "9", "plan": "B"}
    report = salvage(bag)
    assert report.counts == flushed
    assert report.dropped_bytes == 0  # every flush ended on a complete chunk
    topics = [topic for topic, _, _ in _read_all(bag)]
    assert topics.count("/cf1/odom") == flushed["/cf1/odom"] == 1250


def test_salvage_to_other_directory_and_intact_bag(tmp_path: Path) -> None:
    w, ids = _open(tmp_path / "ok")
    _write_flushes(w, ids, 0, 50)
    w.close()
    before = {p.name: p.read_bytes() for p in (tmp_path / "ok").iterdir()}
    report = salvage(tmp_path / "ok")
    assert report.intact and report.counts == w.counts
    assert {p.name: p.read_bytes() for p in (tmp_path / "ok").iterdir()} == before

    copy = salvage(tmp_path / "ok", output=tmp_path / "copy")  # forced rebuild elsewhere
    assert not copy.intact and copy.counts == w.counts and copy.problem == ""
    assert _read_all(tmp_path / "copy") == _read_all(tmp_path / "ok")
    assert {p.name: p.read_bytes() for p in (tmp_path / "ok").iterdir()} == before


def test_not_an_mcap_file(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"definitely not mcap")
    with pytest.raises(SalvageError, match="magic"):
        salvage(tmp_path / "x.mcap")
    with pytest.raises(SalvageError):
        salvage(tmp_path / "missing")
