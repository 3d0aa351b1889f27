"""The ``sensors`` node: ground truth → noisy estimate, wrapping
:class:`crazyflie_sil.sensing.estimator.Sensors`.

For each tick it needs the three ground-truth messages of that stamp (``ground_truth/odom``
for position, attitude and body rates; ``ground_truth/twist`` for the world velocity;
``ground_truth/accel`` for the IMU's specific force), calls ``Sensors.measure`` and
``Sensors.imu`` exactly once — the noise stream advances one row per tick, so a duplicate or
a skipped tick would shift every later sample — and answers with ``odom`` and ``imu`` of the
same stamp.
"""

import sys
import time
from typing import Any

from geometry_msgs.msg import AccelStamped, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu

from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import HOUSEKEEPING_PERIOD_S, SimNode, main_for
from crazyflie_sil.nodes.params import declare, declare_common, declare_seed, declare_sensing
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.sim.timing import stamp_ns


class SensorsNode(SimNode):
    """Sensors node: the estimator stand-in (report Table 3 noise, seeded)."""

    NODE_NAME = "sensors"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        self.record, self.with_commander, self.timeout_s = declare_common(self)
        noise = declare_sensing(self)
        seed = declare_seed(self)
        dt = declare(self, "vehicle.dt", 0.002, "plant tick, s", lo=1e-6, hi=1.0)
        gravity = declare(self, "vehicle.gravity", 9.81, "gravity, m/s^2", lo=0.0, hi=100.0)
        self.sensors = Sensors(noise, seed, dt, gravity)
        self.dt_ns = stamp_ns(1, dt)
        r = self.record
        self.pub_odom = self.stream_publisher(Odometry, wire.ODOM,
                                              2 if self.with_commander else 1, r)
        self.pub_imu = self.stream_publisher(Imu, wire.IMU, 0, r)
        self.stream_subscription(Odometry, wire.GT_ODOM, self._on_odom)
        self.stream_subscription(TwistStamped, wire.GT_TWIST, self._on_twist)
        self.stream_subscription(AccelStamped, wire.GT_ACCEL, self._on_accel)
        self.subscribe_plant_status()
        self.announce_ready()
        self.gt_topic = self.resolve_topic_name(wire.GT_ODOM)
        self.last = -1  # last tick processed
        self._k = -1  # tick of the partial inputs below
        self._odom: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        self._vel: tuple[float, ...] | None = None
        self._acc: tuple[float, ...] | None = None
        self._last_input = time.monotonic()
        self._started = False
        self.steady_timer(HOUSEKEEPING_PERIOD_S * 5, self._housekeeping)

    def _tick_of(self, t: int) -> int | None:
        k, rem = divmod(t, self.dt_ns)
        if rem or k <= self.last:
            return None  # processed already (a re-sent t_0) or off the tick grid
        if k != self._k:
            self._k = k
            self._odom = self._vel = self._acc = None
        return k

    def _on_odom(self, data: bytes) -> None:
        t, pose, twist = wire.decode_odometry(data)
        if self._tick_of(t) is not None:
            self._odom = (pose, twist)
            self._try()

    def _on_twist(self, data: bytes) -> None:
        t, v = wire.decode_vector_pair(data)
        if self._tick_of(t) is not None:
            self._vel = v
            self._try()

    def _on_accel(self, data: bytes) -> None:
        t, a = wire.decode_vector_pair(data)
        if self._tick_of(t) is not None:
            self._acc = a
            self._try()

    def _try(self) -> None:
        if self._odom is None or self._vel is None or self._acc is None:
            return
        if not self.gate_open():
            return  # readers not matched yet: the plant re-sends t_0
        pose, twist = self._odom
        v, a = self._vel, self._acc
        k = self._k
        quat = (pose[6], pose[3], pose[4], pose[5])
        est = self.sensors.measure((pose[0], pose[1], pose[2]), (v[0], v[1], v[2]), quat,
                                   (twist[3], twist[4], twist[5]))
        imu = self.sensors.imu(est, quat, (a[0], a[1], a[2]))
        t = k * self.dt_ns
        enc = self.enc
        self.pub_imu.send(enc.imu(t, imu.orientation, imu.angular_velocity,
                                        imu.linear_acceleration))
        self.pub_odom.send(enc.odometry(t, est.position, est.orientation, est.linear,
                                              est.angular))
        self.last = k
        self._odom = self._vel = self._acc = None
        self._last_input = time.monotonic()
        self._started = True

    def _housekeeping(self) -> None:
        if not self._started and self._odom is not None:
            self._try()  # inputs held back by the start gate
        if (self._started and self.run_end is None
                and time.monotonic() - self._last_input > 2 * self.timeout_s + 1.0):
            self.fail(f"no {self.gt_topic} after t={self.last * self.dt_ns * 1e-9:.3f} s "
                      f"for {2 * self.timeout_s + 1.0:g} s (wall clock): is the plant gone?")


def main(argv: list[str] | None = None) -> int:
    """Entry point ``sensors = crazyflie_sil.nodes.sensors:main``."""
    return main_for(SensorsNode, argv)


if __name__ == "__main__":
    sys.exit(main())
