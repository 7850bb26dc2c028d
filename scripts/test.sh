#!/usr/bin/env bash
# Set up, then run the whole test suite (unit, node and graph tests). Extra arguments go
# to pytest (e.g. -m "not graph" for the fast unit tests only).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$root"
status=0
"$root/.venv/bin/python" -m pytest "$@" || status=$?
"$root/.venv/bin/fastdds" shm clean >/dev/null 2>&1 || true   # segments of killed nodes
exit $status
