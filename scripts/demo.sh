#!/usr/bin/env bash
# Set up, then run the main job: the sensorless linear drive (Persson L-E2) through the
# four-process ROS 2 graph, with a short report. Extra arguments go to motor_drive_suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$root"
exec "$root/.venv/bin/python" -m motor_drive.tools.suite "${@:-l_e2}"
