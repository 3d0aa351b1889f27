"""The report's bag loader over the bag layer's reader: its arrays equal rosbags'
per-message decoding, the indexed read equals the scanner fallback and another writer's
layout, truncated files read up to the cut."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.analysis.load import load_bag
from crazyflie_sil.analysis.synthetic import fly_synthetic, plan_a, write_synthetic_bag
from crazyflie_sil.bag import reader
from crazyflie_sil.bag.reader import read_raw


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    f = fly_synthetic(plan_a(), noise_std=0.003, seed=4)
    return write_synthetic_bag(tmp_path_factory.mktemp("load") / "bag", f)


def _all_arrays(d):
    out = {}
    for name in ("truth", "estimate"):
        s = getattr(d, name)
        for f in ("t", "position", "orientation", "linear", "angular"):
            out[f"{name}.{f}"] = getattr(s, f)
    for name in ("setpoint", "motors", "rotor_speed", "rotor_thrust", "velocity_sp",
                 "attitude_sp", "rate_sp"):
        s = getattr(d, name)
        out[f"{name}.t"], out[f"{name}.v"] = s.t, s.v
    return out


def test_decoded_fields_equal_rosbags_deserialisation(bag):
    from crazyflie_sil.bag.types import typestore

    raws, complete, _ = read_raw(bag)
    assert complete
    store = typestore()
    odom = raws["/cf1/ground_truth/odom"]
    cols = odom.arrays()
    for i in (0, 1234, len(odom) - 1):
        m = store.deserialize_cdr(odom.message(i), "nav_msgs/msg/Odometry")
        p, q, lin = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear
        assert cols["position"][i] == pytest.approx([p.x, p.y, p.z], abs=0)
        assert cols["orientation"][i] == pytest.approx([q.x, q.y, q.z, q.w], abs=0)
        assert cols["linear"][i] == pytest.approx([lin.x, lin.y, lin.z], abs=0)
    motors = raws["/cf1/motors"]
    eff = motors.arrays()["effort"]
    m = store.deserialize_cdr(motors.message(500), "sensor_msgs/msg/JointState")
    assert list(m.effort) == eff[500].tolist() and len(m.position) == 0


def test_indexed_fast_path_equals_the_scanner_fallback(bag, monkeypatch):
    fast = load_bag(bag)

    def no_index(*_a, **_k):
        raise reader._Fallback("forced")

    monkeypatch.setattr(reader, "_read_indexed", no_index)
    slow = load_bag(bag)
    a, b = _all_arrays(fast), _all_arrays(slow)
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    assert fast.status == slow.status and fast.run_end == slow.run_end


def test_cut_file_reads_every_complete_chunk(tmp_path, bag):
    src = next(bag.glob("*.mcap"))
    data = src.read_bytes()
    full = load_bag(bag)
    (tmp_path / src.name).write_bytes(data[: len(data) // 2])
    d = load_bag(tmp_path / src.name)  # the .mcap file itself, no metadata.yaml
    assert not d.file_complete and not d.complete_bag
    n = len(d.truth)
    assert 0.3 * len(full.truth) < n < 0.6 * len(full.truth)
    assert np.array_equal(d.truth.position, full.truth.position[:n])
    assert d.run_start is not None and d.run_start["config"]["plan"]["name"] == "A"
    assert any("ends early" in note for note in d.notes)


def test_not_a_bag(tmp_path):
    from crazyflie_sil.errors import ConfigError

    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(ConfigError, match="not a readable MCAP"):
        load_bag(bad)


def test_bag_written_by_rosbags_reads_the_same(tmp_path, monkeypatch):
    """Another writer's layout (rosbags: channels inside chunks) goes through a fallback."""
    import sys

    f = fly_synthetic(plan_a(), duration=3.0, noise_std=0.003)
    ours = load_bag(write_synthetic_bag(tmp_path / "ours", f))
    monkeypatch.setitem(sys.modules, "crazyflie_sil.bag.writer", None)  # → rosbags Writer
    theirs = load_bag(write_synthetic_bag(tmp_path / "theirs", f, end_record=False))
    a, b = _all_arrays(ours), _all_arrays(theirs)
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    assert theirs.run_start == ours.run_start and theirs.run_end is None
