#!/usr/bin/env bash
# Build the motor_drive_msgs interface package (msg_defs/) with plain CMake into a venv.
# Recipe: ../shared/ROS_SETUP.md ("Custom interfaces build with plain CMake against the venv").
set -euo pipefail
venv=$(cd "${1:?usage: build_msgs.sh VENV}" && pwd)
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build/msg_defs"
export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
cmake -S "$root/msg_defs" -B "$build" -DCMAKE_INSTALL_PREFIX="$venv" -DBUILD_TESTING=OFF \
  -DPython3_EXECUTABLE="$venv/bin/python" -DCMAKE_BUILD_TYPE=Release > "$build.log" 2>&1 \
  || { tail -40 "$build.log"; exit 1; }
cmake --build "$build" --target install -j2 >> "$build.log" 2>&1 || { tail -40 "$build.log"; exit 1; }
