"""
can_bridge: one robot joint on a CiA 402 drive over CANopen (python-can + canopen), as a
managed (lifecycle) node; the logic is canbus.bridge.AxisBridge, wired here.

Robot-stack contract (topic_based_hardware_interfaces' JointStateTopicSystem): publishes
``joint_states`` (sensor_msgs/JointState: position, velocity, effort of ``bridge.joint``),
subscribes ``joint_commands`` (sensor_msgs/JointState, position or velocity by the mode);
``~/load_estimate`` (std_msgs/Float64) from a motor_drive drive's TPDO3; ``~/drive_state``
(motor_drive_msgs/DriveState, latched); ``/diagnostics``; ``/clock`` (bus time) with
``node.publish_clock``. Trigger services with ros2_canopen's names: ``~/init``,
``~/enable``, ``~/disable``, ``~/halt``, ``~/recover``, ``~/position_mode`` (profile
position: the drive plans to each commanded position), ``~/cyclic_position_mode`` (a target
per SYNC), ``~/velocity_mode`` (velocity commands, integrated into the cyclic target).

Lifecycle (ros2_control's hardware semantics): configure validates the parameters, opens
the bus, configures and starts the drive (NMT) and begins the bus cycles, the output off;
activate enables operation; deactivate disables it (zero current); cleanup stops the
cycles and closes the bus. ``node.autostart`` runs configure and activate at start.
"""

import dataclasses
import queue
import threading
import time

from motor_drive_msgs.msg import DriveState
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from motor_drive.canbus.bridge import AxisBridge, BridgeConfig, MODES
from motor_drive.canbus.bus import BusConfig, open_network
from motor_drive.canbus.host import HostConfig
from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.joint_command import FollowerConfig
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.common import Diagnostics, ERROR, OK, RCLError, run, WARN
from motor_drive.nodes.params import declare_config, read_config
from motor_drive.nodes.qos import RESULT_QOS, STATUS

__all__ = ['CanBridgeNode', 'CanBridgeSettings', 'main']

# joint_commands: best effort, depth 1 -- connects to reliable and best-effort commanders
# alike (JointStateTopicSystem publishes reliable, depth 1); the newest command wins
COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
SECTIONS = (('bridge.', BridgeConfig), ('host.', HostConfig), ('follower.', FollowerConfig),
            ('bus.', BusConfig))
LEVELS = {'info': OK, 'warn': WARN, 'error': ERROR}


@dataclasses.dataclass(frozen=True)
class CanBridgeSettings:
    """Node settings of can_bridge (parameters ``node.*``)."""

    autostart: bool = dataclasses.field(default=False, metadata=spec(
        doc='configure and activate at start (else: ros2 lifecycle set)'))
    publish_clock: bool = dataclasses.field(default=False, metadata=spec(
        doc='publish /clock = bus time (a simulated drive behind a lock-step bus)'))
    joint_state_every: int = dataclasses.field(default=1, metadata=spec(
        'cycles', ge=1, le=10 ** 6))
    transition_timeout: float = dataclasses.field(default=30.0, metadata=spec(
        's', gt=0.0, le=600.0, doc='wall time for the drive to reach a requested state'))
    frame_id: str = 'base_link'

    def __post_init__(self) -> None:
        check_fields(self)


class CanBridgeNode(LifecycleNode):
    """The CiA 402 host bridge; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        # before the node exists: a refused parameter ends __init__, then destroy_node runs
        self.bridge = self._close_bus = self._thread = None
        self._stop = threading.Event()
        super().__init__('can_bridge', **kwargs)
        self.settings = declare_config(self, CanBridgeSettings, CanBridgeSettings(),
                                       prefix='node.')
        self._declare_error = ''
        for prefix, cls in SECTIONS:
            try:                       # validated again (and refused) at configure
                declare_config(self, cls, cls(), prefix=prefix)
            except ConfigError as exc:
                self._declare_error = str(exc)
        self.diag = Diagnostics(self, 10 ** 9)
        self._events = queue.Queue()
        self._last_state = None
        self._published_key = None
        self.active = False
        self.pub_joint = self.create_publisher(JointState, 'joint_states', STATUS)
        self.pub_load = self.create_publisher(Float64, '~/load_estimate', STATUS)
        self.pub_state = self.create_publisher(DriveState, '~/drive_state', RESULT_QOS)
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', STATUS)
        self.create_subscription(JointState, 'joint_commands', self.on_command, COMMAND_QOS)
        # ros2_canopen's names: position_mode is profile position, cyclic_position_mode CSP
        for name, handler in (('init', 'init'), ('enable', 'enable'), ('disable', 'disable'),
                              ('halt', 'halt'), ('recover', 'recover'),
                              ('position_mode', 'profile_position'),
                              ('cyclic_position_mode', 'cyclic_position'),
                              ('velocity_mode', 'velocity')):
            self.create_service(Trigger, f'~/{name}', self._service(handler))
        self.create_timer(0.05, self.report, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.diag.set(OK, 'unconfigured: ros2 lifecycle set <node> configure')
        if self.settings.autostart:
            if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
                self.trigger_activate()

    # --- lifecycle ------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        try:
            if self._declare_error:
                raise ConfigError(self._declare_error)
            cfgs = {prefix: read_config(self, cls, cls(), prefix) for prefix, cls in SECTIONS}
            network, self._close_bus = open_network(cfgs['bus.'])
            self.bridge = AxisBridge(network, cfgs['bridge.'], cfgs['host.'],
                                     cfgs['follower.'])
            self.bridge.configure()
        except Exception as exc:       # a bad value, no bus, a drive that does not answer
            self._close()
            self.diag.set(ERROR, f'configure failed: {exc}')
            return TransitionCallbackReturn.FAILURE
        self._stop.clear()
        self._thread = threading.Thread(target=self._bus_loop, daemon=True)
        self._thread.start()
        self.diag.set(OK, f'configured: drive {cfgs["host."].node_id} on '
                      f'{cfgs["bus."].interface}:{cfgs["bus."].channel}, output off')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        ok, why = self._request('enable')
        if not ok:
            self.diag.set(ERROR, f'activate failed: {why}')
            return TransitionCallbackReturn.FAILURE
        self.active = True
        return super().on_activate(state)

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self.active = False
        ok, why = self._request('disable')
        if not ok:
            self.diag.set(WARN, f'deactivate: {why}')
        return super().on_deactivate(state)

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._close()
        self.diag.set(OK, 'unconfigured: bus closed')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self._close()
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self) -> None:
        self._close()
        super().destroy_node()

    def _close(self) -> None:
        """Switch the drive off (while the cycles still run), stop them, close the bus."""
        if self._thread is not None and self._thread.is_alive():
            self.bridge.disable()
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline and not (
                    self._last_state and self._last_state.state == 'SWITCH ON DISABLED'):
                time.sleep(0.01)
        self._stop.set()
        if self._thread is not None:
            self._thread.join(30.0)
            self._thread = None
        if self.bridge is not None:
            self.bridge.close()
            self.bridge = None
        if self._close_bus is not None:
            self._close_bus()
            self._close_bus = None

    def _request(self, what: str) -> tuple:
        """A bridge request; for enabling ones, wait until the drive is there (or faults)."""
        after = self.bridge.t
        ok, why = getattr(self.bridge, what)()
        goal = {'init': 'OPERATION ENABLED', 'enable': 'OPERATION ENABLED',
                'recover': 'OPERATION ENABLED', 'disable': 'SWITCH ON DISABLED'}.get(what)
        if not ok or goal is None:
            return ok, why
        # judge only cycles that went out after the request (a reset needs one to leave)
        fresh = after + 2 * self.bridge.host.cfg.period
        deadline = time.monotonic() + self.settings.transition_timeout
        while time.monotonic() < deadline:
            snap = self._last_state
            if snap is not None and snap.t > fresh:
                if snap.state == goal:
                    return True, f'{why}: {goal}'
                if snap.state == 'FAULT':
                    return False, snap.reason
            time.sleep(0.01)
        return False, f'the drive did not reach {goal} within {self.settings.transition_timeout} s'

    # --- the bus thread -------------------------------------------------------------------
    def _bus_loop(self) -> None:
        bridge, every = self.bridge, self.settings.joint_state_every
        period, paced = bridge.host.cfg.period, not bridge.host.cfg.wait_for_answer
        next_t = time.monotonic()
        n = 0
        failing, ros_up = '', True
        while not self._stop.is_set():
            try:
                snap = bridge.step()
            except Exception as exc:       # the bus itself failed (a closed port, bus-off)
                why = f'bus cycle failed: {exc}'
                if why != failing:
                    self._events.put(('error', why))
                failing = why
                self._stop.wait(0.5)
                continue
            failing = ''
            self._last_state = snap
            for event in snap.events:
                self._events.put(event)
            try:
                if ros_up:
                    self._publish_state(snap)
                    if self.settings.publish_clock:
                        self.pub_clock.publish(ClockMsg(clock=conv.stamp(snap.t)))
                    if n % every == 0:
                        self._publish(snap)
            except RCLError:               # Ctrl-C shut ROS down: the bus goes on until
                ros_up = False             # _close has switched the drive off
            n += 1
            if paced:                  # a real drive: SYNC on the host's clock
                next_t += period
                time.sleep(max(next_t - time.monotonic(), 0.0))

    def _age(self, stamp) -> float:
        """How long ago a stamped command was computed, on our stamps' clock (0: unstamped)."""
        if stamp.sec == 0 and stamp.nanosec == 0:
            return 0.0
        now = self.bridge.t if self.settings.publish_clock else (
            self.get_clock().now().nanoseconds * 1e-9)
        return now - (stamp.sec + stamp.nanosec * 1e-9)

    def _stamp(self, snap):
        if self.settings.publish_clock:
            return conv.stamp(snap.t)
        return self.get_clock().now().to_msg()

    def _publish(self, snap) -> None:
        msg = JointState(name=[self.bridge.cfg.joint], position=[snap.position],
                         velocity=[snap.velocity], effort=[snap.effort])
        msg.header.stamp = self._stamp(snap)
        msg.header.frame_id = self.settings.frame_id
        self.pub_joint.publish(msg)
        self.pub_load.publish(Float64(data=float(snap.load)))

    # --- the executor's side --------------------------------------------------------------
    def report(self) -> None:
        """The bus thread's events to /diagnostics (the executor's side of the queue)."""
        snap = self._last_state
        if snap is not None:          # how late the commander's commands are followed
            self.diag.values['joint_commands max age (ms)'] = f'{snap.command_age_max * 1e3:.1f}'
        while not self._events.empty():
            level, text = self._events.get()
            self.diag.set(LEVELS[level], text)

    def _publish_state(self, snap) -> None:
        """The drive state, latched, in the cycle it changed (from the bus thread)."""
        key = (snap.state, snap.error_code, snap.following, snap.reason, self.bridge.mode)
        if key == self._published_key:
            return
        self._published_key = key
        msg = DriveState(joint=self.bridge.cfg.joint, state=snap.state,
                         statusword=snap.statusword, error_code=snap.error_code,
                         mode=self.bridge.mode, following=snap.following, reason=snap.reason,
                         command_age_max=snap.command_age_max)
        msg.header.stamp = self._stamp(snap)
        self.pub_state.publish(msg)

    def on_command(self, msg: JointState) -> None:
        bridge = self.bridge
        if bridge is None:
            return
        try:
            i = list(msg.name).index(bridge.cfg.joint)
        except ValueError:
            return                     # another joint's command
        position = msg.position[i] if len(msg.position) > i else None
        velocity = msg.velocity[i] if len(msg.velocity) > i else None
        ok, why = bridge.command(position, velocity, self._age(msg.header.stamp))
        if not ok and 'not following' not in why:
            self.diag.set(WARN, f'joint_commands for {bridge.cfg.joint}: {why}')

    def _service(self, what: str):
        def handle(_req, resp):
            bridge = self.bridge
            if bridge is None:
                resp.success, resp.message = False, 'not configured: ros2 lifecycle set ' \
                    f'{self.get_fully_qualified_name()} configure'
                return resp
            if what in MODES:
                resp.success, resp.message = bridge.set_mode(what)
            elif what in ('init', 'enable', 'recover') and not self.active:
                resp.success, resp.message = False, 'inactive: the output lives only while ' \
                    f'active (ros2 lifecycle set {self.get_fully_qualified_name()} activate)'
            else:
                resp.success, resp.message = self._request(what)
            return resp
        return handle


def main(args=None) -> None:
    run(CanBridgeNode, args)


if __name__ == '__main__':
    main()
