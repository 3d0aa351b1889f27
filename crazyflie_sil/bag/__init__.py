"""Bag writing and reading: rosbag2 directories (metadata v9) with one MCAP file.

ROS-free on purpose (no rclpy): the fast path writes bags without a ROS runtime, and the
recorder node only adapts raw subscription bytes to :meth:`BagWriter.write`.

- :mod:`.cdr`: vectorised CDR encoders, one ``(N, size)`` uint8 row per message, and the
  array decoder that reads the same layouts back
- :mod:`.runrecord`: the bag-only ``crazyflie_sil/msg/RunRecord`` (run identity and result)
- :mod:`.writer`: :class:`BagWriter` (bulk merge of topics into time-ordered MCAP chunks)
- :mod:`.reader`: the one reader: :func:`read_raw` (every topic's raw CDR in one pass, files
  cut short included), :func:`read_topic_arrays`, :func:`read_bag`, :func:`read_run_records`
- :mod:`.salvage`: :func:`salvage` for files whose writer was killed (its record scanner is
  the reader's fallback)
"""

from .reader import RawTopic, read_bag, read_raw, read_run_records, read_topic_arrays
from .runrecord import RUN_RECORD_TYPE, RunRecord, decode_run_record, encode_run_record
from .salvage import SalvageReport, salvage
from .types import UnknownMessageType, type_info, typestore
from .writer import DEFAULT_QOS, BagWriter, BagWriterError, qos_profile

__all__ = [
    "DEFAULT_QOS",
    "RUN_RECORD_TYPE",
    "BagWriter",
    "BagWriterError",
    "RawTopic",
    "RunRecord",
    "SalvageReport",
    "UnknownMessageType",
    "decode_run_record",
    "encode_run_record",
    "qos_profile",
    "read_bag",
    "read_raw",
    "read_run_records",
    "read_topic_arrays",
    "salvage",
    "type_info",
    "typestore",
]
