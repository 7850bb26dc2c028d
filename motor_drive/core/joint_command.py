"""
From a robot stack's joint commands to one target per bus cycle (cyclic synchronous
position or velocity): held between commands, rate-limited so that no command makes the
axis jump, and watched: a commander silent for longer than its deadline, or a halt, brings
the axis to a controlled stop (a constant-deceleration ramp from the speed it had), reported
and latched until the axis is enabled again. Plain class, no ROS, no bus.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec

__all__ = ['FollowerConfig', 'JointCommandFollower', 'stop_ramp']


@dataclasses.dataclass(frozen=True)
class FollowerConfig:
    deadline: float = dataclasses.field(default=0.1, metadata=spec(
        's', gt=0.0, le=60.0, doc='joint_commands older than this stop the axis'))
    max_velocity: float = dataclasses.field(default=20.0, metadata=spec(
        'unit/s', gt=0.0, doc='fastest the target may move (rad/s or m/s)'))
    deceleration: float = dataclasses.field(default=200.0, metadata=spec(
        'unit/s^2', gt=0.0, doc='deceleration of a controlled stop'))

    def __post_init__(self) -> None:
        check_fields(self)


def stop_ramp(p0: float, v0: float, deceleration: float, tau: float) -> tuple:
    """Position and speed ``tau`` s into a stop from (p0, v0) at constant deceleration."""
    t_stop = abs(v0) / deceleration
    tau = min(max(tau, 0.0), t_stop)
    a = -math.copysign(deceleration, v0)
    return p0 + v0 * tau + 0.5 * a * tau * tau, v0 + a * tau


class JointCommandFollower:
    """
    ``arm(t, position)`` on enable (the target starts where the axis is);
    ``command(t, position=..., velocity=...)`` for each joint command; ``target(t)`` once per
    cycle returns (position, velocity).

    Between commands the target moves on with the commander's speed (its velocity field,
    else the difference of its last two positions): a 100 Hz command stream becomes a
    smooth 1 kHz CSP target. A command's ``age`` (how long before ``t`` it was computed, from
    its stamp) places it in time: a late or bunched command is then extrapolated from when
    it was meant, not from when it came, and the target's lag does not grow with the
    transport's. ``max_age``: the oldest a followed command got before the next replaced
    it, since ``arm`` (the transport's worst lateness plus the command period).

    Silent beyond the deadline: a controlled stop from that speed, reported in
    ``stop_reason`` until the next command (which is followed rate-limited, as every command
    is). ``halt`` stops the same way and refuses commands until ``arm``.
    """

    def __init__(self, cfg: FollowerConfig) -> None:
        self.cfg = cfg
        self.stop_reason = 'not enabled'
        self.halted = True
        self._pos = self._vel = 0.0           # the target of the last cycle
        self._cmd = None                      # (t, position or None, velocity)
        self._t_last = None
        self._stop = None                     # (t0, p0, v0) of a stop in progress
        self.max_age = 0.0                    # s, see above

    def arm(self, t: float, position: float) -> None:
        self._pos, self._vel, self._cmd, self._t_last, self._stop = position, 0.0, None, t, None
        self.stop_reason, self.halted, self.max_age = '', False, 0.0

    def command(self, t: float, position=None, velocity=None, age: float = 0.0) -> bool:
        """
        Take a command that arrived at ``t`` and was computed ``age`` s before (True), or
        refuse it while halted or disarmed, or older than the deadline (False).
        """
        if self.halted or age > self.cfg.deadline:
            return False
        prev = self._cmd
        if prev is not None and self._stop is None:     # how old the one it replaces got
            self.max_age = max(self.max_age, t - prev[0])
        t -= max(age, 0.0)                    # a stamp from the future counts as now
        if velocity is None:                  # the commander's speed from its positions
            velocity = ((position - prev[1]) / (t - prev[0])
                        if prev is not None and prev[1] is not None and t > prev[0] else 0.0)
        self._cmd, self._stop, self.stop_reason = (t, position, velocity), None, ''
        return True

    def halt(self, t: float, why: str) -> None:
        """A controlled stop from the present target and speed; commands refused until arm()."""
        self._begin_stop(t, why)
        self.halted = True

    def _begin_stop(self, t: float, why: str) -> None:
        if self._stop is None:
            self._stop = (t, self._pos, self._vel)
            self.stop_reason = why

    def target(self, t: float) -> tuple:
        dt = t - self._t_last if self._t_last is not None else 0.0
        if dt <= 0.0:                         # the same cycle again: the same target
            return self._pos, self._vel
        self._t_last = t
        cmd = self._cmd
        if self._stop is None and cmd is not None and t - cmd[0] > self.cfg.deadline:
            self._begin_stop(t, f'no joint_commands for {t - cmd[0]:.3f} s '
                             f'(deadline {self.cfg.deadline} s): controlled stop')
        if self._stop is not None:
            t0, p0, v0 = self._stop
            self._pos, self._vel = stop_ramp(p0, v0, self.cfg.deceleration, t - t0)
        elif cmd is not None:
            self._pos, self._vel = self._follow(t, dt, *cmd)
        return self._pos, self._vel

    def _follow(self, t: float, dt: float, t_cmd: float, position, velocity) -> tuple:
        vmax = self.cfg.max_velocity
        if position is None:                  # velocity mode: integrate the clamped speed
            v = max(-vmax, min(vmax, velocity))
            return self._pos + v * dt, v
        wanted = position + velocity * (t - t_cmd)
        step = max(-vmax * dt, min(vmax * dt, wanted - self._pos))
        return self._pos + step, step / dt
