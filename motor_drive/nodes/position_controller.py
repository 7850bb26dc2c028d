"""
position_controller: LQ position + PI current control (Persson §6.5.2) on the estimate.

Pairs ``measurement`` k with ``estimator_state`` k, publishes ``voltage_command`` k and
``dq_currents`` k. Faults (lost lock, silent estimator, bad input) latch the output
disabled; ``~/clear_fault`` re-enables it. ``position_command`` (std_msgs/Float64, m)
overrides the configured reference profile. With ``startup.homing`` the first samples home
the axis (core.homing); when the stall is found, the estimator's ``~/shift`` applies the
correction before this node answers that sample, so sample k+1 is estimated homed. The
field hold (core.control.field_hold) tells ``~/hold`` the same way where it holds, and
microstepping (core.control.microstep) ``~/follow_field`` where it begins and ends.
"""

import dataclasses
import math
import time

from motor_drive_msgs.msg import DqCurrents, EstimatorState, Measurement, VoltageCommand
from motor_drive_msgs.srv import FollowField, HoldPosition, ShiftEstimate
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from motor_drive.core.config import check_fields, spec
from motor_drive.core.control.field_hold import FieldHoldConfig
from motor_drive.core.control.microstep import MicrostepConfig
from motor_drive.core.profiles import make_profile
from motor_drive.core.scenario import drive_controller
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.common import Diagnostics, ERROR, OK, publish_loop, run, WARN
from motor_drive.nodes.params import declare_config, declare_drive_config, read_config
from motor_drive.nodes.qos import LOCKSTEP, STATUS

# the field hold's and the microstepping's state go on across a re-tune, so their settings
# may not change under them
STATE_KEYS = (*(f'controller.field_hold.{f.name}' for f in dataclasses.fields(FieldHoldConfig)),
              *(f'controller.microstep.{f.name}' for f in dataclasses.fields(MicrostepConfig)))

__all__ = ['PositionControllerNode', 'PositionControllerSettings', 'main']


@dataclasses.dataclass(frozen=True)
class PositionControllerSettings:
    """Node settings of position_controller (parameters ``node.*``)."""

    estimate_timeout: float = dataclasses.field(default=2.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='wall time after which a missing estimator_state is '
        'reported; the drive trips only once no node publishes estimator_state any more'))
    diagnostics_every: int = dataclasses.field(default=1250, metadata=spec(
        'samples', ge=1, le=10 ** 9))
    frame_id: str = 'motor'
    recorder: bool = dataclasses.field(default=False, metadata=spec(
        doc='before the first command, wait for a recorder to match the outputs'))

    def __post_init__(self) -> None:
        check_fields(self)


class PositionControllerNode(Node):
    """Position controller; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('position_controller', **kwargs)
        # gains, limits and the reference profile may be re-tuned at run time; the
        # feedback source may not: the estimator-status trip depends on it
        self.cfg_class, self.cfg = declare_drive_config(
            self, writable=('controller.', 'reference.'),
            read_only=('controller.feedback', *STATE_KEYS))
        self.settings = declare_config(self, PositionControllerSettings,
                                       PositionControllerSettings(), prefix='node.')
        cfg = self.cfg
        self.controller = drive_controller(cfg)
        self.reference = make_profile(cfg.reference)
        self.commanded = None
        self.sensored = cfg.controller.feedback == 'encoder'
        self.meas = {}          # k -> (measurement, wall time received)
        self.est = {}           # k -> estimate
        self.last_k = -1
        self.estimator_seen = False     # an estimator_state arrived: one was in the graph
        self.last_msgs = None         # answer to a re-sent measurement
        self.shifting = None          # command held until ~/shift or ~/hold answers
        self.friction_logged = False  # the friction run's result is in the log
        self.diag = Diagnostics(self, self.settings.diagnostics_every)
        self.pub_cmd = self.create_publisher(VoltageCommand, 'voltage_command', LOCKSTEP)
        self.pub_dq = self.create_publisher(DqCurrents, 'dq_currents', LOCKSTEP)
        self.create_subscription(Measurement, 'measurement', self.on_measurement, LOCKSTEP)
        if not self.sensored:
            self.create_subscription(EstimatorState, 'estimator_state', self.on_estimate,
                                     LOCKSTEP)
        self.create_subscription(Float64, 'position_command', self.on_position_command,
                                 STATUS)
        self.create_service(Trigger, '~/clear_fault', self.on_clear_fault)
        self.shift_client = self.create_client(ShiftEstimate, 'ekf_estimator/shift')
        self.hold_client = self.create_client(HoldPosition, 'ekf_estimator/hold')
        self.follow_client = self.create_client(FollowField, 'ekf_estimator/follow_field')
        self.friction_client = self.create_client(SetBool, 'ekf_estimator/friction_run')
        self.create_timer(0.05, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_post_set_parameters_callback(self.on_parameters_set)
        self.diag.set(OK, f'ready ({cfg.controller.feedback} feedback, '
                      f'{self.controller.core.describe()})')

    def on_parameters_set(self, _params) -> None:
        """Rebuild controller and profile from the (already validated) new values."""
        self.cfg = read_config(self, self.cfg_class, self.cfg_class())
        old = self.controller
        self.controller = drive_controller(self.cfg)
        # the latched fault, the scenario clock, a homing move and the offsets go on
        for name in ('fault', 'estimator_fault', 't0', 'homing', 'homings', 'offsets',
                     'staircase', 'hold', 'microstep', 'friction'):
            setattr(self.controller, name, getattr(old, name))
        self.reference = make_profile(self.cfg.reference)
        self.diag.set(self.diag.level, f're-tuned: i_max {self.cfg.controller.i_max} A, '
                      f'K_q = [{self.controller.core.K_q[0]:.1f}, '
                      f'{self.controller.core.K_q[1]:.1f}]')

    def on_clear_fault(self, _request, response):
        self.controller.clear()
        self.diag.set(OK, 'fault cleared')
        response.success, response.message = True, 'cleared'
        return response

    def on_position_command(self, msg: Float64) -> None:
        mp = self.cfg.motor
        x = msg.data
        if not (math.isfinite(x) and mp.x_min <= x <= mp.x_max):
            self.diag.set(WARN, f'position_command {x} m rejected: outside the travel '
                          f'{mp.x_min} .. {mp.x_max} m')
            return
        self.commanded = x

    def on_measurement(self, msg: Measurement) -> None:
        if msg.command_authority not in ('', self.get_name()):
            return      # another source holds the command authority for this sample
        try:
            meas = conv.measurement_from_msg(msg)
        except conv.MessageError as exc:
            self.fail(int(msg.k), f'bad measurement: {exc}')
            return
        rec = self.settings.recorder
        if self.last_k < 0 and (self.pub_cmd.get_subscription_count() < 1 + rec
                                or self.pub_dq.get_subscription_count() < rec):
            return        # readers not matched yet: the inverter re-sends this sample
        if meas.k == self.last_k and self.last_msgs is not None:
            # the inverter re-sent sample k
            publish_loop(self.pub_cmd, self.last_msgs[0], self.diag)
            publish_loop(self.pub_dq, self.last_msgs[1], self.diag)
            return
        if meas.k < self.last_k:
            self.diag.set(WARN, f'stale measurement k={meas.k}: ignored')
            return
        # a re-sent sample keeps its first arrival time: re-sends must not defer the timeout
        self.meas.setdefault(meas.k, (meas, time.monotonic()))
        self.try_step(meas.k)

    def on_estimate(self, msg: EstimatorState) -> None:
        self.estimator_seen = True
        est = conv.estimate_from_msg(msg)
        if est.k <= self.last_k:
            if est.k < self.last_k and not self.controller.fault:
                # (once tripped, the controller answers without waiting: estimates come late)
                self.diag.set(WARN, f'stale estimator_state k={est.k}: ignored')
            return
        self.est[est.k] = est
        self.try_step(est.k)

    def log_friction(self) -> None:
        """Once the start-up's friction run has ended, say what it found."""
        f = self.controller.friction
        if f is not None and not f.active and not self.friction_logged:
            self.friction_logged = True
            self.get_logger().info(f.describe())

    def active_reference(self):
        """The last position_command (held), or the profile (with its motion, if it has one)."""
        if self.commanded is None:
            return self.reference
        return lambda _t, _x=0.0: self.commanded

    def try_step(self, k: int, timed_out: bool = False) -> None:
        if k not in self.meas or self.shifting is not None:
            return
        est = self.est.pop(k, None)
        ctl = self.controller
        waiting = not ctl.fault or ctl.estimator_fault     # also for a LOST one: re-detection
        if est is None and not self.sensored and waiting and not timed_out:
            return      # wait for the estimate of this sample
        meas, _ = self.meas.pop(k)
        if est is None and not self.sensored:
            cmd = self.controller.disabled(k)
        else:
            cmd = self.controller.step(meas, est, self.active_reference())
        self.log_friction()
        if cmd.fault and self.diag.level != ERROR:
            self.diag.set(ERROR, f'output disabled: {cmd.fault}')
        elif not cmd.fault and self.diag.level == ERROR:
            # every ERROR here is a controller fault; gone without ~/clear_fault, the
            # estimator was re-initialised by a new standstill detection (startup.redetect)
            self.diag.set(OK, 'fault gone: the estimator re-initialised, output enabled again')
        elif self.diag.message.startswith('waiting'):
            self.diag.set(OK, f'estimator_state k={k} arrived')
        if cmd.home_shift is not None:
            self.tell_estimator(cmd, meas.t, self.shift_client,
                                ShiftEstimate.Request(shift=cmd.home_shift), 'homing correction',
                                f'homed in {self.controller.homing.duration:.3f} s: estimate '
                                f'shifted by {1e3 * cmd.home_shift:.2f} mm')
        elif cmd.hold is not None:
            req = HoldPosition.Request(active=bool(cmd.hold))
            if cmd.hold:
                req.position, req.position_std = cmd.hold
            self.tell_estimator(cmd, meas.t, self.hold_client, req, 'field hold',
                                f'field hold at {1e3 * req.position:.3f} mm' if cmd.hold
                                else 'field hold released')
        elif cmd.follow is not None:
            req = FollowField.Request(active=bool(cmd.follow))
            if cmd.follow:
                req.angle_std = cmd.follow[0]
            self.tell_estimator(cmd, meas.t, self.follow_client, req, 'microstepping',
                                'microstepping below the sensorless range' if cmd.follow
                                else 'microstepping ended: on the estimate again')
        elif cmd.friction_run is not None:
            self.tell_estimator(cmd, meas.t, self.friction_client,
                                SetBool.Request(data=cmd.friction_run), 'friction run',
                                'friction run began' if cmd.friction_run
                                else 'friction run ended')
        else:
            self.publish(cmd, meas.t)

    def tell_estimator(self, cmd, t: float, client, request, what: str, done: str) -> None:
        """Call the estimator's service first, then answer k (lock-step order)."""
        if not client.service_is_ready():
            self.fail_estimator_call(cmd.k, t, what, f'{client.srv_name} not available')
            return
        self.shifting = cmd
        future = client.call_async(request)
        future.add_done_callback(lambda f: self.on_told(f, cmd, t, what, done))

    def on_told(self, future, cmd, t: float, what: str, done: str) -> None:
        self.shifting = None
        resp = future.result()
        if resp is None or not resp.success:
            self.fail_estimator_call(cmd.k, t, what, resp.message if resp else 'no answer')
            return
        self.diag.set(self.diag.level, done)
        self.publish(cmd, t)

    def fail_estimator_call(self, k: int, t: float, what: str, reason: str) -> None:
        self.controller.trip(f'{what} refused: {reason}')
        self.diag.set(ERROR, f'output disabled: {self.controller.fault}')
        self.publish(self.controller.disabled(k), t)

    def publish(self, cmd, t: float) -> None:
        self.last_k = cmd.k
        frame = self.settings.frame_id
        msg, dq = conv.command_to_msgs(cmd, t, frame, self.get_name(),
                                       self.last_msgs or (None, None))
        self.last_msgs = (msg, dq)              # cached first: a re-send replays it
        publish_loop(self.pub_cmd, msg, self.diag)       # the loop's message first
        publish_loop(self.pub_dq, dq, self.diag)
        for pending in (self.est, self.meas):     # re-sent copies of answered samples
            for k in [k for k in pending if k <= cmd.k]:
                del pending[k]
        self.diag.tick(lambda: {'k': cmd.k, 'enabled': cmd.enabled})

    def fail(self, k: int, reason: str) -> None:
        self.controller.trip(reason)
        self.meas.pop(k, None)
        self.publish(self.controller.disabled(k), k * self.cfg.inverter.T_s)

    def watchdog(self) -> None:
        """
        Report a late estimate; trip only if the estimator has left the graph.

        Lock-step time stands still while the estimator is slow (a loaded machine, a paused
        process), so waiting is safe and keeps the trajectory; a dead estimator is found
        by DDS (its publisher disappears) and ends the wait with a named fault.
        """
        if self.sensored or not self.meas:
            return
        k, (_meas, t_rx) = min(self.meas.items())
        waited = time.monotonic() - t_rx
        if waited <= self.settings.estimate_timeout:
            return
        if self.estimator_seen and self.count_publishers('estimator_state') == 0:
            self.controller.trip(f'no estimator_state for sample {k}: no node publishes '
                                 f'estimator_state any more (ekf_estimator gone)')
            self.try_step(k, timed_out=True)        # answer it without the estimate
        else:
            self.diag.set(WARN, f'waiting {waited:.0f} s for estimator_state k={k}')


def main(args=None) -> None:
    run(PositionControllerNode, args)


if __name__ == '__main__':
    main()
