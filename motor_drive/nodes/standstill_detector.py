"""
standstill_detector: MAM standstill position detection on request (Persson §5.4).

``~/detect`` (Detect.srv) runs the six high-frequency measurements through the inverter's
``~/mam_measure`` front end, estimates the position with the reference table, publishes
``standstill_result`` (latched) and returns it. MAM commands no voltage: the inverter's
power stage stays with its current owner. A refused, timed-out or non-finite
measurement ends the detection as FAILED with the reason.
"""

import dataclasses
import threading

from motor_drive_msgs.msg import StandstillResult
from motor_drive_msgs.srv import Detect, MamMeasure
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import config_dir, DriveConfig
from motor_drive.core.standstill.mam import ReferenceTable, SEQUENCE
from motor_drive.core.startup import mam_result
from motor_drive.nodes.common import Diagnostics, ERROR, OK, run
from motor_drive.nodes.params import declare_config
from motor_drive.nodes.qos import RESULT_QOS

__all__ = ['StandstillDetectorNode', 'main']


@dataclasses.dataclass(frozen=True)
class StandstillDetectorSettings:
    """Node settings of standstill_detector (parameters ``node.*``)."""

    measurement_timeout: float = dataclasses.field(default=2.0, metadata=spec(
        's', gt=0.0, le=600.0, doc='wall time to wait for one front-end measurement'))
    detect_on_start: bool = dataclasses.field(default=False, metadata=spec(
        doc='detect once by itself when the front end appears (ros2 launch start-up)'))
    frame_id: str = 'motor'

    def __post_init__(self) -> None:
        check_fields(self)


class StandstillDetectorNode(Node):
    """MAM detector; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('standstill_detector', **kwargs)
        self.cfg = declare_config(self, DriveConfig, DriveConfig())
        self.settings = declare_config(self, StandstillDetectorSettings,
                                       StandstillDetectorSettings(), prefix='node.')
        self.table = ReferenceTable.load(config_dir() / 'mam' / self.cfg.startup.table,
                                         self.cfg.motor.name)
        group = ReentrantCallbackGroup()
        self.front_end = self.create_client(MamMeasure, 'inverter_sim/mam_measure',
                                            callback_group=group)
        self.pub = self.create_publisher(StandstillResult, 'standstill_result', RESULT_QOS)
        self.create_service(Detect, '~/detect', self.on_detect, callback_group=group)
        self.diag = Diagnostics(self, 1)
        self._busy = threading.Lock()
        if self.settings.detect_on_start:
            self._auto = self.create_timer(0.2, self.detect_once, callback_group=group)
        self.diag.set(OK, f'ready: table {self.cfg.startup.table} '
                      f'({len(self.table.positions)} positions)')

    def _measure(self, phase: str, sign: int) -> float:
        """One front-end measurement; raise ConfigError naming what went wrong."""
        timeout = self.settings.measurement_timeout
        if not self.front_end.wait_for_service(timeout_sec=timeout):
            raise ConfigError(f'MAM front end inverter_sim/mam_measure not available '
                              f'within {timeout} s')
        req = MamMeasure.Request(phase=phase, sign=sign, frequency=self.cfg.startup.frequency,
                                 i_hat=self.cfg.startup.i_hat)
        done = threading.Event()
        future = self.front_end.call_async(req)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            future.cancel()
            raise ConfigError(f'MAM front end: no answer for ({phase}, {sign:+d}) '
                              f'within {timeout} s')
        resp = future.result()
        if not resp.success:
            raise ConfigError(f'MAM front end refused ({phase}, {sign:+d}): {resp.message}')
        return resp.amplitude

    def detect_once(self) -> None:
        """The start-up sequence without an orchestrator: one detection at power-on."""
        if self.front_end.service_is_ready():
            self._auto.cancel()
            self.on_detect(Detect.Request(method='mam'), Detect.Response())

    def on_detect(self, request, response):
        msg = StandstillResult()
        msg.header.frame_id = self.settings.frame_id
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.method = 'mam'
        if request.method not in ('', 'mam'):
            msg.status, msg.reason = StandstillResult.STATUS_FAILED, \
                f'method {request.method!r} not offered here (mam)'
        elif not self._busy.acquire(blocking=False):
            msg.status, msg.reason = StandstillResult.STATUS_FAILED, 'a detection is running'
        else:
            try:
                u = {k: self._measure(*k) for k in SEQUENCE}
                r = mam_result(self.cfg.startup, u, self.table, self.cfg.drive_model)
                msg.status = (StandstillResult.STATUS_SUCCEEDED if r.ok
                              else StandstillResult.STATUS_FAILED)
                msg.reason = r.reason
                msg.theta_e, msg.position, msg.position_std = r.theta_e, r.position, \
                    r.position_std
                msg.position_in_period = r.position % self.cfg.motor.pole_period
                msg.polarity_resolved = r.polarity_resolved
                msg.measurements, msg.duration = r.measurements, r.duration
            except ConfigError as exc:
                msg.status, msg.reason = StandstillResult.STATUS_FAILED, str(exc)
            finally:
                self._busy.release()
        if msg.status == StandstillResult.STATUS_FAILED:
            self.diag.set(ERROR, f'detection failed: {msg.reason}')
        else:
            self.diag.set(OK, f'detected {1e3 * msg.position:.2f} mm '
                          f'(theta_e {msg.theta_e:.3f} rad)')
        self.pub.publish(msg)
        response.result = msg
        return response


def main(args=None) -> None:
    # multi-threaded: ~/detect waits for the front end's answers in its own thread
    run(StandstillDetectorNode, args, lambda: MultiThreadedExecutor(num_threads=2))


if __name__ == '__main__':
    main()
