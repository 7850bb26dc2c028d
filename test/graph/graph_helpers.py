"""Helpers for graph tests: node processes on a private domain and a probe node."""

import os
import subprocess
import time

import rclpy

from motor_drive.tools import processes
from motor_drive.tools.processes import ros_environment


def start_node(name: str, domain_id: int, *ros_args: str) -> subprocess.Popen:
    """Start node ``name`` as its own process (entry point module) with --ros-args."""
    return processes.start_node(f'motor_drive.nodes.{name}', ros_args,
                                ros_environment(domain_id), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)


def stop(*procs) -> None:
    """Stop the node processes (SIGINT, SIGTERM, SIGKILL) and collect their output."""
    processes.stop(procs)
    for p in procs:
        p.communicate()


class Probe:
    """An rclpy node in the test process on the test's domain; records what it receives."""

    def __init__(self, domain_id: int, name: str = 'test_probe') -> None:
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received = {}

    def subscribe(self, cls, topic: str, qos) -> None:
        self.received[topic] = []
        self.node.create_subscription(cls, topic, self.received[topic].append, qos)

    def publisher(self, cls, topic: str, qos):
        return self.node.create_publisher(cls, topic, qos)

    def wait_for(self, what: str, predicate, timeout: float = 120.0, resend=None) -> None:
        """
        Spin until ``predicate()``; fail naming ``what`` never happened. The timeout is a
        backstop sized for a loaded machine (discovery alone can take seconds), not a bound.

        ``resend=(publisher, msg)`` re-publishes msg every 0.25 s while waiting, as
        inverter_sim does: a node drops samples until its own readers are matched.
        """
        deadline = time.monotonic() + timeout
        last = time.monotonic()
        while time.monotonic() < deadline:
            if predicate():
                return
            self.executor.spin_once(timeout_sec=0.05)
            if resend is not None and time.monotonic() - last > 0.25:
                resend[0].publish(resend[1])
                last = time.monotonic()
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
