#!/usr/bin/env bash
# Set up (venv + pip, first time only), lint, and run the test suite. Arguments go to pytest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh"
cd "$ROOT"
ruff check crazyflie_sil test bench
exec python -m pytest -q "$@" test
