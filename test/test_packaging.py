"""ament_python packaging: what `ros2 run crazyflie_sil <exe>` needs after `colcon build`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NODES = ("plant", "sensors", "controller", "commander", "recorder")
COLCON = Path(sys.executable).with_name("colcon")


@pytest.mark.slow
@pytest.mark.skipif(not COLCON.exists(), reason="colcon is installed with the [test] extra")
def test_colcon_build_installs_the_five_executables_and_the_ament_index(tmp_path):
    src = tmp_path / "ws" / "src" / "crazyflie_sil"
    src.mkdir(parents=True)
    for name in ("setup.py", "setup.cfg", "package.xml"):
        shutil.copy(ROOT / name, src / name)
    for name in ("resource", "crazyflie_sil", "config", "msg_defs"):
        shutil.copytree(ROOT / name, src / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    ws = tmp_path / "ws"
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix)
    build = subprocess.run([str(COLCON), "build"], cwd=ws, env=env, capture_output=True,
                           text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    lib = ws / "install" / "crazyflie_sil" / "lib" / "crazyflie_sil"
    for exe in (*NODES, "crazyflie-sil"):
        assert (lib / exe).is_file() and os.access(lib / exe, os.X_OK), exe
    probe = (
        f". {ws / 'install' / 'setup.bash'} && {sys.executable} -c \""
        "from ament_index_python.packages import get_package_prefix as p, "
        "get_package_share_directory as s; print(p('crazyflie_sil')); print(s('crazyflie_sil'))\""
    )
    out = subprocess.run(["bash", "-c", probe], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    prefix, share = out.stdout.split()
    assert Path(prefix) == ws / "install" / "crazyflie_sil"
    assert (Path(share) / "config" / "profiles" / "lab4.yaml").is_file()
    assert (Path(share) / "config" / "dds" / "fastdds_localhost.xml").is_file()
    assert (Path(share) / "msg_defs" / "RunRecord.msg").is_file()


def test_console_scripts_are_on_path_after_pip_install():
    bindir = Path(sys.executable).parent
    for exe in (*NODES, "crazyflie-sil"):
        assert (bindir / exe).is_file(), f"{exe} not installed next to {sys.executable}"
