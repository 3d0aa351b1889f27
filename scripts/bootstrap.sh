#!/usr/bin/env bash
# Create (once) the project's virtualenv and install the package with its test tools and the
# ROS 2 pip wheels. Re-installs only when setup.py changes. Sourced by fly.sh and test.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${CRAZYFLIE_SIL_VENV:-$ROOT/.venv}"
PY="${PYTHON:-python3}"
if [ ! -x "$VENV/bin/python" ]; then
  echo "bootstrap: creating $VENV" >&2
  "$PY" -m venv "$VENV"
fi
want="$(cat "$ROOT/setup.py" "$ROOT/setup.cfg" | sha256sum | cut -d' ' -f1)"
stamp="$VENV/.crazyflie_sil-installed"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "bootstrap: installing crazyflie_sil and its dependencies into $VENV" >&2
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check -e "$ROOT[test]" 2>&1 \
    | grep -v "^WARNING: Location" >&2 || true
  "$VENV/bin/python" -c "import crazyflie_sil, rclpy, rosbags, mcap" \
    || { echo "bootstrap: install failed" >&2; exit 1; }
  echo "$want" > "$stamp"
fi
# The compiled kernel compiles here, once per machine and kernel version (numba caches it
# beside the source), not in a user's first flight.
kstamp="$VENV/.crazyflie_sil-kernel"
kwant="$("$VENV/bin/python" -c "from crazyflie_sil.batch.kernel_cache import sources_digest; \
print(sources_digest())" 2>/dev/null || true)"
if [ "$(cat "$kstamp" 2>/dev/null || true)" != "$kwant" ]; then
  echo "bootstrap: compiling the kernel (about half a minute, once)" >&2
  "$VENV/bin/python" -c "from crazyflie_sil.batch.compiled import warm_up; \
print(f'bootstrap: kernel ready in {warm_up():.1f} s', flush=True)" >&2 \
    && echo "$kwant" > "$kstamp" \
    || echo "bootstrap: the compiled kernel is not usable here; the reference core flies" >&2
fi
export PATH="$VENV/bin:$PATH"
# DDS stays on this machine (design.md §7): loopback + shared memory only, a test domain.
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$ROOT/config/dds/fastdds_localhost.xml}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-77}"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
