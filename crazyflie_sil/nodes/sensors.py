"""The ``sensors`` node: ground truth → noisy estimate, wrapping
:class:`crazyflie_sil.sensing.estimator.Sensors`.

For each tick's ``ground_truth/odom`` it calls ``Sensors.measure`` and ``Sensors.imu``
exactly once — the noise stream advances one row per tick, so a duplicate or a skipped tick
would shift every later sample — and answers with ``odom`` and ``imu`` of the same stamp.
"""

import sys
from typing import Any

from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import HOUSEKEEPING_PERIOD_S, SimNode, main_for
from crazyflie_sil.nodes.params import (
    declare,
    declare_common,
    declare_seed,
    declare_sensing,
    declare_timing,
)
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.streams import STREAMS


class SensorsNode(SimNode):
    """Sensors node: the estimator stand-in (report Table 3 noise, seeded)."""

    NODE_NAME = "sensors"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        self.record, self.with_commander, self.timeout_s = declare_common(self)
        noise = declare_sensing(self)
        seed = declare_seed(self)
        self.timing = declare_timing(self)
        dt = self.timing.dt
        gravity = declare(self, "vehicle.gravity", 9.81, "gravity, m/s^2", lo=0.0, hi=100.0)
        self.sensors = Sensors(noise, seed, dt, gravity)
        self.dt_ns = self.timing.dt_ns
        self.pub_odom = self.publisher_for(STREAMS.odom)
        self.pub_imu = self.publisher_for(STREAMS.imu)
        self.subscription_for(STREAMS.ground_truth_odom, self._on_odom)
        self.subscribe_plant_status()
        self.announce_ready()
        self.gt_topic = self.resolve_topic_name(wire.GT_ODOM)
        self.last = -1  # last tick processed
        self._held: tuple[int, tuple[float, ...], tuple[float, ...]] | None = None
        self.steady_timer(HOUSEKEEPING_PERIOD_S * 5, self._housekeeping)

    def _on_odom(self, data: bytes) -> None:
        t, pose, twist = wire.decode_odometry(data)
        k, rem = divmod(t, self.dt_ns)
        if rem or k <= self.last:
            return  # processed already (a re-sent t_0) or off the tick grid
        self._held = (k, pose, twist)
        self._try()

    def _try(self) -> None:
        if self._held is None or not self.may_run():
            return  # readers not matched, or the run not seen yet: the plant re-sends t_0
        k, pose, twist = self._held
        quat = (pose[6], pose[3], pose[4], pose[5])
        sensors = self.sensors
        est = sensors.measure((pose[0], pose[1], pose[2]), quat, (twist[0], twist[1], twist[2]),
                              (twist[3], twist[4], twist[5]))
        imu = sensors.imu(est, quat)
        t = k * self.dt_ns
        enc = self.enc
        self.pub_imu.send(enc.imu(t, imu.orientation, imu.angular_velocity,
                                  imu.linear_acceleration))
        self.pub_odom.send(enc.odometry(t, est.position, est.orientation, est.linear,
                                        est.angular))
        self.last = k
        self._held = None
        self.note_input()  # the first: a plant started after this one refuses to run

    def on_run_seen(self) -> None:
        self._try()

    def _housekeeping(self) -> None:
        if not self._started and self._held is not None:
            self._try()  # inputs held back by the start gate
        limit = self.input_overdue()
        if limit is not None:
            self.fail(f"no {self.gt_topic} after t={self.last * self.dt_ns * 1e-9:.3f} s "
                      f"for {limit:g} s (wall clock): is the plant gone?")


def main(argv: list[str] | None = None) -> int:
    """Entry point ``sensors = crazyflie_sil.nodes.sensors:main``."""
    return main_for(SensorsNode, argv)


if __name__ == "__main__":
    sys.exit(main())
