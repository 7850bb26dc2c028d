"""
Linear-regression harmonic compensation (LRHC) of a position sensor, Zhou 2018 (4.1).

With the encoder as the truth, the sensor's error e = theta_enc - theta_MRPS is fitted as a
bias plus harmonics 1..k of the sensor's own (mechanical) angle,

    e(theta) = c + sum_n a_n sin(n theta) + b_n cos(n theta),   k = 10: 21 coefficients

by linear least squares (numpy.linalg.lstsq; Zhou used Matlab's fsolve, the same solution
for a linear problem), and the compensated angle is theta_MRPS + e(theta_MRPS). The fit is
valid for one installation only (Zhou §4.1.2): the file names the sensor and the motor.
``Unwrapper`` turns the compensated angle, absolute in one turn, into a continuous position.
"""

import dataclasses
import math
import pathlib

import numpy as np
import yaml

from motor_drive.core.config import load_yaml
from motor_drive.core.errors import ConfigError

__all__ = ['LrhcModel', 'fit', 'wrap_pi', 'Unwrapper', 'RESIDUAL_LIMIT_DEG_EL']

RESIDUAL_LIMIT_DEG_EL = 10.0      # Zhou §4.1.2, Fig. 4.3b


def wrap_pi(a):
    """Wrap an angle (rad, scalar or array) into [-pi, pi)."""
    return np.remainder(np.asarray(a) + math.pi, 2 * math.pi) - math.pi


def _regressors(theta, k: int) -> np.ndarray:
    """Zhou (4.1)'s A: [1, sin theta, cos theta, ..., sin k theta, cos k theta] per row."""
    theta = np.atleast_1d(np.asarray(theta, float))
    cols = [np.ones_like(theta)]
    for n in range(1, k + 1):
        cols += [np.sin(n * theta), np.cos(n * theta)]
    return np.column_stack(cols)


@dataclasses.dataclass(frozen=True)
class LrhcModel:
    """The 2k + 1 coefficients X = [c, a_1, b_1, ..., a_k, b_k] of one installation."""

    sensor: str
    motor: str
    coefficients: tuple

    @property
    def order(self) -> int:
        return (len(self.coefficients) - 1) // 2

    def truncated(self, order: int) -> 'LrhcModel':
        """The fit with harmonics 1..order only (0: the bias, the sensors' alignment)."""
        return dataclasses.replace(self, coefficients=self.coefficients[:2 * order + 1])

    def error(self, theta_sensor):
        """The fitted error e (rad) at the sensor's angle(s)."""
        if not np.ndim(theta_sensor):
            return self._error_scalar(float(theta_sensor))
        return _regressors(theta_sensor, self.order) @ np.asarray(self.coefficients)

    def _error_scalar(self, theta: float) -> float:
        """The same sum for one reading, per sample: e^{i n theta} by repeated rotation."""
        c = self.coefficients
        z1 = complex(math.cos(theta), math.sin(theta))
        z, e = z1, c[0]
        for n in range(1, self.order + 1):
            e += c[2 * n - 1] * z.imag + c[2 * n] * z.real
            z *= z1
        return e

    def compensate(self, theta_sensor):
        """theta_MRPS + e(theta_MRPS), Zhou §4.1 (rad, wrapped into [0, 2 pi))."""
        if not np.ndim(theta_sensor):
            return (theta_sensor + self._error_scalar(float(theta_sensor))) % (2 * math.pi)
        return np.remainder(np.asarray(theta_sensor) + self.error(theta_sensor), 2 * math.pi)

    def save(self, path, residual_pp_deg: float = math.nan,
             residual_max_deg_el: float = math.nan) -> None:
        data = {'lrhc': {'sensor': self.sensor, 'motor': self.motor, 'order': self.order,
                         'coefficients_rad': [float(c) for c in self.coefficients],
                         'validation_residual_pp_deg_mech': float(residual_pp_deg),
                         'validation_residual_max_deg_el': float(residual_max_deg_el)}}
        pathlib.Path(path).write_text(
            '# LRHC fit (Zhou 2018 (4.1)): e = c + sum a_n sin(n theta) + b_n cos(n theta),\n'
            '# theta the sensor\'s mechanical angle; valid for this installation only\n'
            + yaml.safe_dump(data, sort_keys=False))

    @classmethod
    def load(cls, path, sensor: str, motor: str) -> 'LrhcModel':
        """Read a fit; one made for another sensor or motor is refused, naming both."""
        d = load_yaml(path).get('lrhc')
        if not isinstance(d, dict) or 'coefficients_rad' not in d:
            raise ConfigError(f'{path}: expected an "lrhc" mapping with coefficients_rad')
        for key, want in (('sensor', sensor), ('motor', motor)):
            if d.get(key) != want:
                raise ConfigError(f'{path}: an LRHC fit for {key} {d.get(key)!r}, not for '
                                  f'{want!r}: refit on this installation')
        residual = float(d.get('validation_residual_max_deg_el', math.nan))
        if residual > RESIDUAL_LIMIT_DEG_EL:
            raise ConfigError(f'{path}: the fit left {residual:.1f} deg el on its validation '
                              f'half, more than Zhou\'s +-{RESIDUAL_LIMIT_DEG_EL:g} deg el '
                              f'(Fig. 4.3b): not usable for the Park transform; recalibrate')
        c = tuple(float(v) for v in d['coefficients_rad'])
        if len(c) % 2 != 1 or not all(math.isfinite(v) for v in c):
            raise ConfigError(f'{path}: coefficients_rad must be 2k + 1 finite numbers')
        return cls(sensor, motor, c)


def fit(theta_sensor, theta_true, sensor: str, motor: str, k: int = 10) -> LrhcModel:
    """Least-squares fit of e = theta_true - theta_sensor (wrapped) on the sensor's angle."""
    theta_sensor = np.asarray(theta_sensor, float)
    e = wrap_pi(np.asarray(theta_true, float) - theta_sensor)
    A = _regressors(theta_sensor, k)
    if len(e) < A.shape[1]:
        raise ConfigError(f'LRHC: {len(e)} samples cannot fit {A.shape[1]} coefficients')
    X, *_ = np.linalg.lstsq(A, e, rcond=None)
    return LrhcModel(sensor, motor, tuple(float(x) for x in X))


class Unwrapper:
    """A continuous angle from one absolute within a turn: add 2 pi at each wrap."""

    def __init__(self) -> None:
        self.last = None
        self.turns = 0

    def __call__(self, theta: float) -> float:
        if self.last is not None:
            d = theta - self.last
            if d < -math.pi:
                self.turns += 1
            elif d > math.pi:
                self.turns -= 1
        self.last = theta
        return theta + 2 * math.pi * self.turns
