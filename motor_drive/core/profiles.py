"""Reference profiles (positions, or speeds): step, multiple steps (Persson L-E2), trapezoid moves."""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['ReferenceConfig', 'make_profile', 'SewingMachine']


@dataclasses.dataclass(frozen=True)
class ReferenceConfig:
    """
    Reference profile.

    kind 'step': positions[0] until t_start, then positions[1].
    kind 'multi_step': from t_start, toggle through ``positions`` every ``period``
    (Persson §6.7.2: 30 <-> 80 mm every 0.1 s).
    kind 'trapezoid': move through ``positions`` one after the other with limited speed and
    acceleration, dwelling ``period`` at each waypoint.
    kind 'sewing' (a speed reference, Persson §7.6.5 H5): +v_max until the position estimate
    reaches positions[1], then -v_max until it is back at positions[0], and so on.
    """

    kind: str = dataclasses.field(default='step', metadata=spec(
        choices=('step', 'multi_step', 'trapezoid', 'sewing')))
    positions: tuple[float, ...] = dataclasses.field(default=(0.03, 0.13), metadata=spec(
        'm or rad; m/s or rad/s with controller.design pi_speed', ge=-1e5, le=1e5,
        doc='the reference values (positions, or speeds for a speed loop)'))
    t_start: float = dataclasses.field(default=0.0, metadata=spec('s', ge=0.0, le=1e4))
    period: float = dataclasses.field(default=0.1, metadata=spec('s', gt=0.0, le=1e4))
    v_max: float = dataclasses.field(default=1.0, metadata=spec('m/s or rad/s', gt=0.0, le=1e4))
    a_max: float = dataclasses.field(default=20.0, metadata=spec('m/s^2', gt=0.0, le=1e5))

    def __post_init__(self) -> None:
        check_fields(self)
        if len(self.positions) < 2:
            raise ConfigError(f'positions has {len(self.positions)} elements: need >= 2')

    def check_travel(self, x_min: float, x_max: float) -> None:
        """Raise ConfigError if a reference position is outside the axis travel."""
        for i, x in enumerate(self.positions):
            if not x_min <= x <= x_max:
                raise ConfigError(f'reference.positions[{i}] = {x} m is outside the travel '
                                  f'{x_min} .. {x_max} m')


def _trapezoid(distance: float, v_max: float, a_max: float):
    """Return (duration, position(t)) of a rest-to-rest move of signed ``distance``."""
    d = abs(distance)
    sign = math.copysign(1.0, distance)
    t_acc = v_max / a_max
    if a_max * t_acc ** 2 >= d:           # triangular profile
        t_acc = math.sqrt(d / a_max)
        v_peak, t_flat = a_max * t_acc, 0.0
    else:
        v_peak, t_flat = v_max, (d - a_max * t_acc ** 2) / v_max
    total = 2 * t_acc + t_flat

    def pos(t):
        if t <= t_acc:
            return sign * 0.5 * a_max * t * t
        if t <= t_acc + t_flat:
            return sign * (0.5 * a_max * t_acc ** 2 + v_peak * (t - t_acc))
        tr = max(total - t, 0.0)
        return sign * (d - 0.5 * a_max * tr * tr)
    return total, pos


class SewingMachine:
    """
    Persson §7.6.5 (H5): the speed reference reverses at two end positions, not on a clock;
    ``r(t, x)`` with the position estimate x (the drive's, never the true one).
    """

    def __init__(self, lo: float, hi: float, speed: float) -> None:
        self.lo, self.hi, self.speed = lo, hi, speed
        self.direction = 1.0

    def __call__(self, _t: float, x: float = 0.0) -> float:
        if self.direction > 0 and x >= self.hi:
            self.direction = -1.0
        elif self.direction < 0 and x <= self.lo:
            self.direction = 1.0
        return self.direction * self.speed


def make_profile(cfg: ReferenceConfig):
    """Return r(t, x=...) for the configured profile (x: the position estimate)."""
    xs = cfg.positions
    if cfg.kind == 'sewing':
        return SewingMachine(xs[0], xs[1], cfg.v_max)
    if cfg.kind == 'step':
        return lambda t, _x=0.0: xs[0] if t < cfg.t_start else xs[1]
    if cfg.kind == 'multi_step':
        def multi(t, _x=0.0):
            if t < cfg.t_start:
                return xs[0]
            return xs[(int((t - cfg.t_start) / cfg.period) + 1) % len(xs)]
        return multi
    moves = []
    t0 = cfg.t_start
    for a, b in zip(xs[:-1], xs[1:]):
        total, pos = _trapezoid(b - a, cfg.v_max, cfg.a_max)
        moves.append((t0, t0 + total, a, pos))
        t0 += total + cfg.period

    def trapezoid(t, _x=0.0):
        for start, end, a, pos in moves:
            if t < start:
                return a
            if t <= end:
                return a + pos(t - start)
        return xs[-1]
    return trapezoid
