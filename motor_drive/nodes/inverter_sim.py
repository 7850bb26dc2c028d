"""
inverter_sim: the simulated power stage and plant, owner of simulated time.

Lock-step (default): publish measurement k (and truth, /clock), wait for the voltage
command of k, apply it, integrate to k+1. Real-time: free-run at ``node.realtime_rate``
samples per wall second, apply commands that arrived, count missed deadlines.

Command authority (DESIGN.md §5) is explicit: ``~/command_authority`` (CommandAuthority.srv)
hands it from the default owner (the position controller) to a claimant such as the
standstill detector and back; ``command_authority`` (latched std_msgs/String) says who
holds it. Only the holder's commands are applied, checked by the node that published them
(its DDS publisher gid, looked up in the graph), not by the name they carry; others are
ignored and reported once, and never step the plant. The MAM front end serves only the
holder, and an expired lease falls back to the default owner with the output off.

No wall-clock timeout changes a lock-step trajectory: a slow answer is reported, and the
output is cut only when the holder has left the graph (a dead process, found by DDS).
"""

import dataclasses
import math
import time

from motor_drive_msgs.msg import Measurement, PlantTruth, StandstillResult, VoltageCommand
from motor_drive_msgs.srv import CommandAuthority, MamMeasure, PulseMeasure
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from std_srvs.srv import Trigger

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import build_blocks
from motor_drive.core.standstill.mam_physics import MamFrontEnd
from motor_drive.core.standstill.pulse_physics import PulseFrontEnd
from motor_drive.nodes import conversions as conv
from motor_drive.nodes.common import Diagnostics, ERROR, OK, publish_loop, run, WARN
from motor_drive.nodes.params import declare_config, declare_drive_config
from motor_drive.nodes.qos import AUTHORITY_QOS, LOCKSTEP, RESEND_PERIOD, RESULT_QOS, STATUS

__all__ = ['InverterSimNode', 'InverterSimSettings', 'main']


@dataclasses.dataclass(frozen=True)
class InverterSimSettings:
    """Node settings of inverter_sim (parameters ``node.*``)."""

    mode: str = dataclasses.field(default='lockstep', metadata=spec(
        choices=('lockstep', 'realtime')))
    realtime_rate: float = dataclasses.field(default=1000.0, metadata=spec(
        'samples/s', gt=0.0, le=1e5, doc='wall-clock sample rate in real-time mode'))
    miss_limit: int = dataclasses.field(default=10, metadata=spec(
        'samples', ge=1, le=10 ** 6, doc='real-time: consecutive misses before the output is cut'))
    autostart: bool = True
    require_standstill: bool = dataclasses.field(default=False, metadata=spec(
        doc='start only after a successful standstill_result (ros2 launch start-up)'))
    mam_front_end: bool = dataclasses.field(default=True, metadata=spec(
        doc='offer ~/mam_measure (false: no MAM hardware, requests time out)'))
    mam_fault: str = dataclasses.field(default='none', metadata=spec(
        choices=('none', 'non_finite', 'saturated'), doc='fault injection of the MAM front end'))
    mam_rail: float = dataclasses.field(default=1.0, metadata=spec(
        'V', gt=0.0, le=100.0, doc='full scale of the MAM amplifier; readings clip there'))
    recorder: bool = dataclasses.field(default=False, metadata=spec(
        doc='also wait for a recorder to be matched to every loop topic before sample 0'))
    min_subscribers: int = dataclasses.field(default=2, metadata=spec(
        '', ge=0, le=100, doc='measurement subscribers to wait for before sample 0'))
    command_timeout: float = dataclasses.field(default=2.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='wall time without a command before it is reported; '
        'lock-step cuts the output only if the holder left the graph, real-time cuts it'))
    diagnostics_every: int = dataclasses.field(default=1250, metadata=spec(
        'samples', ge=1, le=10 ** 9))
    clock_every: int = dataclasses.field(default=10, metadata=spec(
        'samples', ge=1, le=10 ** 9, doc='publish /clock every N samples'))
    default_source: str = dataclasses.field(default='position_controller', metadata=spec(
        doc='owner of the command authority when nobody has claimed it'))
    authority_lease: float = dataclasses.field(default=5.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='default lease of a command-authority claim (wall time)'))
    frame_id: str = 'motor'

    def __post_init__(self) -> None:
        check_fields(self)


class InverterSimNode(Node):
    """Simulated inverter + plant; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('inverter_sim', **kwargs)
        _cls, self.cfg = declare_drive_config(self)
        self.settings = declare_config(self, InverterSimSettings, InverterSimSettings(),
                                       prefix='node.')
        self.plant, *_ = build_blocks(self.cfg)
        self.n_samples = self.cfg.n_samples     # of the scenario, after the start-up
        self.start_up_samples = 0       # commanded as start-up (DC alignment, homing)
        self.finished = False
        self.running = False
        self.missed_deadlines = 0
        self._missed_in_row = 0
        self.stale_commands = 0
        self._waiting_since = None
        self._last_msgs = None        # messages of the sample waiting for its command
        self._resent_at = 0.0
        self.resends = 0
        self._pending = None          # real-time mode: latest command for the current k
        self._start_up = False        # the latest command was a start-up one
        self.loop_closed = False      # real-time mode free-runs once command 0 came back
        self._start_requested = False
        self._standstill_ok = False
        self.diag = Diagnostics(self, self.settings.diagnostics_every)
        # lock-step waits for a slow reader (no sample lost); real time must not stall
        self.patience = math.inf if self.settings.mode == 'lockstep' else 5.0
        self.owner = self.settings.default_source
        self._lease_until = math.inf
        self.foreign_commands = 0
        self._reported_foreign = set()      # (node, source) pairs already reported
        self._senders = {}                  # voltage_command publisher gid -> node name
        self.pub_authority = self.create_publisher(String, 'command_authority', AUTHORITY_QOS)
        self.pub_authority.publish(String(data=self.owner))
        self.create_service(CommandAuthority, '~/command_authority', self.on_authority)
        self.pub_meas = self.create_publisher(Measurement, 'measurement', LOCKSTEP)
        self.pub_truth = self.create_publisher(PlantTruth, 'plant_truth', LOCKSTEP)
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', STATUS)
        # with the message info: a command is checked against the node that sent it
        self.create_subscription(VoltageCommand, 'voltage_command', self.on_command, LOCKSTEP)
        self.create_service(Trigger, '~/start', self.on_start)
        if self.settings.require_standstill:
            self.create_subscription(StandstillResult, 'standstill_result',
                                     self.on_standstill, RESULT_QOS)
        if self.settings.mam_front_end:
            # the same seed as core.scenario.start_up: graph and in-process agree
            seed = self.cfg.startup.mam_seed or self.cfg.run.seed
            self.mam = MamFrontEnd(self.cfg.mam, self.cfg.motor.pole_period,
                                   np.random.default_rng([seed, 7]))
            self.create_service(MamMeasure, '~/mam_measure', self.on_mam_measure)
        if self.cfg.motor.kind == 'hybrid_stepper':
            # the HSM's current pulses (Persson §5.3), the same stream as in-process
            seed = self.cfg.startup.mam_seed or self.cfg.run.seed
            self.pulses = PulseFrontEnd(self.cfg.pulses, self.plant.model.params,
                                        np.random.default_rng([seed, 7]))
            self.create_service(PulseMeasure, '~/pulse_measure', self.on_pulse_measure)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self.watchdog, clock=steady)
        if self.settings.mode == 'realtime':
            self.create_timer(1.0 / self.settings.realtime_rate, self.realtime_tick,
                              clock=steady)
        self.diag.set(OK, f'ready: {self.n_samples} samples of {self.cfg.run.name}')

    # --- command authority ------------------------------------------------------------
    def on_authority(self, req, resp):
        default = self.settings.default_source
        resp.success, resp.message = False, ''
        if not req.source:
            resp.message = 'source is empty'
        elif req.claim and self.owner not in (default, req.source):
            resp.message = f'command authority held by {self.owner}'
        elif not req.claim and req.source != self.owner:
            resp.message = f'{req.source} does not hold the command authority ({self.owner} does)'
        elif req.claim:
            lease = req.lease if req.lease > 0 else self.settings.authority_lease
            renewal = req.source == self.owner
            self._lease_until = math.inf if req.source == default else time.monotonic() + lease
            if not renewal:
                self.set_owner(req.source, f'claimed by {req.source} for {lease:.1f} s')
            resp.success = True
        else:
            self.set_owner(default, f'released by {req.source}')
            resp.success = True
        resp.owner = self.owner
        return resp

    def set_owner(self, owner: str, why: str, safe: bool = False) -> None:
        """
        Hand the command authority over (published, and in the diagnostics).

        A claim and an expired lease cut the output (the claimant starts from a safe
        state; a dead holder's last command must not stay on); a release lets the
        holder's last command play out over its sample, as the DSP's delay has it.
        """
        if safe or (owner != self.owner and owner != self.settings.default_source):
            self.plant.apply((0.0, 0.0), False)
        self.owner = owner
        if owner == self.settings.default_source:
            self._lease_until = math.inf
        self.pub_authority.publish(String(data=owner))
        waiting = self._last_msgs is not None and self.running
        if waiting and self._last_msgs[0].command_authority != owner:
            # the sample waiting for its command now belongs to the new owner: re-send it
            self._last_msgs[0].command_authority = owner
            publish_loop(self.pub_meas, self._last_msgs[0], self.diag, self.patience)
        level = WARN if 'expired' in why else self.diag.level
        self.diag.set(level, f'command authority: {why}', command_authority=owner)

    # --- start-up ---------------------------------------------------------------------
    def on_mam_measure(self, req, resp):
        """One high-frequency measurement of the simulated MAM front end (Persson §5.4.1)."""
        resp.success, resp.amplitude = False, float('nan')
        if req.source != self.owner:
            resp.message = (f'{req.source or "(no source)"} does not hold the command '
                            f'authority ({self.owner} does): claim it first')
        elif req.phase not in ('a', 'b', 'c') or req.sign not in (1, -1):
            resp.message = f'phase {req.phase!r} / sign {req.sign} invalid (a|b|c, +-1)'
        elif not (math.isfinite(req.frequency) and req.frequency > 0
                  and math.isfinite(req.i_hat) and 0 < req.i_hat <= 1.0):
            resp.message = f'frequency {req.frequency} Hz / i_hat {req.i_hat} A out of range'
        else:
            try:
                u = self.plant.mam_measure(self.mam, req.phase, req.frequency, req.i_hat,
                                           req.sign)
            except ConfigError as exc:            # moving
                resp.message = str(exc)
                return resp
            fault, rail = self.settings.mam_fault, self.settings.mam_rail
            if fault == 'non_finite':
                u = float('nan')
            elif fault == 'saturated':
                u = 10.0 * rail
            resp.amplitude = min(max(u, -rail), rail)     # the amplifier clips at its rail
            resp.success, resp.message = True, ''
            if abs(resp.amplitude) >= rail:
                resp.success, resp.message = False, f'reading saturated at {rail} V'
        return resp

    def on_pulse_measure(self, req, resp):
        """One current pulse on the simulated HSM (core.standstill.pulse_physics)."""
        resp.success, resp.peak_current = False, float('nan')
        if req.source != self.owner:
            resp.message = (f'{req.source or "(no source)"} does not hold the command '
                            f'authority ({self.owner} does): claim it first')
        elif req.phase not in ('a', 'b') or req.sign not in (1, -1):
            resp.message = f'phase {req.phase!r} / sign {req.sign} invalid (a|b, +-1)'
        elif not (math.isfinite(req.voltage) and 0 < req.voltage <= self.cfg.inverter.u_dc
                  and math.isfinite(req.duration) and 0 < req.duration <= 0.01):
            resp.message = (f'voltage {req.voltage} V / duration {req.duration} s out of '
                            f'range (0 .. {self.cfg.inverter.u_dc} V, 0 .. 0.01 s)')
        else:
            try:
                resp.peak_current = self.plant.pulse_measure(self.pulses, req.phase, req.sign,
                                                             req.voltage, req.duration)
                resp.success, resp.message = True, ''
            except ConfigError as exc:            # turning
                resp.message = str(exc)
        return resp

    def on_start(self, _request, response):
        response.success = self.start()
        response.message = ('started' if self.running else 'starting once readers match'
                            if response.success else 'already started')
        return response

    def on_standstill(self, msg: StandstillResult) -> None:
        if self.running or self.finished:
            return                # a re-detection's result: the estimator handles it
        self._standstill_ok = msg.status == StandstillResult.STATUS_SUCCEEDED
        if not self._standstill_ok:
            self.diag.set(ERROR, f'standstill detection failed: {msg.reason}: not starting')

    def readers_matched(self) -> bool:
        """True once this node's loop publishers are matched to their readers (writer side)."""
        s = self.settings
        if s.require_standstill and not self._standstill_ok:
            return False
        return (self.pub_meas.get_subscription_count() >= s.min_subscribers + s.recorder
                and self.pub_truth.get_subscription_count() >= s.recorder
                and self.count_publishers('voltage_command') >= 1)

    def start(self) -> bool:
        if self.running or self.finished:
            return False
        if not self.readers_matched():
            self._start_requested = True          # the watchdog starts once they are
            return True
        self.running = True
        self.diag.set(OK, f'running ({self.settings.mode})')
        self.publish_sample()
        return True

    def watchdog(self) -> None:
        s = self.settings
        if time.monotonic() > self._lease_until:
            self.set_owner(s.default_source, f'lease of {self.owner} expired: output off, '
                           f'back to {s.default_source}', safe=True)
        if not self.running and not self.finished:
            if (s.autostart or self._start_requested) and self.readers_matched():
                self.start()
            return
        waiting = s.mode == 'lockstep' or not self.loop_closed
        if not (self.running and waiting and self._waiting_since is not None):
            return
        now = time.monotonic()
        if now - self._resent_at > RESEND_PERIOD and now - self._waiting_since > RESEND_PERIOD:
            self._resent_at = now
            self.resends += 1
            publish_loop(self.pub_meas, self._last_msgs[0], self.diag, self.patience)
            publish_loop(self.pub_truth, self._last_msgs[1], self.diag, self.patience)
        waited = now - self._waiting_since
        if waited <= s.command_timeout or not self.plant.enabled:
            return
        gone = not self.holder_publishes()
        if s.mode == 'realtime' or gone:
            self.plant.apply((0.0, 0.0), False)
            why = (f'{self.owner} publishes no voltage_command any more' if gone else
                   f'no voltage_command for sample {self.plant.k} within {s.command_timeout} s')
            self.diag.set(ERROR, f'{why}: output disabled')
        else:
            # lock-step: simulated time stands still while the holder is slow (a loaded
            # machine, a paused process); a wall-clock cut would change the trajectory
            self.diag.set(WARN, f'waiting {waited:.0f} s for voltage_command k={self.plant.k} '
                          f'from {self.owner}')

    def holder_publishes(self) -> bool:
        """True while the node holding the command authority publishes voltage_command."""
        ns = self.get_namespace()
        return any(i.node_name == self.owner and i.node_namespace == ns
                   for i in self.get_publishers_info_by_topic('voltage_command'))

    def sender(self, info) -> str:
        """The name of the node that published a command (from its DDS publisher gid)."""
        gid = bytes(info['publisher_gid']['data'])
        if gid not in self._senders:         # a new publisher: look the graph up again
            ns = self.get_namespace()
            self._senders = {bytes(i.endpoint_gid): i.node_name
                             for i in self.get_publishers_info_by_topic('voltage_command')
                             if i.node_namespace == ns}
        return self._senders.get(gid, '')

    # --- the loop ---------------------------------------------------------------------
    def publish_sample(self) -> None:
        meas = self.plant.measure()
        frame = self.settings.frame_id
        self._waiting_since = time.monotonic()
        reuse = self._last_msgs or (None, None)
        msgs = (conv.measurement_to_msg(meas, frame, reuse[0]),
                conv.truth_to_msg(self.plant.truth(), meas.t, frame, reuse[1]))
        msgs[0].command_authority = self.owner
        self._last_msgs = msgs                  # cached first: a re-send replays it
        publish_loop(self.pub_meas, msgs[0], self.diag, self.patience)   # the loop's first
        publish_loop(self.pub_truth, msgs[1], self.diag, self.patience)
        if meas.k % self.settings.clock_every == 0:
            clock = ClockMsg()
            clock.clock = conv.stamp(meas.t)
            self.pub_clock.publish(clock)

    def on_command(self, msg: VoltageCommand, info) -> None:
        if not self.running:
            return
        sender = self.sender(info)
        if sender != self.owner or msg.source != self.owner:
            self.refuse(msg, sender)
            return
        k, u_ab, enabled, fault = conv.command_from_msg(msg)
        if k != self.plant.k:
            self.stale_commands += 1
            self.diag.set(WARN, f'stale voltage_command k={k} at sample {self.plant.k}',
                          stale_commands=self.stale_commands)
            return
        if fault and self.diag.level != ERROR:
            self.diag.set(WARN, f'output disabled by {msg.source}: {fault}')
        self._start_up = bool(msg.start_up)
        if self.settings.mode == 'realtime':
            self._pending = (u_ab, enabled)      # applied and counted at the next tick
            self.loop_closed = True
            return
        self.start_up_samples += self._start_up
        self.plant.apply(u_ab, enabled)
        self.step()

    def refuse(self, msg: VoltageCommand, sender: str) -> None:
        """
        A command from a node that does not hold the command authority: ignored, never
        steps the plant, reported once per sender. A node not yet in this node's graph
        cache is ignored too; its re-sent answer is checked again.
        """
        if not sender:
            return
        self.foreign_commands += 1
        key = (sender, msg.source)
        if key not in self._reported_foreign:
            self._reported_foreign.add(key)
            self.diag.set(WARN, f'voltage_command from node {sender} (source '
                          f'{msg.source!r}) ignored: {self.owner} holds the command authority',
                          foreign_commands=self.foreign_commands)

    def realtime_tick(self) -> None:
        if not (self.running and self.loop_closed):
            return
        if self._pending is None:
            self.missed_deadlines += 1       # the last command stays held ...
            self._missed_in_row += 1
            if self._missed_in_row == self.settings.miss_limit:   # ... but not for long
                self.plant.apply((0.0, 0.0), False)
                self.diag.set(ERROR, f'{self._missed_in_row} deadlines missed in a row at '
                              f'sample {self.plant.k}: output disabled')
        else:
            self._missed_in_row = 0
            self.plant.apply(*self._pending)
        self.start_up_samples += self._start_up      # a held start-up command stays one
        self._pending = None
        self.step()

    def step(self) -> None:
        self.plant.advance()
        self.diag.tick(lambda: {'k': self.plant.k, 'missed_deadlines': self.missed_deadlines,
                                'resends': self.resends, 'command_authority': self.owner,
                                'foreign_commands': self.foreign_commands,
                                'voltage_limited': self.plant.voltage_limited})
        if self.plant.k >= self.n_samples + self.start_up_samples:
            self.running = False
            self.finished = True
            self.diag.set(OK, f'finished: {self.n_samples} samples', k=self.plant.k,
                          start_up_samples=self.start_up_samples,
                          missed_deadlines=self.missed_deadlines, resends=self.resends)
            return
        self.publish_sample()


def main(args=None) -> None:
    # the single-threaded executor: rclpy 9.1's events executor cannot hand a subscription
    # its message info, which the command check needs (the publisher's gid)
    run(InverterSimNode, args, SingleThreadedExecutor)


if __name__ == '__main__':
    main()
