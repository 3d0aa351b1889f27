"""Where the package's data files live.

A colcon or ``pip install .`` install puts ``config/`` and ``msg_defs/`` under
``share/crazyflie_sil`` (found through the ament index); ``pip install -e .`` installs no
data_files at all (design.md §8), so the source tree next to this package is the fallback.
The lookup is pure Python: ``ament_index_python`` is tried only if it imports.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

PACKAGE = "crazyflie_sil"
_SOURCE_ROOT = Path(__file__).resolve().parent.parent


@cache
def share_dir() -> Path:
    """The directory holding ``config/`` and ``msg_defs/`` for this installation."""
    if (_SOURCE_ROOT / "config" / "profiles").is_dir():
        return _SOURCE_ROOT
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(PACKAGE))
    except Exception:  # noqa: BLE001 - no ament index, or the package is not in it
        pass
    # `pip install .` puts data_files under the environment's prefix even when
    # AMENT_PREFIX_PATH does not name it
    prefixed = Path(sys.prefix) / "share" / PACKAGE
    if (prefixed / "config" / "profiles").is_dir():
        return prefixed
    raise FileNotFoundError(
        f"cannot find {PACKAGE}'s config/: not in the source tree ({_SOURCE_ROOT}) "
        "and not in the ament index (AMENT_PREFIX_PATH)"
    )


def config_dir() -> Path:
    return share_dir() / "config"


def msg_defs_dir() -> Path:
    return share_dir() / "msg_defs"


def profile_path(name: str) -> Path:
    return config_dir() / "profiles" / f"{name}.yaml"


def plan_path(name: str) -> Path:
    return config_dir() / "plans" / f"plan_{name.lower()}.yaml"


def dds_profile_path() -> Path:
    return config_dir() / "dds" / "fastdds_localhost.xml"
