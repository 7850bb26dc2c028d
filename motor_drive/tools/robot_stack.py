"""
The robot-stack side of a demo or a test, in-process: drives can_bridge through its
lifecycle services as ``ros2 lifecycle set`` does, commands the joint on
``joint_commands`` (sensor_msgs/JointState, the JointStateTopicSystem contract) in bus
time (/clock), and records the bridge's topics to a rosbag2 bag.
"""

import sys
import time

import numpy as np

from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from motor_drive_msgs.msg import DriveState
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from motor_drive.core.errors import ConfigError
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.dds import check_environment
from motor_drive.nodes.qos import RESULT_QOS, STATUS
from motor_drive.tools.bag import BagWriter, type_name

__all__ = ['RobotStack', 'TRANSITIONS']

TRANSITIONS = {'configure': Transition.TRANSITION_CONFIGURE,
               'activate': Transition.TRANSITION_ACTIVATE,
               'deactivate': Transition.TRANSITION_DEACTIVATE,
               'cleanup': Transition.TRANSITION_CLEANUP}
# (topic in the bridge's namespace, or absolute; type; QoS)
RECORDED = (('joint_states', JointState, STATUS), ('joint_commands', JointState, STATUS),
            ('can_bridge/drive_state', DriveState, RESULT_QOS),
            ('can_bridge/load_estimate', Float64, STATUS),
            ('/diagnostics', DiagnosticArray, STATUS), ('/clock', Clock, STATUS))


class RobotStack:
    """
    Context manager; ``procs`` (the node processes) are watched while waiting. The
    bridge's topics are kept under their names without ``namespace`` ('/joint_states',
    '/can_bridge/drive_state', ...).
    """

    def __init__(self, domain_id: int, bag_path, procs=(), namespace: str = '',
                 joint: str = 'joint1', timeout: float = 120.0) -> None:
        check_environment()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('robot_stack', context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        ns = namespace.rstrip('/')
        self.procs, self.joint, self.timeout = procs, joint, timeout
        self.bridge = f'{ns}/can_bridge'
        self.writer = BagWriter(bag_path) if bag_path else None
        self.latest = {}
        self.joint_log = []           # (stamp in s, position) of every joint_states
        self.clock = None
        for topic, cls, qos in RECORDED:
            name = topic if topic.startswith('/') else f'{ns}/{topic}'
            key = '/' + topic.lstrip('/')
            if self.writer:
                self.writer.add_topic(name, type_name(cls))
            self.node.create_subscription(cls, name, self._keeper(name, key, cls), qos,
                                          raw=True)
        # reliable, depth 1: what JointStateTopicSystem publishes with
        self.pub = self.node.create_publisher(JointState, f'{ns}/joint_commands', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.lifecycle = self.node.create_client(ChangeState, f'{self.bridge}/change_state')

    def __enter__(self) -> 'RobotStack':
        return self

    def __exit__(self, *_exc) -> None:
        if self.writer:
            self.writer.close()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def _keeper(self, name, topic, cls):
        def keep(data):
            if self.writer:
                self.writer.write(name, time.time_ns(), data)
            msg = deserialize_message(data, cls)
            self.latest[topic] = msg
            if topic == '/joint_states' and msg.position:
                stamp = msg.header.stamp
                self.joint_log.append((stamp.sec + stamp.nanosec * 1e-9, msg.position[0]))
            elif topic == '/clock':
                self.clock = msg.clock.sec + msg.clock.nanosec * 1e-9
                self._on_clock()
        return keep

    def _on_clock(self) -> None:
        pass

    def spin_until(self, done, what: str, timeout: float = None) -> None:
        """Spin until ``done()``; a node process that exits or the timeout is an error."""
        deadline = time.monotonic() + (timeout or self.timeout)
        while not done():
            dead = [p.args for p in self.procs if p.poll() is not None]
            if dead:
                raise ConfigError(f'waiting for {what}: {dead[0][:3]} exited')
            if time.monotonic() > deadline:
                raise ConfigError(f'waiting for {what}: nothing within '
                                  f'{timeout or self.timeout:.0f} s')
            self.executor.spin_once(timeout_sec=0.05)

    def transition(self, name: str) -> None:
        """``ros2 lifecycle set <bridge> name``; a refused transition names the reason."""
        self.spin_until(self.lifecycle.service_is_ready, f'{self.bridge}/change_state')
        future = self.lifecycle.call_async(ChangeState.Request(
            transition=Transition(id=TRANSITIONS[name])))
        self.spin_until(future.done, f'the {name} transition')
        if not future.result().success:
            diag = self.latest.get('/diagnostics')
            why = diag.status[0].message if diag and diag.status else 'no diagnostics'
            raise ConfigError(f'{self.bridge} refused {name}: {why}')

    def wait_drive_state(self, state: str) -> DriveState:
        """The bridge's latched drive state, once it is ``state``."""
        key = '/can_bridge/drive_state'
        self.spin_until(lambda: key in self.latest and self.latest[key].state == state,
                        f'{self.bridge}/drive_state {state}')
        return self.latest[key]

    def wait_joint_state(self) -> JointState:
        self.latest.pop('/joint_states', None)
        self.spin_until(lambda: '/joint_states' in self.latest, 'joint_states')
        return self.latest['/joint_states']

    def command(self, position=None, velocity=None, stamp: float = None) -> None:
        """A joint command; ``stamp``: the bus time it was computed for (none: unstamped)."""
        msg = JointState(name=[self.joint])
        if stamp is not None:
            msg.header.stamp = conv.stamp(stamp)
        if position is not None:
            msg.position = [float(position)]
        if velocity is not None:
            msg.velocity = [float(velocity)]
        self.pub.publish(msg)

    def command_move(self, reference, duration: float, progress: bool = False,
                     rate: float = 100.0) -> dict:
        """
        Publish ``reference(t)`` at ``rate`` Hz of bus time for ``duration`` s of it, from
        the next /clock on; return the joint_states of that time (their stamps: bus time,
        from t0).
        """
        self.spin_until(lambda: self.clock is not None, '/clock (bus time)')
        # the bridge matched to our commands before the first goes out (volatile)
        self.spin_until(lambda: self.pub.get_subscription_count() >= 1, 'the bridge to match '
                        'joint_commands')
        t0, state = self.clock, {'next': self.clock, 'sent': 0}
        wall = time.monotonic()

        def on_clock():
            t = self.clock - t0
            if self.clock >= state['next']:
                self.command(reference(t), stamp=self.clock)
                state['next'] += 1.0 / rate
                state['sent'] += 1
                if progress and state['sent'] % 10 == 0:
                    print(f'\r  bus time {t:6.3f} / {duration:.3f} s', end='',
                          file=sys.stderr, flush=True)
        self._on_clock = on_clock
        try:
            self.spin_until(lambda: self.clock - t0 >= duration, 'the move',
                            timeout=max(self.timeout, 600.0))
        finally:
            self._on_clock = lambda: None
            if progress:
                print(file=sys.stderr)
        log = np.array(sorted(set(self.joint_log)))
        keep = (log[:, 0] > t0) & (log[:, 0] <= t0 + duration + 1e-9)
        return {'t': log[keep, 0] - t0, 't0': t0, 'position': log[keep, 1],
                'commands': state['sent'], 'wall_s': time.monotonic() - wall}
