#!/usr/bin/env bash
# Set up, then run the main job: the sensorless linear drive (MAM start-up, then Persson
# L-E2) through the ROS 2 graph, one process per node, with a short report. Extra
# arguments go to motor_drive_suite (a scenario name, --composed, ...).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$root"
exec "$root/.venv/bin/python" -m motor_drive.tools.suite "${@:-l_e2_startup}"
