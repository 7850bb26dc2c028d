"""
Reference profiles (positions, or speeds): step, multiple steps (Persson L-E2), trapezoid
moves, the sewing machine (H5), and the motions of Zhou 2018 §5.2 that also give their speed
and acceleration for the feed-forward: speed steps, the sinusoid, rest-to-rest cubics and a
CSV of waypoints. ``motion(t)`` of a profile is (position, speed, acceleration).
"""

import dataclasses
import math
import pathlib

import numpy as np

from motor_drive.core.config import check_fields, config_dir, spec
from motor_drive.core.errors import ConfigError

__all__ = ['ReferenceConfig', 'make_profile', 'trapezoid_move', 'SewingMachine', 'MOTIONS']

MOTIONS = ('speed_steps', 'sinusoid', 'cubic', 'waypoints')   # with speed and acceleration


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

    The motions of Zhou §5.2 (position references from 0; the speed and acceleration come
    with them, analytic, for the feed-forward of designs (iii)/(iv)):
    kind 'speed_steps': the speed steps through ``positions`` (rad/s), ``period`` at each
    (Zhou: 50 -> 250 rpm; level times not given, digest §6.3).
    kind 'sinusoid': amplitude sin(omega t) (Zhou: omega = 10 rad/s; amplitude not given).
    kind 'cubic': rest-to-rest cubics 3 s^2 - 2 s^3 between the ``positions``, ``period``
    each, from the first (a start away from the rotor at 0 is the "big step" of Zhou's
    cubic test, digest §6.3: ABB's profile itself is not published).
    kind 'waypoints': a clamped cubic spline through the (t, position) rows of ``file``.
    """

    kind: str = dataclasses.field(default='step', metadata=spec(
        choices=('step', 'multi_step', 'trapezoid', 'sewing') + MOTIONS))
    positions: tuple[float, ...] = dataclasses.field(default=(0.03, 0.13), metadata=spec(
        'm or rad; m/s or rad/s with controller.design pi_speed', ge=-1e5, le=1e5,
        doc='the reference values (positions, or speeds for a speed loop)'))
    t_start: float = dataclasses.field(default=0.0, metadata=spec('s', ge=0.0, le=1e4))
    period: float = dataclasses.field(default=0.1, metadata=spec('s', gt=0.0, le=1e4))
    v_max: float = dataclasses.field(default=1.0, metadata=spec('m/s or rad/s', gt=0.0, le=1e4))
    a_max: float = dataclasses.field(default=20.0, metadata=spec('m/s^2', gt=0.0, le=1e5))
    amplitude: float = dataclasses.field(default=1.0, metadata=spec(
        'm or rad', ge=0.0, le=1e4, source='not given by Zhou: digest §6.3 default',
        doc='of the sinusoid'))
    omega: float = dataclasses.field(default=10.0, metadata=spec(
        'rad/s', gt=0.0, le=1e5, source='Zhou §5.2', doc='of the sinusoid'))
    file: str = dataclasses.field(default='', metadata=spec(
        doc='waypoints CSV (columns t in s, position), relative to config/profiles/'))

    def __post_init__(self) -> None:
        check_fields(self)
        if len(self.positions) < 2:
            raise ConfigError(f'positions has {len(self.positions)} elements: need >= 2')
        if self.kind == 'waypoints' and not self.file:
            raise ConfigError('reference.kind = waypoints needs reference.file (a CSV)')

    @property
    def initial_window(self) -> float:
        """The initial dynamic of a Zhou motion (s): the first level, quarter period, segment."""
        if self.kind in ('speed_steps', 'cubic'):
            return self.period
        if self.kind == 'sinusoid':
            return 0.5 * math.pi / self.omega      # to the first reversal
        return 0.0

    def check_travel(self, x_min: float, x_max: float) -> None:
        """Raise ConfigError if a reference position is outside the axis travel."""
        for i, x in enumerate(self.positions):
            if not x_min <= x <= x_max:
                raise ConfigError(f'reference.positions[{i}] = {x} m is outside the travel '
                                  f'{x_min} .. {x_max} m')


def trapezoid_move(distance: float, v_max: float, a_max: float):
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


class Motion:
    """A position reference with its derivatives: ``motion(t)`` = (x, v, a); ``r(t, x)`` = x."""

    def __call__(self, t: float, _x: float = 0.0) -> float:
        return self.motion(t)[0]

    def motion(self, t: float) -> tuple:
        raise NotImplementedError


class SpeedSteps(Motion):
    """Zhou §5.2 (a, b): the speed steps from rest through ``levels``, ``hold`` s each."""

    def __init__(self, levels: tuple, hold: float) -> None:
        self.levels, self.hold = levels, hold

    def motion(self, t):
        t = max(t, 0.0)
        n = min(int(t / self.hold), len(self.levels) - 1)
        x = self.hold * sum(self.levels[:n]) + self.levels[n] * (t - n * self.hold)
        return x, self.levels[n], 0.0


class Sinusoid(Motion):
    """Zhou §5.2 (c): x = A sin(omega t), reversing every pi / omega."""

    def __init__(self, amplitude: float, omega: float) -> None:
        self.A, self.w = amplitude, omega

    def motion(self, t):
        s, c = math.sin(self.w * t), math.cos(self.w * t)
        return self.A * s, self.A * self.w * c, -self.A * self.w ** 2 * s


class Cubics(Motion):
    """Rest-to-rest cubics x = x_i + d (3 s^2 - 2 s^3), s = (t - t_i) / T, waypoint to waypoint."""

    def __init__(self, positions: tuple, period: float) -> None:
        self.xs, self.T = positions, period

    def motion(self, t):
        i = int(max(t, 0.0) / self.T)
        if i >= len(self.xs) - 1:
            return self.xs[-1], 0.0, 0.0
        s = t / self.T - i
        d = self.xs[i + 1] - self.xs[i]
        return (self.xs[i] + d * s * s * (3.0 - 2.0 * s), d * 6.0 * s * (1.0 - s) / self.T,
                d * (6.0 - 12.0 * s) / self.T ** 2)


class Waypoints(Motion):
    """A clamped cubic spline (rest at both ends) through recorded (t, x) rows."""

    def __init__(self, path) -> None:
        from scipy.interpolate import CubicSpline
        rows = np.loadtxt(path, delimiter=',', comments='#', ndmin=2)
        if rows.shape[1] != 2 or len(rows) < 2 or not np.all(np.diff(rows[:, 0]) > 0):
            raise ConfigError(f'{path}: expected rows "t, position" with t increasing')
        self.t_end = rows[-1, 0]
        self.spline = CubicSpline(rows[:, 0], rows[:, 1], bc_type='clamped')

    def motion(self, t):
        t = min(max(t, 0.0), self.t_end)
        return tuple(float(self.spline(t, n)) for n in range(3))


def make_profile(cfg: ReferenceConfig):
    """Return r(t, x=...) for the configured profile (x: the position estimate)."""
    xs = cfg.positions
    if cfg.kind == 'speed_steps':
        return SpeedSteps(xs, cfg.period)
    if cfg.kind == 'sinusoid':
        return Sinusoid(cfg.amplitude, cfg.omega)
    if cfg.kind == 'cubic':
        return Cubics(xs, cfg.period)
    if cfg.kind == 'waypoints':
        return Waypoints(pathlib.Path(cfg.file) if pathlib.Path(cfg.file).is_absolute()
                         else config_dir() / 'profiles' / cfg.file)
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
        total, pos = trapezoid_move(b - a, cfg.v_max, cfg.a_max)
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
