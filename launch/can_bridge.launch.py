"""
One joint on a CiA 402 drive over CANopen, for a robot stack on a real ROS 2 install.

    ros2 launch motor_drive can_bridge.launch.py [namespace:=arm/joint1]
        [params_file:=...] [channel:=can0] [interface:=socketcan]

Starts can_bridge as a lifecycle node (ros2 lifecycle set <ns>/can_bridge configure, then
activate; or node.autostart:=true in the params file). Two axes run side by side with two
namespaces (and each its own bridge.joint and host.node_id). Discovery stays on localhost
unless ROS_AUTOMATIC_DISCOVERY_RANGE is set otherwise.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode


def generate_launch_description():
    share = get_package_share_directory('motor_drive')
    bridge = LifecycleNode(
        package='motor_drive', executable='can_bridge', name='can_bridge',
        namespace=LaunchConfiguration('namespace'), output='screen',
        parameters=[LaunchConfiguration('params_file'),
                    {'bus.interface': LaunchConfiguration('interface'),
                     'bus.channel': LaunchConfiguration('channel')}])
    return LaunchDescription([
        SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE',
                               os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')),
        DeclareLaunchArgument('namespace', default_value=''),
        DeclareLaunchArgument('params_file', default_value=os.path.join(
            share, 'config', 'nodes', 'can_bridge.yaml')),
        DeclareLaunchArgument('interface', default_value='socketcan'),
        DeclareLaunchArgument('channel', default_value='can0'),
        bridge,
    ])
