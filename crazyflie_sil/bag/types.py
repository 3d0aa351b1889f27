"""Message type knowledge for the bag code, without ROS: definitions, hashes, the typestore.

Why rosbags' typestore: a rosbag2 bag must carry, per topic, the full ``ros2msg`` definition
text (schema) and the RIHS01 type-description hash. rosbags ships the Kilted definitions and
computes RIHS01 hashes identical to the ones rosidl generates (checked in the tests against
the installed message packages), so the writer needs neither rclpy nor the ament index.
The project's own bag-only type, ``crazyflie_sil/msg/RunRecord``, is registered here too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from .runrecord import RUN_RECORD_MSG, RUN_RECORD_TYPE

__all__ = ["TypeInfo", "UnknownMessageType", "register_own_types", "type_info", "typestore"]

#: the ROS distribution of the pip wheels (design §8); stored as ``ros_distro`` in metadata.
ROS_DISTRO = "kilted"

_MSGTYPE_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/msg/[A-Z][A-Za-z0-9]*$")


class UnknownMessageType(ValueError):
    """A message type name that is malformed or has no known definition."""


@dataclass(frozen=True)
class TypeInfo:
    """What a bag stores about a message type: schema text (``ros2msg``) and RIHS01 hash."""

    msgtype: str
    msgdef: str
    type_hash: str


def register_own_types(store: Typestore) -> Typestore:
    """Register the project's bag-only types (RunRecord) in a rosbags typestore."""
    if RUN_RECORD_TYPE not in store.types:
        store.register(get_types_from_msg(RUN_RECORD_MSG, RUN_RECORD_TYPE))
    return store


@cache
def typestore() -> Typestore:
    """Kilted typestore plus the project's own types (shared, do not register into it)."""
    return register_own_types(get_typestore(Stores.ROS2_KILTED))


@cache
def type_info(msgtype: str) -> TypeInfo:
    """Definition text and hash for ``msgtype`` ("pkg/msg/Name"); clear error if unknown."""
    if not _MSGTYPE_RE.match(msgtype):
        msg = (
            f"malformed message type {msgtype!r}: expected 'package/msg/Name', "
            "e.g. 'nav_msgs/msg/Odometry'"
        )
        raise UnknownMessageType(msg)
    store = typestore()
    if msgtype not in store.fielddefs:
        pkg = msgtype.split("/", 1)[0]
        near = sorted(t for t in store.fielddefs if t.startswith(pkg + "/"))[:8]
        hint = f"; known in {pkg}: {', '.join(near)}" if near else ""
        msg = f"unknown message type {msgtype!r} (not in the ROS 2 Kilted typestore){hint}"
        raise UnknownMessageType(msg)
    if msgtype == RUN_RECORD_TYPE:
        msgdef = RUN_RECORD_MSG  # verbatim .msg text, as rosbag2 stores its own definitions
    else:
        msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return TypeInfo(msgtype, msgdef, store.hash_rihs01(msgtype))
