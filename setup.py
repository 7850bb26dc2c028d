"""ament_python package motor_drive (the nodes, core and tools of the suite)."""

import glob

from setuptools import find_packages, setup

package_name = 'motor_drive'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob.glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob.glob('config/*.yaml')),
        ('share/' + package_name + '/config/motors', glob.glob('config/motors/*.yaml')),
        ('share/' + package_name + '/config/nodes', glob.glob('config/nodes/*.yaml')),
        ('share/' + package_name + '/config/scenarios', glob.glob('config/scenarios/*.yaml')),
        ('share/' + package_name + '/config/mam', glob.glob('config/mam/*.csv')),
        ('share/' + package_name + '/config/pulses', glob.glob('config/pulses/*.csv')),
        ('share/' + package_name + '/config/profiles',
         glob.glob('config/profiles/*.yaml') + glob.glob('config/profiles/*.csv')),
        ('share/' + package_name + '/config/lrhc', glob.glob('config/lrhc/*.yaml')),
        ('share/' + package_name + '/config/fastdds', glob.glob('config/fastdds/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='motor_drive maintainers',
    maintainer_email='maintainers@motor-drive.example.org',
    description='Sensorless PMSM drive suite for ROS 2 (Persson 2005, Zhou 2018).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'inverter_sim = motor_drive.nodes.inverter_sim:main',
            'ekf_estimator = motor_drive.nodes.ekf_estimator:main',
            'position_controller = motor_drive.nodes.position_controller:main',
            'drive_composed = motor_drive.nodes.composed:main',
            'standstill_detector = motor_drive.nodes.standstill_detector:main',
            'motor_drive_suite = motor_drive.tools.suite:main',
            'motor_drive_scenario = motor_drive.tools.run_scenario:main',
            'motor_drive_sweep = motor_drive.tools.sweep:main',
            'motor_drive_benchmark = motor_drive.tools.benchmark:main',
            'motor_drive_standstill = motor_drive.tools.standstill:main',
            'motor_drive_startstop = motor_drive.tools.startstop:main',
            'motor_drive_lrhc = motor_drive.tools.lrhc:main',
            'motor_drive_zhou = motor_drive.tools.zhou:main',
            'can_bridge = motor_drive.nodes.can_bridge:main',
            'motor_drive_can_device = motor_drive.tools.can_device:main',
            'motor_drive_can_demo = motor_drive.tools.can_demo:main',
        ],
    },
)
