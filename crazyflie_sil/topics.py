"""Topic names and types of a run (design.md §4), derived from the stream table.

The table itself — topic, message type, rate, producer, fields — is
:data:`crazyflie_sil.streams.STREAMS`; this module gives its fully qualified names for one
vehicle namespace, for the fast path, the loader and the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

from crazyflie_sil.streams import (
    CLOCK,
    IMU,
    JOINT_STATE,
    MOTOR_NAMES,
    ODOMETRY,
    POSE_STAMPED,
    RUN_RECORD,
    STREAMS,
    STRING,
    VECTOR3_STAMPED,
    WORLD_FRAME,
)

__all__ = ["CLOCK", "IMU", "JOINT_STATE", "MOTOR_NAMES", "ODOMETRY", "POSE_STAMPED",
           "RUN_RECORD", "STRING", "VECTOR3_STAMPED", "WORLD_FRAME", "Topics"]


@dataclass(frozen=True)
class Topics:
    """Fully qualified topic names for one vehicle namespace (``cf1`` by default).

    Every stream's key is an attribute: ``Topics("cf1").odom == "/cf1/odom"``,
    ``.clock == "/clock"``, ``.thrust == "/cf1/controller/thrust"``.
    """

    namespace: str = "cf1"

    def __getattr__(self, key: str) -> str:
        if key.startswith("__"):
            raise AttributeError(key)
        try:
            stream = STREAMS[key]
        except KeyError:
            raise AttributeError(f"no stream {key!r} in crazyflie_sil.streams") from None
        return stream.absolute(self.namespace)

    @property
    def base_frame(self) -> str:
        ns = self.namespace.strip("/")
        return f"{ns}/base_link" if ns else "base_link"

    def all(self, sequence: bool = False) -> dict[str, str]:
        """Every topic of a fast-path bag (of a ``sequence`` plan's run) → its message type,
        in recording order."""
        return {s.absolute(self.namespace): s.msgtype
                for s in STREAMS.recorded(graph=False, sequence=sequence)}
