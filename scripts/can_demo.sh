#!/usr/bin/env bash
# Set up, then run a move commanded on joint_commands through the CANopen bridge
# (can_bridge, a lifecycle node) over slcan on a socat pty pair to the simulated sensorless
# drive as a CiA 402 device process; writes the bag, the BLF CAN log, summary.json and a
# plot to runs/can_demo/. Extra arguments go to motor_drive_can_demo.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$root"
exec "$root/.venv/bin/python" -m motor_drive.tools.can_demo "$@"
