#!/usr/bin/env bash
# Set up (venv + pip, first time only) and fly the report's flight plan A on the ROS 2 node
# graph (five processes, DDS on loopback only), recorded, with its
# summary printed. Extra arguments go to `crazyflie-sil fly` (e.g. --plan B, --seed 3).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh"
cd "$ROOT"
exec crazyflie-sil fly --plan A "$@"
