"""
drive_composed: inverter_sim, ekf_estimator and position_controller in one process.

The nodes are the same classes, each still its own node exchanging the same topics over
Fast DDS (DESIGN.md §4, "Composition"); one events executor spins them, so the loop's
messages skip the inter-process hops. Takes the same ``--ros-args --params-file``.
"""

import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException

from motor_drive.core.errors import ConfigError
from motor_drive.nodes.common import check_environment, make_executor
from motor_drive.nodes.ekf_estimator import EkfEstimatorNode
from motor_drive.nodes.inverter_sim import InverterSimNode
from motor_drive.nodes.position_controller import PositionControllerNode

__all__ = ['main']


def main(args=None) -> None:
    check_environment()
    rclpy.init(args=args)
    nodes = []
    try:
        try:
            for cls in (EkfEstimatorNode, PositionControllerNode, InverterSimNode):
                nodes.append(cls())
        except (ConfigError, ParameterException) as exc:
            print(f'drive_composed: invalid configuration: {exc}', file=sys.stderr)
            sys.exit(2)
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
