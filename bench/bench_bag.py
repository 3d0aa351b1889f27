"""Benchmark: cost per recorded message on the fast path (encode, write_many, flush).

Why: the fast path must run ≥100× real time while recording every message, i.e. ~450,000
messages per wall second all told; this shows what the bag part takes of that budget.

The mix is a 60 s flight at the 2 ms tick: 7 topics at 500 Hz (/clock, ground-truth odom and
rotors, estimate odom, imu, motors, controller rates) and 3 at 100 Hz (cmd_position, desired
velocity and attitude), flushed every 0.5 s of sim time as the fast path does.

    python bench/bench_bag.py [--dir DIR] [--seconds 60] [--repeat 3]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from crazyflie_sil.bag import BagWriter, cdr

TICK_NS = 2_000_000
FLUSH_TICKS = 250  # 0.5 s of sim time
NAMES = ["m1", "m2", "m3", "m4"]

TOPICS_500HZ = [
    ("/clock", "rosgraph_msgs/msg/Clock"),
    ("/cf1/ground_truth/odom", "nav_msgs/msg/Odometry"),
    ("/cf1/ground_truth/rotors", "sensor_msgs/msg/JointState"),
    ("/cf1/odom", "nav_msgs/msg/Odometry"),
    ("/cf1/imu", "sensor_msgs/msg/Imu"),
    ("/cf1/motors", "sensor_msgs/msg/JointState"),
    ("/cf1/controller/desired_rates", "geometry_msgs/msg/Vector3Stamped"),
]
TOPICS_100HZ = [
    ("/cf1/cmd_position", "geometry_msgs/msg/PoseStamped"),
    ("/cf1/controller/desired_velocity", "geometry_msgs/msg/Vector3Stamped"),
    ("/cf1/controller/desired_attitude", "geometry_msgs/msg/Vector3Stamped"),
]


def make_inputs(t: np.ndarray, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Per-tick state of one flush window (what the simulation keeps in its arrays)."""
    n = len(t)
    q = rng.normal(size=(n, 4))
    return {
        "q": q / np.linalg.norm(q, axis=1, keepdims=True),
        "p": rng.normal(size=(n, 3)),
        "v": rng.normal(size=(n, 3)),
        "w": rng.normal(size=(n, 3)),
        "rpm": rng.uniform(0, 3e3, (n, 4)),
        "thrust": rng.uniform(0, 0.2, (n, 4)),
        "pwm": rng.uniform(0, 65535, (n, 4)),
    }


def encode_window(t: np.ndarray, x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """All rows of one flush window, as the fast path builds them from its arrays."""
    q, p, v, w = x["q"], x["p"], x["v"], x["w"]
    t5 = t[::5]
    odom = {"frame_id": "world", "child_frame_id": "cf1", "orientation": q}
    return {
        "/clock": cdr.encode_clock(t),
        "/cf1/ground_truth/odom": cdr.encode_odometry(t, position=p, linear=v, angular=w, **odom),
        "/cf1/ground_truth/rotors": cdr.encode_joint_state(
            t, names=NAMES, velocity=x["rpm"], effort=x["thrust"]
        ),
        "/cf1/odom": cdr.encode_odometry(
            t, position=p, linear=v, angular=w, pose_covariance=np.eye(6).ravel(), **odom
        ),
        "/cf1/imu": cdr.encode_imu(
            t, frame_id="cf1", orientation=q, angular_velocity=w, linear_acceleration=v
        ),
        "/cf1/motors": cdr.encode_joint_state(t, names=NAMES, effort=x["pwm"]),
        "/cf1/controller/desired_rates": cdr.encode_vector3_stamped(t, frame_id="cf1", vector=w),
        "/cf1/cmd_position": cdr.encode_pose_stamped(
            t5, frame_id="world", position=p[::5], orientation=q[::5]
        ),
        "/cf1/controller/desired_velocity": cdr.encode_vector3_stamped(
            t5, frame_id="world", vector=v[::5]
        ),
        "/cf1/controller/desired_attitude": cdr.encode_vector3_stamped(
            t5, frame_id="world", vector=w[::5]
        ),
    }


def run_once(directory: Path, seconds: float) -> dict[str, float]:
    """One recorded flight; returns per-message medians (µs) and totals."""
    rng = np.random.default_rng(0)
    ticks = int(seconds * 1e9 / TICK_NS)
    path = Path(tempfile.mkdtemp(dir=directory)) / "bag"
    w = BagWriter(path, {"seed": "0"})
    ids = {name: w.add_topic(name, msgtype) for name, msgtype in TOPICS_500HZ + TOPICS_100HZ}
    encode_us, write_us, total_msgs, wall = [], [], 0, 0.0
    for start in range(0, ticks, FLUSH_TICKS):
        t = (start + np.arange(min(FLUSH_TICKS, ticks - start), dtype=np.int64)) * TICK_NS
        inputs = make_inputs(t, rng)  # not timed: the simulation's own work
        t0 = time.perf_counter()
        rows = encode_window(t, inputs)
        t1 = time.perf_counter()
        n = 0
        for name, r in rows.items():
            w.write_many(ids[name], t if len(r) == len(t) else t[::5], r)
            n += len(r)
        w.flush()
        t2 = time.perf_counter()
        encode_us.append((t1 - t0) / n * 1e6)
        write_us.append((t2 - t1) / n * 1e6)
        total_msgs += n
        wall += t2 - t0
    t_close = time.perf_counter()
    w.close()
    close_s = time.perf_counter() - t_close
    wall += close_s
    size = w.mcap_path.stat().st_size
    shutil.rmtree(path.parent)
    return {
        "encode_us": statistics.median(encode_us),
        "write_us": statistics.median(write_us),
        "messages": total_msgs,
        "wall_s": wall,
        "close_s": close_s,
        "mb": size / 1e6,
    }


def bench_odometry_encoding(batch: int, repeat: int = 50) -> float:
    """Median µs per message for encode_odometry of one batch."""
    rng = np.random.default_rng(1)
    t = np.arange(batch, dtype=np.int64) * TICK_NS
    p, v, w = rng.normal(size=(batch, 3)), rng.normal(size=(batch, 3)), rng.normal(size=(batch, 3))
    q = rng.normal(size=(batch, 4))
    cov = np.eye(6).ravel()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        cdr.encode_odometry(
            t,
            frame_id="world",
            child_frame_id="cf1",
            position=p,
            orientation=q,
            linear=v,
            angular=w,
            pose_covariance=cov,
            twist_covariance=cov,
        )
        times.append((time.perf_counter() - t0) / batch * 1e6)
    return statistics.median(times)


def bench_bulk_write(directory: Path, repeat: int = 5) -> float:
    """Median µs per message of write_many + flush alone: 3 odometry topics and /clock, 5000
    pre-encoded messages each. Vectorised it is ≈0.5 µs; a Python loop per message creeping
    into write_many/flush would cost ≥ 3 µs (this was a timed test; timings live here)."""
    t = np.arange(5000, dtype=np.int64) * TICK_NS
    odom = cdr.encode_odometry(t, frame_id="world", child_frame_id="cf1", position=np.zeros(3),
                               orientation=[0, 0, 0, 1], linear=np.zeros(3),
                               angular=np.zeros(3))
    clock = cdr.encode_clock(t)
    times = []
    for _ in range(repeat):
        path = Path(tempfile.mkdtemp(dir=directory)) / "bag"
        w = BagWriter(path)
        ids = [w.add_topic(f"/o{i}", "nav_msgs/msg/Odometry") for i in range(3)]
        c = w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        t0 = time.perf_counter()
        for i in ids:
            w.write_many(i, t, odom)
        w.write_many(c, t, clock)
        w.flush()
        times.append((time.perf_counter() - t0) / (4 * len(t)) * 1e6)
        w.close()
        shutil.rmtree(path.parent)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=None, help="where to write (default: temp dir)")
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated flight length")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    directory = args.dir or Path(tempfile.gettempdir())
    directory.mkdir(parents=True, exist_ok=True)

    runs = [run_once(directory, args.seconds) for _ in range(args.repeat)]
    best = min(runs, key=lambda r: r["write_us"])
    n = best["messages"]
    print(f"{args.seconds:g} s flight, {n} messages, {best['mb']:.1f} MB bag, in {directory}")
    print(
        f"  write_many+flush : median {statistics.median(r['write_us'] for r in runs):.3f} "
        f"us/msg (runs: {', '.join(format(r['write_us'], '.3f') for r in runs)})"
    )
    print(
        f"  encode (all mix) : median {statistics.median(r['encode_us'] for r in runs):.3f} us/msg"
    )
    wall = statistics.median(r["wall_s"] for r in runs)
    print(
        f"  encode+write run : {wall:.2f} s wall incl. close "
        f"({wall / n * 1e6:.3f} us/msg; recording alone runs {args.seconds / wall:.0f}x real time)"
    )
    print(f"  bulk write_many  : 4 x 5000 messages: median {bench_bulk_write(directory):.3f} "
          f"us/msg (a per-message Python loop would be >= 3)")
    for batch in (250, 30_000):
        print(f"  encode_odometry  : batch {batch:>6}: {bench_odometry_encoding(batch):.3f} us/msg")


if __name__ == "__main__":
    main()
