"""
Sensorless linear drive on a real ROS 2 install: MAM start-up and homing, then Persson L-E2.

    ros2 launch motor_drive sensorless_linear.launch.py [params_file:=...] [record:=true]

Starts inverter_sim, ekf_estimator, position_controller and standstill_detector with one
params file (generate one from any scenario with ``motor_drive_suite SCENARIO
--write-params FILE``). With the shipped file the detector detects at power-on, the
estimator initialises from its result, and only then does the inverter start; the
controller homes to the lower end stop before the profile runs. With
record:=true, ``ros2 bag record`` writes every topic to MCAP. Discovery stays on
localhost unless ROS_AUTOMATIC_DISCOVERY_RANGE is set otherwise.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, ExecuteProcess, SetEnvironmentVariable)
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from motor_drive.nodes.graph import LAUNCH_NODES, uses_sim_time


def generate_launch_description():
    share = get_package_share_directory('motor_drive')
    params = LaunchConfiguration('params_file')
    nodes = [Node(package='motor_drive', executable=name, name=name, output='screen',
                  parameters=[params, {'use_sim_time': uses_sim_time(name)}])
             for name in LAUNCH_NODES]
    return LaunchDescription([
        SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE',
                               os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')),
        DeclareLaunchArgument('params_file', default_value=os.path.join(
            share, 'config', 'nodes', 'sensorless_linear.yaml')),
        DeclareLaunchArgument('record', default_value='false'),
        DeclareLaunchArgument('bag', default_value='motor_drive_bag'),
        *nodes,
        ExecuteProcess(cmd=['ros2', 'bag', 'record', '-a', '-s', 'mcap', '-o',
                            LaunchConfiguration('bag')],
                       condition=IfCondition(LaunchConfiguration('record')), output='screen'),
    ])
