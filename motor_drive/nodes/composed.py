"""
drive_composed: inverter_sim, ekf_estimator and position_controller in one process.

The nodes are the same classes, each still its own node exchanging the same topics over
Fast DDS (DESIGN.md §4, "Composition"); one executor spins them, so the loop's
messages skip the inter-process hops. Takes the same ``--ros-args --params-file``.
"""

from rclpy.executors import SingleThreadedExecutor

from motor_drive.nodes.common import run
from motor_drive.nodes.ekf_estimator import EkfEstimatorNode
from motor_drive.nodes.inverter_sim import InverterSimNode
from motor_drive.nodes.position_controller import PositionControllerNode

__all__ = ['main']


def main(args=None) -> None:
    # single-threaded: inverter_sim needs message info (see inverter_sim.main)
    run((EkfEstimatorNode, PositionControllerNode, InverterSimNode), args,
        SingleThreadedExecutor)


if __name__ == '__main__':
    main()
