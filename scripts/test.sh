#!/usr/bin/env bash
# Set up (venv + pip, first time only), lint, and run the test suite. Arguments go to pytest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh"
cd "$ROOT"
ruff check crazyflie_sil test bench
# a hung test fails the run within 30 min instead of eating all of CI's 90
exec timeout --signal=INT --kill-after=60 1800 python -m pytest -q "$@" test
