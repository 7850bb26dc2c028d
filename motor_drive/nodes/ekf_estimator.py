"""
ekf_estimator: stator-frame EKF (Persson §4.6) on the measurement stream.

Publishes ``estimator_state`` for every measurement k, ``joint_states`` for robot stacks,
and serves ``~/reset`` (ResetEstimator), ``~/shift`` (ShiftEstimate, the homing
correction), ``~/hold`` (HoldPosition, the controller's field hold: core.control.
field_hold) and ``~/follow_field`` (FollowField, the stepper microstepped: core.control.
microstep). With ``startup.redetect`` a lost lock asks ``standstill_detector/detect`` for
a new detection once the glider has had time to come to rest (core.startup.Redetection);
the estimate of that sample is held until the answer, so the loop stays in lock-step and
the graph re-detects at the same sample as the in-process runner. A malformed measurement
or a skipped/stale sample index is reported and marks the estimate LOST, so the controller
disables its output. Samples that another source commands (Measurement.command_authority:
the detector's DC alignment) are not estimated.
"""

import dataclasses
import time

from motor_drive_msgs.msg import EstimatorState, Measurement, StandstillResult
from motor_drive_msgs.srv import (Detect, FollowField, HoldPosition, ResetEstimator,
                                  ShiftEstimate)
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from motor_drive.core.config import check_fields, spec
from motor_drive.core.drive import STATUS_LOST, STATUS_TRACKING
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import drive_estimator
from motor_drive.core.startup import Redetection
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.common import Diagnostics, ERROR, OK, publish_loop, run, WARN
from motor_drive.nodes.params import declare_config, declare_drive_config
from motor_drive.nodes.qos import LOCKSTEP, RESULT_QOS, STATUS

__all__ = ['EkfEstimatorNode', 'EkfEstimatorSettings', 'main']


@dataclasses.dataclass(frozen=True)
class EkfEstimatorSettings:
    """Node settings of ekf_estimator (parameters ``node.*``)."""

    joint_name: str = 'linear_axis'
    joint_state_every: int = dataclasses.field(default=10, metadata=spec(
        'samples', ge=1, le=10 ** 9))
    diagnostics_every: int = dataclasses.field(default=1250, metadata=spec(
        'samples', ge=1, le=10 ** 9))
    frame_id: str = 'motor'
    require_standstill: bool = dataclasses.field(default=False, metadata=spec(
        doc='estimate only after a standstill_result initialised the filter'))
    recorder: bool = dataclasses.field(default=False, metadata=spec(
        doc='before the first estimate, wait for a recorder to match estimator_state'))
    redetect_timeout: float = dataclasses.field(default=30.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='wall time to wait for a re-detection before the held '
        'estimate goes out LOST'))
    drive_source: str = dataclasses.field(default='position_controller', metadata=spec(
        doc='estimate the samples this source commands (Measurement.command_authority)'))

    def __post_init__(self) -> None:
        check_fields(self)


class EkfEstimatorNode(Node):
    """EKF estimator; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('ekf_estimator', **kwargs)
        _cls, cfg = declare_drive_config(self)
        self.settings = declare_config(self, EkfEstimatorSettings, EkfEstimatorSettings(),
                                       prefix='node.')
        self.estimator = drive_estimator(cfg)
        self.startup = cfg.startup
        self.redetect = (Redetection(cfg.startup, cfg.inverter.T_s)
                         if cfg.startup.redetect and cfg.startup.method != 'known' else None)
        self.held = None              # the estimate waiting for a re-detection ...
        self._held_since = 0.0        # ... since this wall time
        self.last_k = None
        self.initialised = not self.settings.require_standstill
        self.last_msg = None          # answer to a re-sent measurement
        self._msg = EstimatorState()  # reused every sample
        self.fault = ''
        self._identified = ''         # the power-on identification's result, once logged
        self.diag = Diagnostics(self, self.settings.diagnostics_every)
        self.pub_state = self.create_publisher(EstimatorState, 'estimator_state', LOCKSTEP)
        self.pub_joint = self.create_publisher(JointState, 'joint_states', STATUS)
        self.create_subscription(Measurement, 'measurement', self.on_measurement, LOCKSTEP)
        self.create_service(ResetEstimator, '~/reset', self.on_reset)
        self.create_service(ShiftEstimate, '~/shift', self.on_shift)
        self.create_service(HoldPosition, '~/hold', self.on_hold)
        self.create_service(FollowField, '~/follow_field', self.on_follow_field)
        self.create_service(SetBool, '~/friction_run', self.on_friction_run)
        self.detect = self.create_client(Detect, 'standstill_detector/detect')
        if self.redetect is not None:
            self.create_timer(0.25, self.watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_subscription(StandstillResult, 'standstill_result', self.on_standstill,
                                 RESULT_QOS)
        self.diag.set(OK, f'ready ({cfg.ekf.implementation} EKF, convention '
                      f'{cfg.ekf.convention})')

    def on_reset(self, request, response):
        self.estimator.reset(request.position, request.position_std)
        self.fault = ''
        self.diag.set(OK, f'reset at {self.estimator.model.position_text(request.position)}')
        response.success, response.message = True, 'reset'
        return response

    def answer(self, response, what: str, apply, done: str):
        """Apply a controller's call before the next sample; a refusal names it (ERROR)."""
        try:
            apply()
        except ConfigError as exc:
            response.success, response.message = False, str(exc)
            self.diag.set(ERROR, f'{what} refused: {exc}')
            return response
        response.success, response.message = True, done
        return response

    def on_shift(self, request, response):
        """Homing correction from the controller, before the next sample (core.homing)."""
        response = self.answer(response, 'shift', lambda: self.estimator.shift(request.shift),
                               'shifted')
        if response.success:
            self.diag.set(self.diag.level, f'homed: position estimate shifted by '
                          f'{1e3 * request.shift:.2f} mm')
        return response

    def on_hold(self, request, response):
        """The controller's field hold began or ended, before the next sample."""
        held = (request.position, request.position_std) if request.active else ()
        return self.answer(response, 'hold', lambda: self.estimator.hold(held),
                           'held' if held else 'released')

    def on_follow_field(self, request, response):
        """The controller's microstepping began or ended, before the next sample."""
        follow = (request.angle_std,) if request.active else ()
        return self.answer(response, 'follow_field', lambda: self.estimator.follow_field(follow),
                           'following' if follow else 'ended')

    def on_friction_run(self, request, response):
        """The controller's start-up friction run began or ended, before the next sample."""
        return self.answer(response, 'friction_run',
                           lambda: self.estimator.friction_run(request.data),
                           'began' if request.data else 'ended')

    def on_standstill(self, msg: StandstillResult) -> None:
        """Initialise from a detection before the first sample; later only via ~/reset."""
        if self.last_k is not None:
            if self.redetect is None:       # (a re-detection's result comes as the answer)
                self.diag.set(WARN, 'standstill_result ignored while estimating: use ~/reset')
        elif msg.status == StandstillResult.STATUS_SUCCEEDED:
            self.estimator.reset(msg.position, msg.position_std)
            self.initialised = True
            self.fault = ''
            self.diag.set(OK, f'initialised by {msg.method} at '
                          f'{self.estimator.model.position_text(msg.position)}')
        else:
            self.fault = f'standstill detection failed: {msg.reason}'
            self.diag.set(ERROR, self.fault)

    def ready(self) -> bool:
        """Before the first estimate: initialised and the readers matched (else say why)."""
        if not self.initialised:
            # with the publishers this node's participant has discovered: a result the
            # recorder got and this node never did (busy soak, 2026-12-18) needs telling
            # a discovery that never happened from a sample that was lost
            why = (f'waiting for standstill_result before the first estimate '
                   f'({self.count_publishers("standstill_result")} publisher(s) discovered)')
        elif self.pub_state.get_subscription_count() < 1 + self.settings.recorder:
            why = 'waiting for the readers of estimator_state'
        else:
            return True
        if self.diag.level != ERROR:
            self.diag.set(WARN, why)
        return False

    def _sequence_fault(self, k: int) -> str:
        if self.last_k is None or k == self.last_k + 1:
            return ''
        if k <= self.last_k:
            return 'stale'
        return f'skipped samples {self.last_k + 1}..{k - 1}'

    def on_measurement(self, msg: Measurement) -> None:
        if msg.command_authority not in ('', self.settings.drive_source):
            return      # a sample the standstill detector commands (DC alignment)
        try:
            meas = conv.measurement_from_msg(msg)
        except conv.MessageError as exc:
            self.fault = f'bad measurement k={msg.k}: {exc}'
            self.diag.set(ERROR, self.fault)
            self.publish_lost(int(msg.k))
            self.last_k = int(msg.k)
            return
        if self.last_k is None and not self.ready():
            return        # the inverter re-sends the sample until this node answers
        if self.held is not None:
            return                    # re-sent sample k while its re-detection runs
        if meas.k == self.last_k and self.last_msg is not None:
            # the inverter re-sent sample k
            publish_loop(self.pub_state, self.last_msg, self.diag)
            return
        seq = self._sequence_fault(meas.k)
        if seq == 'stale':
            self.diag.set(WARN, f'stale measurement k={meas.k} after {self.last_k}: ignored')
            return
        if seq and not self.fault:
            self.fault = seq
            self.diag.set(ERROR, f'measurement stream: {seq}')
        if self.last_k is None and self.diag.level == WARN:
            self.diag.set(OK, f'estimating from sample {meas.k}')
        self.last_k = meas.k
        est = self.estimator.update(meas)
        if self.estimator.identified and self._identified != self.estimator.identified:
            self._identified = self.estimator.identified
            self.get_logger().info(self._identified)
        lock_lost = est.status != STATUS_TRACKING     # the monitor's verdict (not the stream's)
        if self.fault:
            est = dataclasses.replace(est, status=STATUS_LOST, fault=self.fault)
        elif est.fault and self.diag.level != ERROR:
            self.diag.set(ERROR, f'lock lost: {est.fault}')
        frame = self.settings.frame_id
        msg = conv.estimate_to_msg(est, meas.t, frame, self._msg)
        if self.redetect is not None and self.redetect.due(meas.k, lock_lost):
            self.estimator.predict(meas)
            self.redetect_now(msg)
            return
        self.last_msg = msg
        publish_loop(self.pub_state, msg, self.diag)
        self.estimator.predict(meas)      # after publishing: off the loop's critical path
        self.diag.tick(lambda: {'k': meas.k, 'nis': f'{est.nis:.3g}', 'innovation_rms':
                                f'{self.estimator.monitor.innovation_rms:.3g}'})
        if meas.k % self.settings.joint_state_every == 0:
            js = JointState()
            js.header.stamp = conv.stamp(meas.t)
            js.header.frame_id = frame
            js.name = [self.settings.joint_name]
            js.position, js.velocity, js.effort = [est.x[3]], [est.x[2]], [est.x[4]]
            self.pub_joint.publish(js)

    def redetect_now(self, msg: EstimatorState) -> None:
        """Ask for a new standstill detection; publish the held estimate on the answer."""
        if not self.detect.service_is_ready():
            self.diag.set(ERROR, f'{self.fault or "lock lost"}; re-detection impossible: '
                          'standstill_detector/detect not available')
            self.release(msg)
            return
        self.held, self._held_since = msg, time.monotonic()
        self.diag.set(WARN, f'lock lost: re-detection {self.redetect.attempts} of '
                      f'{self.startup.redetect_attempts}')
        future = self.detect.call_async(Detect.Request(method=self.startup.method))
        future.add_done_callback(self.on_redetected)

    def watchdog(self) -> None:
        timeout = self.settings.redetect_timeout
        if self.held is not None and time.monotonic() - self._held_since > timeout:
            self.end_redetection(None, f'no answer within {timeout} s')

    def on_redetected(self, future) -> None:
        try:
            r = future.result().result
        except Exception as exc:          # noqa: BLE001 - the reason goes to diagnostics
            r, why = None, f'{type(exc).__name__}: {exc}'
        else:
            why = r.reason
        self.end_redetection(r, why)

    def end_redetection(self, r, why: str) -> None:
        """Re-initialise from a successful result; publish the held estimate either way."""
        if self.held is None:
            return                        # the answer came after the timeout
        if r is not None and r.status == StandstillResult.STATUS_SUCCEEDED:
            self.estimator.reset(r.position, r.position_std, homing=self.startup.homing)
            self.fault = ''
            self.diag.set(OK, f're-detected by {r.method} at '
                          f'{self.estimator.model.position_text(r.position)}')
        else:
            self.diag.set(ERROR, f're-detection failed: {why}')
        msg, self.held = self.held, None
        self.release(msg)

    def release(self, msg: EstimatorState) -> None:
        self.last_msg = msg
        publish_loop(self.pub_state, msg, self.diag)

    def publish_lost(self, k: int) -> None:
        msg = EstimatorState()
        msg.k = k
        msg.status = EstimatorState.STATUS_LOST
        msg.fault = self.fault
        self.last_msg = msg
        publish_loop(self.pub_state, msg, self.diag)


def main(args=None) -> None:
    run(EkfEstimatorNode, args)


if __name__ == '__main__':
    main()
