"""
The drive's node graph as ros2 launch starts it: which nodes, and which use simulated time.

One table for the launch file, the params files and the tests that start the nodes the
way the launch file does (launch is not installable from PyPI).
"""

__all__ = ['LAUNCH_NODES', 'uses_sim_time']

LAUNCH_NODES = ('inverter_sim', 'ekf_estimator', 'position_controller', 'standstill_detector')


def uses_sim_time(name: str) -> bool:
    """inverter_sim owns simulated time and publishes /clock; every other node follows it."""
    return name != 'inverter_sim'
