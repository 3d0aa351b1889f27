"""Test-wide settings: DDS confined to this machine before anything can import rclpy."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("FASTDDS_DEFAULT_PROFILES_FILE",
                      str(ROOT / "config" / "dds" / "fastdds_localhost.xml"))
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
sys.path.insert(0, str(ROOT))
