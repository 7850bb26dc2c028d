"""
Standstill angle of the hybrid stepper by current pulses, Persson §5.3 (the drive side).

A reset pulse per phase, then a + and a - pulse per phase (0.1 ms at 40 V); per phase the
difference of the peak magnitudes Delta i = |i+| - |i-| (5.8) follows the electrical angle
over one period, polarity included. Two estimates:

- S-HSM1 (5.9): theta_0 = atan2(Delta i_b, Delta i_a) (atan2, not atan: digest §5.3);
- S-HSM2 (5.10): the nearest of N = 50 reference points per period,
  argmin_k |Delta i_a - ref_a(k)| + |Delta i_b - ref_b(k)|, the table calibrated on
  measured data (``calibrate``), never from the model.

The pulses give theta_e only; the pole pair is unknown (the rotor angle within one of the
50 periods is what the EKF needs, Persson §4.9).
"""

import dataclasses
import math
import pathlib

import numpy as np

from motor_drive.core.errors import ConfigError

__all__ = ['RESET', 'SEQUENCE', 'deltas', 'atan_angle', 'PulseTable', 'calibrate',
           'table_angle', 'run_pulses']

RESET = (('a', 1), ('b', 1))          # the reset pulses, read and discarded
SEQUENCE = (('a', 1), ('a', -1), ('b', 1), ('b', -1))


def deltas(peaks: dict, saturated: float = math.inf) -> tuple:
    """Return (Delta i_a, Delta i_b) (A) of the four readings ``peaks[(phase, sign)]``."""
    for key in SEQUENCE:
        v = peaks.get(key)
        if v is None or not math.isfinite(v):
            raise ConfigError(f'pulse reading {key} is missing or not finite: {v}')
        if abs(v) >= saturated:
            raise ConfigError(f'pulse reading {key} = {v:.2f} A is saturated '
                              f'(ADC range {saturated} A)')
    return tuple(abs(peaks[(p, 1)]) - abs(peaks[(p, -1)]) for p in 'ab')


def atan_angle(d_a: float, d_b: float) -> float:
    """S-HSM1, Persson (5.9) with atan2: the electrical angle (rad) in [0, 2 pi)."""
    return math.atan2(d_b, d_a) % (2 * math.pi)


@dataclasses.dataclass(frozen=True)
class PulseTable:
    """Reference curves Delta i_a, Delta i_b at N equidistant electrical angles (5.10)."""

    motor: str
    theta: np.ndarray      # rad el, N points
    d_a: np.ndarray        # A
    d_b: np.ndarray        # A

    def save(self, path) -> None:
        rows = np.column_stack([self.theta, self.d_a, self.d_b])
        np.savetxt(path, rows, delimiter=',', fmt='%.9g',
                   header=f'motor: {self.motor}\ntheta_e_rad,delta_i_a_A,delta_i_b_A')

    @classmethod
    def load(cls, path, motor: str = None) -> 'PulseTable':
        path = pathlib.Path(path)
        try:
            head = path.read_text().splitlines()[0]
            rows = np.loadtxt(path, delimiter=',', ndmin=2)
        except (OSError, ValueError, IndexError) as exc:
            raise ConfigError(f'{path}: cannot read the pulse table ({exc})') from None
        name = head.removeprefix('# motor: ').strip()
        if motor is not None and name != motor:
            raise ConfigError(f'{path}: pulse table of {name!r}, not of {motor!r}')
        return cls(name, rows[:, 0], rows[:, 1], rows[:, 2])


def calibrate(theta_e, d_a, d_b, motor: str, n: int = 50) -> PulseTable:
    """
    Persson §5.3.2: the mean Delta i of the measurements in each of ``n`` bins of the
    electrical angle (the true angles, from a reference sensor while calibrating).
    """
    theta_e = np.mod(np.asarray(theta_e, float), 2 * math.pi)
    k = np.minimum((theta_e / (2 * math.pi) * n).astype(int), n - 1)
    if np.bincount(k, minlength=n).min() == 0:
        raise ConfigError(f'pulse calibration: an angle bin of {n} has no measurement')
    mean = [np.bincount(k, weights=np.asarray(d, float), minlength=n) / np.bincount(k)
            for d in (d_a, d_b)]
    return PulseTable(motor, (np.arange(n) + 0.5) * 2 * math.pi / n, mean[0], mean[1])


def table_angle(table: PulseTable, d_a: float, d_b: float) -> float:
    """S-HSM2, Persson (5.10): the table angle with the least |a - a_ref| + |b - b_ref|."""
    k = int(np.argmin(np.abs(d_a - table.d_a) + np.abs(d_b - table.d_b)))
    return float(table.theta[k])


def run_pulses(measure, u: float, duration: float) -> dict:
    """The §5.3.1 sequence through ``measure(phase, sign, u, duration)``: reset, then +/-."""
    for phase, sign in RESET:
        measure(phase, sign, u, duration)
    return {(phase, sign): measure(phase, sign, u, duration) for phase, sign in SEQUENCE}
