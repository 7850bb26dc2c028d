#!/usr/bin/env bash
# Set up, then run the whole test suite (unit, node and graph tests) on two pytest-xdist
# workers (graph tests mostly wait on each other's processes, so two overlap well on two
# cores). Extra arguments go to pytest (e.g. -m "not graph" for the fast unit tests only,
# -n 0 for one process).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$root"
status=0
"$root/.venv/bin/python" -m pytest -n 2 --dist load --maxschedchunk 2 "$@" || status=$?
# Fast DDS leaves the shared-memory segments of killed nodes behind; its bin/fastdds wrapper
# runs the system python3 (no psutil), so run its tool with the venv's
"$root/.venv/bin/python" "$root/.venv/tools/fastdds/fastdds.py" shm clean >/dev/null \
  || echo "test: fastdds shm clean failed" >&2
exit $status
