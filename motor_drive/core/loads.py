"""
External load on the axis (force, or torque on a rotary motor): constant, position spring
(L-E3), a force table F(x) of any shape, viscous, Coulomb, and a load step in time (the
DC-motor load of Persson H3).
"""

import bisect
import dataclasses
import functools
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['LoadConfig']


@dataclasses.dataclass(frozen=True)
class LoadConfig:
    """
    Load force F_L opposing +x, with the sign of Persson (6.21): m dv/dt = F_em - K_f v - F_L.

    F_L = constant + spring_F0 + spring_k (x - spring_x0) + F_table(x) + viscous v
    + friction(v), with F_table interpolated linearly between the points (table_position,
    table_force) and held at the end values beyond them, and the dry friction (Coulomb, and
    static above it near rest: a Stribeck curve)

        friction(v) = (coulomb + (static - coulomb) exp(-(v / stribeck_v)^2)) tanh(v / v_eps)

    times ``negative_factor`` for v < 0 (a rig that rubs more one way, Zhou §5.3).
    The L-E3 spring (Persson §6.7.3, Fig. 6.32) always pulls towards -x with 7-17 N over
    30-80 mm: spring_F0 = 7 N, spring_k = 200 N/m, spring_x0 = 0.03 m (digest's law).
    The tanh lets the integrator see a smooth force: below v_eps the axis creeps instead of
    sticking; keep static / (v_eps J) well inside RK4's stable step (2.8 per substep).
    With ``stiction`` the plant sticks there instead (Karnopp, ASME J. Dyn. Sys. Meas.
    Control 107, 1985): an axis slower than v_eps, or one whose speed changed sign, stops
    and stays while the other forces on it stay within the breakaway friction.
    """

    constant: float = dataclasses.field(default=0.0, metadata=spec('N', ge=-1e4, le=1e4))
    spring_F0: float = dataclasses.field(default=0.0, metadata=spec('N', ge=-1e4, le=1e4))
    spring_k: float = dataclasses.field(default=0.0, metadata=spec('N/m', ge=-1e6, le=1e6))
    spring_x0: float = dataclasses.field(default=0.0, metadata=spec('m', ge=-100.0, le=100.0))
    # a zero-force table by default (a ROS parameter needs a non-empty list to have a type)
    table_position: tuple[float, ...] = dataclasses.field(default=(0.0, 1.0), metadata=spec(
        'm or rad', ge=-1e4, le=1e4, doc='positions of the force table, increasing'))
    table_force: tuple[float, ...] = dataclasses.field(default=(0.0, 0.0), metadata=spec(
        'N or N m', ge=-1e4, le=1e4, doc='load at each table position'))
    viscous: float = dataclasses.field(default=0.0, metadata=spec('N s/m', ge=0.0, le=1e4))
    coulomb: float = dataclasses.field(default=0.0, metadata=spec('N', ge=0.0, le=1e4))
    coulomb_v_eps: float = dataclasses.field(default=1e-3, metadata=spec('m/s', gt=0.0, le=1.0))
    static: float = dataclasses.field(default=0.0, metadata=spec(
        'N or N m', ge=0.0, le=1e4, doc='breakaway friction at rest; 0: as coulomb (none)'))
    stribeck_v: float = dataclasses.field(default=0.05, metadata=spec(
        'm/s or rad/s', gt=0.0, le=100.0, doc='speed over which static falls to coulomb'))
    negative_factor: float = dataclasses.field(default=1.0, metadata=spec(
        '', ge=0.0, le=10.0, doc='dry friction moving towards -x, relative to +x'))
    stiction: bool = dataclasses.field(default=False, metadata=spec(
        doc='the axis sticks below coulomb_v_eps (Karnopp) instead of creeping'))
    # Persson §7.6.3 (H3): at 0.087 s the DC motor's load rises to a 0.45 N m peak in
    # < 0.5 ms, then settles just below 0.3 N m; modelled as a linear rise to step_peak over
    # step_rise, then an exponential approach to step_level with time constant step_decay
    step_time: float = dataclasses.field(default=-1.0, metadata=spec(
        's', ge=-1.0, le=1e4, doc='plant time (from power-on) of the load step; < 0: none '
        '(a scenario file counts from its start: scenario.after_power_on)'))
    step_peak: float = dataclasses.field(default=0.0, metadata=spec('N or N m', ge=-1e4, le=1e4))
    step_level: float = dataclasses.field(default=0.0, metadata=spec('N or N m', ge=-1e4, le=1e4))
    step_rise: float = dataclasses.field(default=0.5e-3, metadata=spec('s', gt=0.0, le=10.0))
    step_decay: float = dataclasses.field(default=1e-3, metadata=spec('s', gt=0.0, le=10.0))

    def __post_init__(self) -> None:
        check_fields(self)
        xs, fs = self.table_position, self.table_force
        if len(xs) < 2 or len(xs) != len(fs):
            raise ConfigError(f'load.table_position ({len(xs)} points) and load.table_force '
                              f'({len(fs)}) must have the same length, at least 2')
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ConfigError(f'load.table_position = {list(xs)}: must be strictly increasing')
        if self.static and self.static < self.coulomb:
            raise ConfigError(f'load.static = {self.static} is below load.coulomb = '
                              f'{self.coulomb}: breakaway friction is at least the sliding one')

    @property
    def timed(self) -> bool:
        """True if the load has a part in time (the step)."""
        return self.step_time >= 0.0

    def transient(self, t: float) -> float:
        """The load step's part at plant time t (s, from power-on: the plant's sample 0)."""
        dt = t - self.step_time
        if self.step_time < 0.0 or dt < 0.0:
            return 0.0
        if dt < self.step_rise:
            return self.step_peak * dt / self.step_rise
        decay = math.exp(-(dt - self.step_rise) / self.step_decay)
        return self.step_level + (self.step_peak - self.step_level) * decay

    def force(self, x_p: float, v_p: float) -> float:
        """Return F_L (N) at position x_p (m) and speed v_p (m/s)."""
        f = self.constant + self.viscous * v_p
        if self.spring_F0 or self.spring_k:
            f += self.spring_F0 + self.spring_k * (x_p - self.spring_x0)
        if self._has_table:
            f += self.table(x_p)
        if self.coulomb or self.static:
            f += self.dry_friction(v_p)
        return f

    @functools.cached_property
    def _has_table(self) -> bool:
        return any(self.table_force)

    def table(self, x_p: float) -> float:
        """The force table's part at x_p: linear between points, the end values beyond."""
        xs, fs = self.table_position, self.table_force
        j = bisect.bisect_right(xs, x_p)
        if j == 0:
            return fs[0]
        if j == len(xs):
            return fs[-1]
        w = (x_p - xs[j - 1]) / (xs[j] - xs[j - 1])
        return fs[j - 1] + w * (fs[j] - fs[j - 1])

    def breakaway(self, push: float) -> float:
        """The dry friction that holds an axis at rest against ``push`` (N or N m)."""
        level = self.static or self.coulomb
        return level * self.negative_factor if push < 0.0 else level

    def dry_friction(self, v_p: float) -> float:
        """The Coulomb + static part at speed v_p (N or N m, opposing the motion)."""
        level = self.coulomb
        if self.static:
            level += (self.static - self.coulomb) * math.exp(-(v_p / self.stribeck_v) ** 2)
        if v_p < 0.0:
            level *= self.negative_factor
        return level * math.tanh(v_p / self.coulomb_v_eps)
