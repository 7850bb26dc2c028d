"""
Inverter and current measurement models, Persson §6.2 and §7.2.

The inverter applies the command of sample k over [k+1, k+2] (one sample of computation
delay on the DSP) and saturates the phase voltage from the bus. The ADC samples in the
middle of the PWM off period, so the output is limited to 95 % (Persson §6.2.3).

Two power stages: a 3-phase bridge on a star winding (the linear motor: the voltage vector
lies in the hexagon, used up to its inscribed circle u_dc/sqrt 3), and two H-bridges on
the two windings of the HSM (each winding gets up to +-u_dc on its own: a square).
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.transforms import clarke, inverse_clarke

__all__ = ['InverterConfig', 'CurrentSensorConfig', 'limit_voltage', 'quantise',
           'inverter_voltage_error', 'phase_currents', 'stator_currents']


@dataclasses.dataclass(frozen=True)
class InverterConfig:
    """Power stage: bus, usable voltage, sampling and integration (delay: one sample)."""

    T_s: float = dataclasses.field(default=80e-6, metadata=spec(
        's', gt=1e-7, le=1e-2, source='Persson §6.2.3 (12.5 kHz)', doc='sampling period'))
    u_dc: float = dataclasses.field(default=80.0, metadata=spec(
        'V', gt=0.0, le=1500.0, source='Persson §6.2', doc='DC bus voltage'))
    voltage_margin: float = dataclasses.field(default=0.95, metadata=spec(
        '', gt=0.0, le=1.0, source='Persson §6.2.3', doc='usable fraction of the voltage'))
    # Digest §8.1 suggests RK4 at <= T_s/8; T_s/4 = 20 us is 0.09 of L/R and stays within
    # 1e-6 A of scipy's solve_ivp (test_plant.py), so the cheaper default is kept.
    substeps: int = dataclasses.field(default=4, metadata=spec(
        '', ge=1, le=64, source='digest §8.1', doc='RK4 substeps per sample'))

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def u_max(self) -> float:
        """Largest |u_alpha_beta| (V): space-vector limit u_dc / sqrt 3 times the margin."""
        return self.voltage_margin * self.u_dc / math.sqrt(3.0)

    def voltage_limit(self, phases: int) -> float:
        """The limit for the motor's phases: the 3-phase circle or each H-bridge's +-u_dc."""
        return self.u_max if phases == 3 else self.voltage_margin * self.u_dc


@dataclasses.dataclass(frozen=True)
class CurrentSensorConfig:
    """Shunt + ADC per phase: additive Gaussian noise, then quantisation."""

    noise_std: float = dataclasses.field(default=0.05, metadata=spec(
        'A', ge=0.0, le=10.0, source='digest §9 (not given in the thesis)',
        doc='current noise, 1 sigma per phase'))
    adc_bits: int = dataclasses.field(default=12, metadata=spec(
        'bit', ge=0, le=24, doc='ADC resolution; 0 = no quantisation'))
    adc_full_scale: float = dataclasses.field(default=10.0, metadata=spec(
        'A', gt=0.0, le=1e4, doc='ADC range is +- full scale'))
    encoder_resolution: float = dataclasses.field(default=10e-6, metadata=spec(
        'm', ge=0.0, le=1e-2, source='Persson §6.2 (LIDA 18C, 10 um)',
        doc='reference encoder resolution; 0 = exact'))
    encoder_speed_window: int = dataclasses.field(default=16, metadata=spec(
        'samples', ge=1, le=4096,
        doc='the encoder speed is the count difference over this many samples (1.28 ms at '
            '80 us: 7.8 mm/s per 10 um count; a half-window lag)'))

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def lsb(self) -> float:
        """Return the ADC step (A), 0 when quantisation is off."""
        if self.adc_bits == 0:
            return 0.0
        return 2.0 * self.adc_full_scale / (2 ** self.adc_bits)


def limit_voltage(u_alpha: float, u_beta: float, u_max: float, phases: int = 3) -> tuple:
    """
    Return the command scaled into the circle |u| <= u_max (3 phases) or the square
    |u_a|, |u_b| <= u_max (two H-bridges), direction kept, and whether it was limited.
    """
    mag = (math.hypot(u_alpha, u_beta) if phases == 3
           else max(abs(u_alpha), abs(u_beta)))
    if mag <= u_max:
        return u_alpha, u_beta, False
    k = u_max / mag
    return u_alpha * k, u_beta * k, True


def quantise(value: float, step: float, full_scale: float) -> float:
    """Round to the nearest ADC step and clip to +- full scale."""
    if step > 0.0:
        value = round(value / step) * step
    return min(max(value, -full_scale), full_scale)


def inverter_voltage_error(i_abc: tuple, drop: float, i_fade: float) -> tuple:
    """
    Return the alpha-beta voltage error of dead time and device drop for phase currents i_abc
    (three phases, or the two windings a, b of an HSM).

    Each leg loses ``drop`` = u_dc t_d / T_s + V_device against its current's direction (the
    classic average dead-time model), faded by tanh(i / i_fade) near zero current. The full
    Clarke transform drops the common mode, which a star winding never sees
    (``transforms.clarke`` assumes a zero sum).
    """
    if len(i_abc) == 2:
        # an H-bridge per winding: both of its legs lose ``drop`` against the current
        return tuple(-2.0 * drop * math.tanh(i / i_fade) for i in i_abc)
    a, b, c = (-drop * math.tanh(i / i_fade) for i in i_abc)
    return (2.0 * a - b - c) / 3.0, (b - c) / math.sqrt(3.0)


def phase_currents(i_a: float, i_b: float, phases: int) -> tuple:
    """Stator-frame currents to the phase currents the shunts see (3 via Clarke, or a, b)."""
    return inverse_clarke(i_a, i_b) if phases == 3 else (i_a, i_b)


def stator_currents(i_phase: tuple) -> tuple:
    """The measured phase currents in the stator frame (alpha, beta or a, b)."""
    return clarke(*i_phase) if len(i_phase) == 3 else tuple(i_phase)
