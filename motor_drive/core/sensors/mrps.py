"""
Low-cost magnetoresistive rotary position sensor (MRPS) of Zhou 2018, the plant side.

Absolute within one revolution; its error is harmonic in the mechanical angle (Zhou §4.1:
orders 1, 2 and 4 dominant, after Ronquist 2016), plus noise and 14-bit quantisation. The
thesis gives no amplitudes; the defaults are the digest's (§8.3), with two orders (12, 16)
beyond the 10 that LRHC fits, so the compensation leaves a realistic residual:

    theta_MRPS = wrap( theta + offset + sum_n A_n sin(n theta + phi_n) + noise ), quantised
"""

import dataclasses
import math

import numpy as np

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['MrpsConfig', 'Mrps']

# digest §8.3, mechanical degrees: orders 1..10, then 12 and 16
DIGEST_AMPLITUDES = (0.35, 0.25, 0.06, 0.15, 0.03, 0.02, 0.02, 0.015, 0.01, 0.01)
DIGEST_EXTRA = (0.008, 0.006)


@dataclasses.dataclass(frozen=True)
class MrpsConfig:
    """The sensor instance (an assumption: the digest's §8.3 values)."""

    enabled: bool = dataclasses.field(default=False, metadata=spec(
        doc='fit the sensor: measurement.mrps_angle carries its reading'))
    name: str = 'MRPS (Zhou 2018)'
    offset: float = dataclasses.field(default=5.0, metadata=spec(
        'deg mech', ge=-360.0, le=360.0, source='digest §8.3', doc='origin offset to the rotor'))
    amplitudes: tuple[float, ...] = dataclasses.field(default=DIGEST_AMPLITUDES, metadata=spec(
        'deg mech', ge=0.0, le=90.0, source='digest §8.3', doc='harmonics 1, 2, ... of the error'))
    extra_orders: tuple[float, ...] = dataclasses.field(default=(12.0, 16.0), metadata=spec(
        '', ge=1.0, le=1000.0, doc='orders beyond the fitted ones'))
    extra_amplitudes: tuple[float, ...] = dataclasses.field(default=DIGEST_EXTRA, metadata=spec(
        'deg mech', ge=0.0, le=90.0, source='digest §8.3'))
    noise_std: float = dataclasses.field(default=0.02, metadata=spec(
        'deg mech', ge=0.0, le=10.0, source='digest §8.3 (1 deg el)'))
    bits: int = dataclasses.field(default=14, metadata=spec(
        'bit', ge=0, le=24, source='digest §8.3', doc='resolution per revolution; 0 = none'))
    phase_seed: int = dataclasses.field(default=17, metadata=spec(
        '', ge=0, le=2 ** 63 - 1, doc='the harmonics\' phases: this installation'))
    failure: str = dataclasses.field(default='none', metadata=spec(
        choices=('none', 'nan', 'stuck'), doc='a sensor fault from failure_time on (tests, '
        'demonstrations): no reading, or the last reading repeated'))
    failure_time: float = dataclasses.field(default=0.0, metadata=spec(
        's', ge=0.0, le=1e4, doc='plant time of the failure'))

    def __post_init__(self) -> None:
        check_fields(self)
        if len(self.extra_orders) != len(self.extra_amplitudes):
            raise ConfigError(f'extra_orders has {len(self.extra_orders)} elements, '
                              f'extra_amplitudes {len(self.extra_amplitudes)}: one each')


class Mrps:
    """``read(theta)``: the sensor's angle in [0, 2 pi) for the true rotor angle (rad)."""

    def __init__(self, cfg: MrpsConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        orders = list(range(1, len(cfg.amplitudes) + 1)) + list(cfg.extra_orders)
        amps = list(cfg.amplitudes) + list(cfg.extra_amplitudes)
        phases = np.random.default_rng([cfg.phase_seed, 3]).uniform(0, 2 * math.pi, len(orders))
        self.terms = [(n, math.radians(a), p) for n, a, p in zip(orders, amps, phases)]
        self.step = 2 * math.pi / 2 ** cfg.bits if cfg.bits else 0.0
        self.last = None

    def error(self, theta: float) -> float:
        """The systematic error (rad) at the true angle theta (rad), noise aside."""
        return math.radians(self.cfg.offset) + sum(a * math.sin(n * theta + p)
                                                   for n, a, p in self.terms)

    def read(self, theta: float, t: float = 0.0) -> float:
        """One reading (rad, in [0, 2 pi)) at plant time t (s)."""
        if self.cfg.failure != 'none' and t >= self.cfg.failure_time:
            if self.cfg.failure == 'nan' or self.last is None:
                return math.nan
            return self.last
        self.last = self._read(theta)
        return self.last

    def _read(self, theta: float) -> float:
        noise = math.radians(self.cfg.noise_std) * float(self.rng.standard_normal())
        out = (theta + self.error(theta) + noise) % (2 * math.pi)
        if self.step:
            out = (round(out / self.step) * self.step) % (2 * math.pi)
        return out
