cmake_minimum_required(VERSION 3.8)
project(motor_drive_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Measurement.msg"
  "msg/VoltageCommand.msg"
  "msg/DqCurrents.msg"
  "msg/EstimatorState.msg"
  "msg/PlantTruth.msg"
  "msg/StandstillResult.msg"
  "msg/DriveState.msg"
  "srv/ResetEstimator.srv"
  "srv/MamMeasure.srv"
  "srv/PulseMeasure.srv"
  "srv/Detect.srv"
  "srv/ShiftEstimate.srv"
  "srv/HoldPosition.srv"
  "srv/FollowField.srv"
  "srv/CommandAuthority.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

# Wheel-built ROS packages (PyPI) export paths that do not exist here (ROS_SETUP.md).
include(cmake/prune_missing_paths.cmake)
prune_missing_paths()
