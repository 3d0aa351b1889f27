"""Same config + seed ⇒ identical bag contents; a different seed ⇒ different noise."""

from __future__ import annotations

import numpy as np

from crazyflie_sil.bag.reader import read_topic_arrays
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import FlightPlan, Waypoint
from crazyflie_sil.sim.fast import run_fast

SHORT = FlightPlan("short", (Waypoint((0.0, 0.0, 0.5), 0.5),), timeout=8.0,
                   gains={"posCtlPid.xKp": 2.2})


def _run(tmp_path, name, seed):
    cfg = load_config("lab4", None, seed, None, SHORT.gains)
    out = tmp_path / name
    result = run_fast(cfg, SHORT, out)
    return result, out


def _stream(bag, topic):
    arrays = read_topic_arrays(bag, topic)
    return {k: v for k, v in arrays.items() if isinstance(v, np.ndarray)}


def test_same_seed_identical_bags_different_seed_differs(tmp_path):
    r1, b1 = _run(tmp_path, "a", 5)
    r2, b2 = _run(tmp_path, "b", 5)
    r3, b3 = _run(tmp_path, "c", 6)
    assert r1.status == r2.status == "complete"
    assert r1.to_dict() | {"bag": None} == r2.to_dict() | {"bag": None}
    for topic in ("/cf1/ground_truth/odom", "/cf1/odom", "/cf1/motors"):
        s1, s2, s3 = _stream(b1, topic), _stream(b2, topic), _stream(b3, topic)
        assert s1.keys() == s2.keys() and s1
        for key in s1:
            assert np.array_equal(s1[key], s2[key]), (topic, key)
        n = min(len(s1["t"]), len(s3["t"]))
        assert any(not np.array_equal(s1[k][:n], s3[k][:n]) for k in s1 if k != "t"), topic
