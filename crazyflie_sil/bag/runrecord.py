"""``crazyflie_sil/msg/RunRecord``: the run's identity and outcome, stored inside the bag.

Why a message and not only ``metadata.yaml``: metadata.yaml is written at close, so a bag whose
writer was killed has none, and YAML in ``custom_data`` is awkward for a full configuration. A
RunRecord at the start of the run (``phase="start"``) survives in the first flushed chunk and
lets ``salvage`` and analysis know exactly what ran; the one at the end adds the result.

The definition text is kept here verbatim and must equal ``msg_defs/RunRecord.msg`` (a test
checks it): the code needs it without the source tree or the ament index, and rosbag2 stores a
type's own ``.msg`` text as its schema, so both readers rebuild the type from the bag itself.
"""

from __future__ import annotations

import struct
from dataclasses import asdict, dataclass

#: CDR little-endian, as every ROS 2 rmw on x86/ARM writes it (re-exported by ``cdr``).
ENCAPSULATION_HEADER = b"\x00\x01\x00\x00"

__all__ = [
    "ENCAPSULATION_HEADER",
    "RUN_RECORD_MSG",
    "RUN_RECORD_TYPE",
    "RunRecord",
    "decode_run_record",
    "encode_run_record",
]

RUN_RECORD_TYPE = "crazyflie_sil/msg/RunRecord"

RUN_RECORD_MSG = """\
# crazyflie_sil/msg/RunRecord: bag-only record of one simulator run.
# Written twice per run, on its own topic: once when the run starts and once when it ends,
# so that a bag carries everything needed to reproduce and judge the run by itself.

# "start" or "end"
string phase
# crazyflie_sil package version that produced the run
string package_version
# firmware generation emulated by the controller, e.g. "2021.06" or "2026.08"
string firmware_variant
# vehicle profile name, e.g. "lab4" or "sysid"
string profile
# flight plan name, e.g. "A" or "B"
string plan
# seed of every random stream in the run
uint32 seed
# full parameters of every component, as YAML
string config_yaml
# outcome (status, flight time, time per waypoint) as YAML; empty at start
string result_yaml
"""

_FIELDS = (
    "phase",
    "package_version",
    "firmware_variant",
    "profile",
    "plan",
    "seed",
    "config_yaml",
    "result_yaml",
)


@dataclass(frozen=True)
class RunRecord:
    """One RunRecord message; ``result_yaml`` is empty for ``phase == "start"``."""

    phase: str
    package_version: str
    firmware_variant: str
    profile: str
    plan: str
    seed: int
    config_yaml: str
    result_yaml: str = ""

    def to_cdr(self) -> bytes:
        """Serialise as CDR (see :func:`encode_run_record`)."""
        return encode_run_record(**asdict(self))


def _string(buf: bytearray, text: str) -> None:
    raw = text.encode("utf-8")
    if b"\x00" in raw:
        msg = "CDR strings cannot contain NUL bytes"
        raise ValueError(msg)
    buf += b"\x00" * ((-len(buf)) % 4)  # header is 4 bytes, so len(buf) % 4 == offset % 4
    buf += struct.pack("<I", len(raw) + 1) + raw + b"\x00"


def encode_run_record(
    phase: str,
    package_version: str,
    firmware_variant: str,
    profile: str,
    plan: str,
    seed: int,
    config_yaml: str,
    result_yaml: str = "",
) -> bytes:
    """Serialise one RunRecord as CDR (written once or twice per run, so scalar code)."""
    if phase not in ("start", "end"):
        msg = f"RunRecord.phase must be 'start' or 'end', got {phase!r}"
        raise ValueError(msg)
    if not 0 <= int(seed) < 2**32:
        msg = f"RunRecord.seed must fit uint32, got {seed!r}"
        raise ValueError(msg)
    buf = bytearray(ENCAPSULATION_HEADER)
    for text in (phase, package_version, firmware_variant, profile, plan):
        _string(buf, text)
    buf += b"\x00" * ((-len(buf)) % 4)
    buf += struct.pack("<I", int(seed))
    _string(buf, config_yaml)
    _string(buf, result_yaml)
    return bytes(buf)


def decode_run_record(data: bytes) -> RunRecord:
    """Parse a RunRecord from CDR (for salvage and quick looks without a typestore)."""
    if data[:2] != ENCAPSULATION_HEADER[:2]:
        msg = "RunRecord: not little-endian CDR"
        raise ValueError(msg)
    pos = 4
    values: list[str | int] = []
    for field in _FIELDS:
        pos += (-(pos - 4)) % 4
        (value,) = struct.unpack_from("<I", data, pos)
        pos += 4
        if field == "seed":
            values.append(value)
            continue
        values.append(data[pos : pos + value - 1].decode("utf-8"))
        pos += value
    return RunRecord(*values)  # type: ignore[arg-type]
