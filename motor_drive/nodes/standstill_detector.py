"""
standstill_detector: standstill position detection on request (Persson ch. 5).

``~/detect`` (Detect.srv) claims the inverter's command authority (the MAM excitation
uses its power stage; the controller's commands are overridden meanwhile), runs the six
high-frequency measurements through the inverter's ``~/mam_measure`` front end, gives the
authority back, estimates the position with the reference table, publishes
``standstill_result`` (latched, once ``node.result_readers`` readers are matched) and
returns it. A refused claim, a refused, timed-out or non-finite measurement ends the
detection as FAILED with the reason; the authority is released in every case (and its
lease expires should this node die).

``method: dc_alignment`` (the classical baseline, core.standstill.dc_alignment) commands
the inverter through the lock-step loop instead: its loop node
``standstill_detector_dc_alignment`` holds the authority (the inverter checks the node that
publishes each command), the measurements are stamped with that name, it answers each with a
voltage command marked ``start_up`` (not counted in the scenario), and estimator and
controller stand aside.
"""

import dataclasses
import threading
import time

from motor_drive_msgs.msg import Measurement, StandstillResult, VoltageCommand
from motor_drive_msgs.srv import CommandAuthority, Detect, MamMeasure, PulseMeasure
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import config_dir
from motor_drive.core.standstill.dc_alignment import DcAligner
from motor_drive.core.standstill.mam import ReferenceTable, SEQUENCE
from motor_drive.core.standstill import pulses
from motor_drive.core.standstill.pulses import PulseTable
from motor_drive.core.startup import dc_alignment_result, mam_result, pulses_result
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.common import Diagnostics, ERROR, make_executor, OK, publish_loop, run
from motor_drive.nodes.params import declare_config, declare_drive_config
from motor_drive.nodes.qos import LOCKSTEP, RESULT_QOS

METHODS = ('mam', 'dc_alignment')

__all__ = ['StandstillDetectorNode', 'main']


@dataclasses.dataclass(frozen=True)
class StandstillDetectorSettings:
    """Node settings of standstill_detector (parameters ``node.*``)."""

    measurement_timeout: float = dataclasses.field(default=10.0, metadata=spec(
        's', gt=0.0, le=600.0, doc='wall time to wait for the answer of one front-end '
        'measurement'))
    discovery_timeout: float = dataclasses.field(default=30.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='wall time to wait for an inverter service to appear '
        '(discovery here can take seconds)'))
    sample_timeout: float = dataclasses.field(default=10.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='DC alignment: wall time without a measurement before '
        'it fails'))
    recorder: bool = dataclasses.field(default=False, metadata=spec(
        doc='DC alignment: wait for a recorder to match voltage_command as well'))
    detect_on_start: bool = dataclasses.field(default=False, metadata=spec(
        doc='detect once by itself when the front end appears (ros2 launch start-up)'))
    result_readers: int = dataclasses.field(default=0, metadata=spec(
        ge=0, le=64, doc='readers standstill_result waits for before it is published (the '
        'estimator, the inverter when it starts on the result, a recorder)'))
    frame_id: str = 'motor'

    def __post_init__(self) -> None:
        check_fields(self)


class StandstillDetectorNode(Node):
    """MAM detector; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('standstill_detector', **kwargs)
        _cls, self.cfg = declare_drive_config(self)
        self.settings = declare_config(self, StandstillDetectorSettings,
                                       StandstillDetectorSettings(), prefix='node.')
        # MAM and DC alignment are the linear motor's, current pulses the HSM's (§5.3)
        st = self.cfg.startup
        if self.cfg.motor.kind == 'linear_pmsm':
            self.methods = METHODS
            self.table = ReferenceTable.load(config_dir() / 'mam' / st.table,
                                             self.cfg.motor.name)
        else:
            self.methods = ('pulses',)
            self.table = (PulseTable.load(config_dir() / 'pulses' / st.pulse_table,
                                          self.cfg.motor.name)
                          if st.pulse_estimate == 'table' else None)
        group = ReentrantCallbackGroup()
        self.front_end = self.create_client(MamMeasure, 'inverter_sim/mam_measure',
                                            callback_group=group)
        self.pulse_front_end = self.create_client(PulseMeasure, 'inverter_sim/pulse_measure',
                                                  callback_group=group)
        self.authority = self.create_client(CommandAuthority, 'inverter_sim/command_authority',
                                            callback_group=group)
        self.pub = self.create_publisher(StandstillResult, 'standstill_result', RESULT_QOS)
        self.create_service(Detect, '~/detect', self.on_detect, callback_group=group)
        self.diag = Diagnostics(self, 1)
        self._busy = threading.Lock()
        if self.settings.detect_on_start:
            # steady clock: with use_sim_time the node clock waits for /clock, which the
            # inverter publishes only once the loop runs, after this detection
            self._auto = self.create_timer(0.2, self.detect_once, callback_group=group,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
        points = (len(getattr(self.table, 'positions', getattr(self.table, 'theta', ())))
                  if self.table is not None else 0)
        self.diag.set(OK, f'ready: {", ".join(self.methods)}, table of {points} points')

    def _call(self, client, request, what: str):
        """Call a service of the inverter; raise ConfigError naming what went wrong."""
        self._wait_for_service(client)
        timeout = self.settings.measurement_timeout
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            future.cancel()
            raise ConfigError(f'{what}: no answer within {timeout} s')
        resp = future.result()
        if not resp.success:
            raise ConfigError(f'{what} refused: {resp.message}')
        return resp

    def _wait_for_service(self, client) -> None:
        """Wait (with progress in the log) for a service; raise ConfigError after the timeout."""
        name, timeout = client.srv_name.lstrip('/'), self.settings.discovery_timeout
        deadline = time.monotonic() + timeout
        while not client.wait_for_service(timeout_sec=min(5.0, timeout)):
            if time.monotonic() >= deadline:
                raise ConfigError(f'{name} not available within {timeout} s')
            self.get_logger().info(f'waiting for {name} ...')

    def _measure(self, phase: str, sign: int) -> float:
        """One front-end measurement (Persson §5.4.1)."""
        req = MamMeasure.Request(source=self.get_name(), phase=phase, sign=sign,
                                 frequency=self.cfg.startup.frequency,
                                 i_hat=self.cfg.startup.i_hat)
        return self._call(self.front_end, req, f'MAM front end ({phase}, {sign:+d})').amplitude

    def _claim(self, claim: bool, lease: float = None, wait: bool = True,
               source: str = '') -> None:
        """Claim (or release) the inverter's command authority for the detection."""
        if lease is None:
            lease = self.settings.measurement_timeout * (len(SEQUENCE) + 1)
        req = CommandAuthority.Request(source=source or self.get_name(), claim=claim,
                                       lease=lease)
        if not wait:                  # a renewal while the loop runs
            self.authority.call_async(req)
            return
        self._call(self.authority, req, 'command authority ' + ('claim' if claim else 'release'))

    def _release(self, source: str = '') -> None:
        try:
            self._claim(False, source=source)
        except ConfigError as exc:          # the lease still ends it
            self.diag.set(ERROR, f'could not give the command authority back: {exc}')

    def _pulse(self, phase: str, sign: int, u: float, duration: float) -> float:
        """One current pulse through the inverter (Persson §5.3)."""
        req = PulseMeasure.Request(source=self.get_name(), phase=phase, sign=sign, voltage=u,
                                   duration=duration)
        return self._call(self.pulse_front_end, req,
                          f'pulse ({phase}, {sign:+d})').peak_current

    def _pulses(self):
        """The §5.3 sequence, holding the command authority meanwhile."""
        st = self.cfg.startup
        try:
            self._claim(True)
            peaks = pulses.run_pulses(self._pulse, st.pulse_voltage, st.pulse_time)
        finally:
            self._release()
        return pulses_result(st, peaks, self.table, self.cfg.drive_model,
                             self.cfg.pulses.saturation_current)

    def _measure_all(self) -> dict:
        """The six measurements of (5.12), holding the command authority meanwhile."""
        try:
            self._claim(True)       # inside: a claim that timed out may still be granted
            return {k: self._measure(*k) for k in SEQUENCE}
        finally:
            self._release()

    def _align(self):
        """DC alignment through the lock-step loop, holding the command authority."""
        cfg, settings = self.cfg, self.settings
        aligner = DcAligner(cfg.dc_alignment, cfg.drive_model, cfg.inverter.T_s)
        state = {'k': -1, 'cmd': None, 'seen': time.monotonic(), 'renewed': 0.0,
                 'error': ''}
        done = threading.Event()        # the last alignment command is out ...
        applied = threading.Event()     # ... and the inverter has applied it
        lease = 3.0 * settings.sample_timeout
        # the per-sample path gets its own node and events executor: the multi-threaded
        # executor that serves ~/detect answers a lock-step loop at ~15 samples/s. That
        # node holds the command authority: the inverter checks the publishing node.
        name = f'{self.get_name()}_dc_alignment'
        loop = rclpy.create_node(name, context=self.context, namespace=self.get_namespace())
        pub = loop.create_publisher(VoltageCommand, 'voltage_command', LOCKSTEP)

        def on_measurement(msg) -> None:
            if msg.command_authority != name:
                return
            k = int(msg.k)
            if k == state['k']:
                publish_loop(pub, state['cmd'], self.diag)   # the inverter re-sent it
                return
            if done.is_set():
                applied.set()                   # sample k_last + 1: k_last was applied
                return
            now = state['seen'] = time.monotonic()
            if now - state['renewed'] > 1.0:
                state['renewed'] = now
                self._claim(True, lease, wait=False, source=name)
            try:
                meas = conv.measurement_from_msg(msg)
            except conv.MessageError as exc:
                state['error'] = f'DC alignment: bad measurement k={msg.k}: {exc}'
                done.set()
                return
            cmd = VoltageCommand(k=meas.k, u_ab=list(aligner.step(meas.i_ab)), enabled=True,
                                 source=name, start_up=True)
            cmd.header.stamp = conv.stamp(meas.t)
            cmd.header.frame_id = settings.frame_id
            state['k'], state['cmd'] = meas.k, cmd
            publish_loop(pub, cmd, self.diag)
            if aligner.done:
                done.set()

        loop.create_subscription(Measurement, 'measurement', on_measurement, LOCKSTEP)
        executor = make_executor(self.context)
        executor.add_node(loop)
        stop = threading.Event()

        def spin() -> None:
            try:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=0.05)
            except Exception as exc:          # noqa: BLE001 - ends the alignment, named
                state['error'] = f'DC alignment: {type(exc).__name__}: {exc}'
                done.set()
        thread = threading.Thread(target=spin, daemon=True)
        thread.start()
        timeout = settings.sample_timeout
        try:
            # every reader of the commands (inverter, and the recorder) first, so the bag
            # misses none of them
            deadline = time.monotonic() + timeout
            while pub.get_subscription_count() < 1 + settings.recorder:
                if time.monotonic() > deadline:
                    raise ConfigError(f'DC alignment: voltage_command has no reader within '
                                      f'{timeout} s')
                time.sleep(0.02)
            self._claim(True, lease, source=name)
            state['seen'] = time.monotonic()
            while not done.wait(0.2):
                if time.monotonic() - state['seen'] > timeout:
                    raise ConfigError(f'DC alignment: no measurement within {timeout} s '
                                      f'(is the loop running?)')
            if state['error']:
                raise ConfigError(state['error'])
            # give the authority back only once the inverter has applied the last command
            applied.wait(timeout)
            # and destroy the publisher only once every reader has the commands: a slow
            # recorder (nice 10 on a busy machine) lagged 300-960 samples behind, and a
            # deleted writer's unacknowledged samples are gone (seen in the busy soak)
            if not pub.wait_for_all_acked(Duration(seconds=timeout)):
                self.get_logger().warning(f'DC alignment: voltage_command not acknowledged '
                                          f'by every reader within {timeout} s')
        finally:
            done.set()
            self._release(name)
            stop.set()
            thread.join()
            executor.shutdown()
            loop.destroy_node()
        return dc_alignment_result(aligner.theta_e, aligner.samples * aligner.T_s,
                                   cfg.drive_model)

    def detect_once(self) -> None:
        """The start-up sequence without an orchestrator: one detection at power-on."""
        client = self.pulse_front_end if self.methods == ('pulses',) else self.front_end
        if client.service_is_ready():
            self._auto.cancel()
            self.on_detect(Detect.Request(method=self.methods[0]), Detect.Response())

    def on_detect(self, request, response):
        msg = StandstillResult()
        msg.header.frame_id = self.settings.frame_id
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.method = request.method or self.methods[0]
        if msg.method not in self.methods:
            msg.status, msg.reason = StandstillResult.STATUS_FAILED, \
                f'method {msg.method!r} not offered here {self.methods}'
        elif not self._busy.acquire(blocking=False):
            msg.status, msg.reason = StandstillResult.STATUS_FAILED, 'a detection is running'
        else:
            try:
                if msg.method == 'mam':
                    r = mam_result(self.cfg.startup, self._measure_all(), self.table,
                                   self.cfg.drive_model)
                elif msg.method == 'pulses':
                    r = self._pulses()
                else:
                    r = self._align()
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
        readers = self._publish_result(msg)
        if msg.status == StandstillResult.STATUS_FAILED:
            self.diag.set(ERROR, f'detection failed: {msg.reason}')
        else:
            self.diag.set(OK, f'detected {msg.position:.5f} {self.cfg.motor.position_unit} '
                          f'(theta_e {msg.theta_e:.3f} rad), standstill_result published to '
                          f'{readers} reader(s)')
        response.result = msg
        return response

    def _publish_result(self, msg: StandstillResult) -> int:
        """
        Publish the result once its readers are matched, and wait until each one has it.

        The result is latched, but a Fast DDS reader that matches a transient-local writer
        after the write can miss the sample (eProsima/Fast-DDS#3822, open): once in the busy
        soak the estimator never got a result the recorder had, and the drive never
        started. So, as the lock-step writers do, publish to matched readers only.
        """
        want, timeout = self.settings.result_readers, self.settings.discovery_timeout
        deadline = time.monotonic() + timeout
        while (have := self.pub.get_subscription_count()) < want:
            if time.monotonic() > deadline:
                self.get_logger().warning(f'standstill_result: {have} of {want} reader(s) '
                                          f'within {timeout} s; published for late joiners')
                break
            self.diag.set(self.diag.level, f'waiting for the readers of standstill_result '
                          f'({have} of {want})')
            time.sleep(0.02)
        self.pub.publish(msg)
        if not self.pub.wait_for_all_acked(Duration(seconds=timeout)):
            self.get_logger().warning(f'standstill_result not acknowledged by every reader '
                                      f'within {timeout} s')
        return have


def main(args=None) -> None:
    # multi-threaded: ~/detect waits for the front end's answers (or the DC alignment's
    # samples) in its own thread
    run(StandstillDetectorNode, args, lambda: MultiThreadedExecutor(num_threads=3))


if __name__ == '__main__':
    main()
