"""
One robot joint on a CiA 402 drive, without ROS: the request semantics of ros2_canopen's
Trigger services (init, enable, disable, halt, recover, the mode switches), the joint
commands through the follower (deadline, rate limit, controlled stop) or, in profile
position, as set-points with the new set-point handshake, and one bus cycle
per ``step()`` returning what the node publishes. The node (nodes/can_bridge.py) runs
``step`` on its bus thread and wires the rest to topics and services; every method here
takes the one lock, so both threads may call.
"""

import dataclasses
import math
import threading

from motor_drive.canbus.dictionary import COUNTS
from motor_drive.canbus.host import CSP, DriveHost, HostConfig
from motor_drive.core.cia402 import State
from motor_drive.core.config import check_fields, spec
from motor_drive.core.joint_command import FollowerConfig, JointCommandFollower
from motor_drive.core.profile_position import NEW_SET_POINT, SET_POINT_ACK

__all__ = ['AxisBridge', 'BridgeConfig', 'Snapshot', 'EMCY_NAMES']

# CiA 301 / CiA 402 emergency error codes a drive sends (the first digits name the class)
EMCY_NAMES = {0x1000: 'generic error', 0x2310: 'continuous over-current',
              0x7300: 'position sensor', 0x8130: 'heartbeat (life guard) error',
              0x8611: 'following error / estimator lost', 0x8A00: 'positioning controller'}


# the bridge's modes -> 0x6060 (the joint_commands field: position, or velocity)
MODES = {'cyclic_position': CSP, 'velocity': CSP, 'profile_position': 1}


@dataclasses.dataclass(frozen=True)
class BridgeConfig:
    joint: str = dataclasses.field(default='joint1', metadata=spec(
        doc='joint name in joint_states / joint_commands (the URDF joint)'))
    unit: str = dataclasses.field(default='rad', metadata=spec(
        choices=tuple(COUNTS), doc='of the joint position: rad (rotary) or m (linear)'))
    mode: str = dataclasses.field(default='cyclic_position', metadata=spec(
        choices=tuple(MODES), doc='cyclic_position and velocity: a target per SYNC (CSP; '
        'velocity commands integrated by the host); profile_position: each commanded '
        'position a set-point the drive plans to'))
    answer_timeout: float = dataclasses.field(default=10.0, metadata=spec(
        's', gt=0.0, le=600.0, doc='wall time for the drive to answer a SYNC (TPDO1)'))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass
class Snapshot:
    """One cycle as the robot stack sees it (SI units: rad or m, N m or N)."""
    t: float
    position: float
    velocity: float
    effort: float
    load: float
    target: float
    state: str
    statusword: int
    error_code: int
    following: bool
    reason: str
    events: list                    # (level 'info'|'warn'|'error', text) new this cycle
    command_age_max: float = 0.0    # s: the oldest joint command followed since enabled


def emcy_text(code: int) -> str:
    name = EMCY_NAMES.get(code) or EMCY_NAMES.get(code & 0xFF00, 'unknown')
    return f'{code:04X}h {name}'


class AxisBridge:
    """The joint ``cfg.joint`` on the drive behind ``host`` (a DriveHost)."""

    def __init__(self, network, cfg: BridgeConfig, host: HostConfig,
                 follower: FollowerConfig) -> None:
        self.cfg = cfg
        self.mode = cfg.mode
        self.host = DriveHost(network, host)
        self.counts = host.counts_per_unit or COUNTS[cfg.unit]
        self.follower = JointCommandFollower(follower)
        self.lock = threading.RLock()
        self.reason = 'configured: disabled'
        self.error_code = 0
        self._emcy_seen = self._malformed_seen = 0
        self._was = None
        self._stopped = ''
        self._lost = ''
        self._events = []
        # profile position: the commanded set-point, the one handed over, and the handshake
        # idle -> raise (bit 4 up with the target) -> wait_ack -> lower (bit 4 down) -> idle
        self._set_point = self._sent = None
        self._handshake = 'idle'

    def configure(self) -> None:
        with self.lock:
            self.host.configure()
            self._write_mode(self.mode)

    def _write_mode(self, mode: str) -> None:
        """0x6060 by SDO; for profile position also its velocity and acceleration."""
        sdo, f = self.host.node.sdo, self.follower.cfg
        if mode == 'profile_position':
            sdo[0x6081].raw = round(f.max_velocity * self.counts)
            sdo[0x6083].raw = round(f.deceleration * self.counts)
        sdo[0x6060].raw = MODES[mode]

    def close(self) -> None:
        with self.lock:
            self.host.close()

    @property
    def t(self) -> float:
        """Bus time (s): cycles sent times the period (the simulated drive's time too)."""
        return self.host.sent_cycles * self.host.cfg.period

    def _actual(self) -> float:
        return self.host.feedback.position / self.counts

    # --- the Trigger services -------------------------------------------------------------
    def enable(self) -> tuple:
        with self.lock:
            if self.host.state is State.FAULT:
                return False, (f'drive {self.host.cfg.node_id} is in FAULT '
                               f'({emcy_text(self.error_code)}): call ~/recover first')
            if self._lost:
                return False, self._lost
            if self.host.state is State.OPERATION_ENABLED:    # after a halt: go on
                self.follower.arm(self.t, self._actual())
                return True, 'enabled: following again'
            self.host.sm.request(State.OPERATION_ENABLED)
            return True, 'enabling'

    def disable(self) -> tuple:
        with self.lock:
            self.host.sm.request(State.SWITCH_ON_DISABLED)
            self.follower.halt(self.t, 'disabled')
            return True, 'disabling: output off'

    def halt(self) -> tuple:
        with self.lock:
            if self.host.state is not State.OPERATION_ENABLED:
                return False, f'not enabled ({self._state_name()})'
            self.follower.halt(self.t, 'halted: controlled stop, ~/enable to go on')
            if self.mode == 'profile_position':       # the drive plans back to here
                self._new_set_point(self._actual())
            return True, 'halting'

    def recover(self) -> tuple:
        with self.lock:
            self.host.sm.recover()
            self.host.sm.request(State.OPERATION_ENABLED)
            return True, 'fault reset sent, enabling'

    def init(self) -> tuple:
        """ros2_canopen's init: bring the drive up, from a fault too."""
        with self.lock:
            return self.recover() if self.host.state is State.FAULT else self.enable()

    def set_mode(self, mode: str) -> tuple:
        with self.lock:
            if mode not in MODES:
                return False, f'mode {mode!r}: not one of {sorted(MODES)}'
            if self.mode != mode:
                self.follower.halt(self.t, f'{mode} mode: controlled stop, ~/enable to go on')
                self._write_mode(mode)
                self.mode = mode
                self._set_point = self._sent = None
                self._handshake = 'idle'
            return True, f'{mode} mode'

    # --- joint commands -------------------------------------------------------------------
    def command(self, position: float = None, velocity: float = None,
                age: float = 0.0) -> tuple:
        """
        A joint command (None: the field is absent) computed ``age`` s ago (from its stamp);
        (accepted, why not).
        """
        with self.lock:
            field = 'velocity' if self.mode == 'velocity' else 'position'
            if (velocity if field == 'velocity' else position) is None:
                return False, f'{self.mode} mode: the command has no {field}'
            given = [v for v in (position, velocity) if v is not None]
            if not all(math.isfinite(v) for v in given):
                return False, f'not finite ({position}, {velocity}): ignored'
            if self.mode == 'profile_position':
                if self.follower.halted:
                    return False, f'not following: {self.follower.stop_reason}'
                if position != self._set_point:
                    self._new_set_point(position)
                return True, ''
            if field == 'velocity':
                position = None
            if age > self.follower.cfg.deadline:
                return False, (f'stale: computed {age:.3f} s ago (deadline '
                               f'{self.follower.cfg.deadline} s): ignored')
            if not self.follower.command(self.t, position, velocity, age):
                return False, f'not following: {self.follower.stop_reason}'
            return True, ''

    def _new_set_point(self, position: float) -> None:
        self._set_point = position
        if self._handshake == 'idle':
            self._handshake = 'raise'

    # --- the cycle ------------------------------------------------------------------------
    def step(self) -> Snapshot:
        with self.lock:
            enabled = self.host.state is State.OPERATION_ENABLED
            bits = 0
            if not enabled:
                target = self._actual()
            elif self.mode == 'profile_position':
                if self._handshake == 'raise':      # the drive latches it at this edge
                    self._sent, self._handshake = self._set_point, 'wait_ack'
                target = self._actual() if self._sent is None else self._sent
                bits = NEW_SET_POINT if self._handshake == 'wait_ack' else 0
            else:
                target = self.follower.target(self.t)[0]
        answered = self.host.cycle(target * self.counts, self.cfg.answer_timeout, bits)
        with self.lock:
            self._after_cycle(answered)
            self._step_handshake()
            return self._snapshot(target)

    def _step_handshake(self) -> None:
        """Profile position: bit 4 up until the drive acknowledges, down until it lets go."""
        ack = self.host.feedback.statusword & SET_POINT_ACK
        if self._handshake == 'wait_ack' and ack:
            self._handshake = 'lower'
        elif self._handshake == 'lower' and not ack:     # one that came meanwhile goes next
            self._handshake = 'raise' if self._set_point != self._sent else 'idle'

    def _after_cycle(self, answered: bool) -> None:
        host = self.host
        lost = host.drive_lost() or ('' if answered else (
            f'drive {host.cfg.node_id}: no answer to SYNC within {self.cfg.answer_timeout} s'))
        if lost != self._lost:
            self._lost = lost
            if lost:
                self.reason = lost + ': output off'
                host.sm.request(State.SWITCH_ON_DISABLED)
                self._events.append(('error', self.reason))
        for code, _t in host.emcy[self._emcy_seen:]:
            self.error_code = code
            self.reason = f'EMCY {emcy_text(code)} from drive {host.cfg.node_id}'
            self._events.append(('error', self.reason))
        self._emcy_seen = len(host.emcy)
        for text in host.malformed[self._malformed_seen:]:
            self._events.append(('warn', f'drive {host.cfg.node_id}: {text}'))
        self._malformed_seen = len(host.malformed)
        state = host.state
        if state is not self._was:
            self._on_state(state)
            self._was = state
        stop = self.follower.stop_reason if state is State.OPERATION_ENABLED else ''
        if stop and stop != self._stopped:
            self._events.append(('warn', stop))
        self._stopped = stop

    def _on_state(self, state) -> None:
        if state is State.OPERATION_ENABLED:
            self.follower.arm(self.t, self._actual())     # the target starts where it is
            self.reason = f'operation enabled: following {self.mode} commands'
            self._events.append(('info', self.reason))
        elif self._was is State.OPERATION_ENABLED:
            self.follower.halt(self.t, f'drive left operation: {self._state_name()}')
            if state is not State.FAULT:
                self.reason = f'drive {self._state_name()}'
        if state is not State.FAULT and self._was is State.FAULT:
            self.error_code = 0

    def _state_name(self) -> str:
        return self.host.state.value if self.host.state else 'UNKNOWN'

    def _snapshot(self, target: float) -> Snapshot:
        fb, host = self.host.feedback, self.host
        following = host.state is State.OPERATION_ENABLED and not self.follower.stop_reason
        reason = self.follower.stop_reason if (host.state is State.OPERATION_ENABLED
                                               and self.follower.stop_reason) else self.reason
        events, self._events = self._events, []
        return Snapshot(
            t=self.t, position=fb.position / self.counts, velocity=fb.velocity / self.counts,
            effort=fb.torque * host.effort_per_count, load=fb.load, target=target,
            state=self._state_name(), statusword=fb.statusword, error_code=self.error_code,
            following=following, reason=reason, events=events,
            command_age_max=self.follower.max_age)
