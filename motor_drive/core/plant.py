"""
Simulated plant: motor + load integrated with fixed-step RK4, voltage held over T_s.

This is the physics behind ``inverter_sim`` and the in-process runner. It owns the truth
state and the measurement noise generator; it knows nothing of the estimator.
"""

import dataclasses
import math

import numpy as np

from motor_drive.core.inverter import (CurrentSensorConfig, InverterConfig, limit_voltage,
                                       quantise)
from motor_drive.core.loads import LoadConfig
from motor_drive.core.motor_model import MotorModel
from motor_drive.core.transforms import clarke, inverse_clarke, wrap_angle

__all__ = ['MeasurementSample', 'TruthSample', 'SimulatedPlant', 'rk4_step']


@dataclasses.dataclass(frozen=True)
class MeasurementSample:
    """What the drive sees at sample k (see msg Measurement)."""

    k: int
    t: float
    i_abc: tuple
    i_ab: tuple
    u_ab: tuple
    u_dc: float
    encoder_position: float
    encoder_velocity: float
    output_enabled: bool


@dataclasses.dataclass(frozen=True)
class TruthSample:
    """Plant state at sample k, for evaluation only."""

    k: int
    i_ab: tuple
    velocity: float
    position: float
    theta_e: float
    load_force: float


def rk4_step(model: MotorModel, x: list, u_ab: tuple, load: LoadConfig, h: float) -> list:
    """Advance the 4-element state ``x`` by one classical RK4 step of h (s); load per stage."""
    f = model.derivatives
    force = load.force
    x0, x1, x2, x3 = x
    a0, a1, a2, a3 = f(x, u_ab, force(x3, x2))
    hh = 0.5 * h
    s = (x0 + hh * a0, x1 + hh * a1, x2 + hh * a2, x3 + hh * a3)
    b0, b1, b2, b3 = f(s, u_ab, force(s[3], s[2]))
    s = (x0 + hh * b0, x1 + hh * b1, x2 + hh * b2, x3 + hh * b3)
    c0, c1, c2, c3 = f(s, u_ab, force(s[3], s[2]))
    s = (x0 + h * c0, x1 + h * c1, x2 + h * c2, x3 + h * c3)
    d0, d1, d2, d3 = f(s, u_ab, force(s[3], s[2]))
    h6 = h / 6.0
    return [x0 + h6 * (a0 + 2.0 * (b0 + c0) + d0), x1 + h6 * (a1 + 2.0 * (b1 + c1) + d1),
            x2 + h6 * (a2 + 2.0 * (b2 + c2) + d2), x3 + h6 * (a3 + 2.0 * (b3 + c3) + d3)]


class SimulatedPlant:
    """
    Motor, load, inverter and sensors; lock-step: ``measure`` then ``apply`` then ``advance``.

    Parameters
    ----------
    model : MotorModel
        Truth model of the motor.
    inverter, sensor, load
        Power stage, current/encoder sensor and load configuration.
    x0 : float
        Initial position (m); the motor starts at rest with zero current.
    rng : numpy.random.Generator
        Source of the measurement noise (the only randomness of a run).

    """

    def __init__(self, model: MotorModel, inverter: InverterConfig,
                 sensor: CurrentSensorConfig, load: LoadConfig, x0: float,
                 rng: np.random.Generator) -> None:
        self.model = model
        self.inverter = inverter
        self.sensor = sensor
        self.load = load
        self.rng = rng
        self.x = [0.0, 0.0, 0.0, float(x0)]
        self.k = 0
        self.enabled = True
        self._u_now = (0.0, 0.0)      # held over [k, k+1]
        self._u_next = (0.0, 0.0)     # commanded at k, held over [k+1, k+2]
        self.voltage_limited = False

    def measure(self) -> MeasurementSample:
        """Sample the currents (noise + ADC) and report the voltage held over [k, k+1]."""
        i_a, i_b, i_c = inverse_clarke(self.x[0], self.x[1])
        noise = self.rng.standard_normal(3) * self.sensor.noise_std
        step, fs = self.sensor.lsb, self.sensor.adc_full_scale
        i_abc = tuple(quantise(i + float(n), step, fs) for i, n in zip((i_a, i_b, i_c), noise))
        res = self.sensor.encoder_resolution
        pos = self.x[3] if res == 0.0 else math.floor(self.x[3] / res) * res
        return MeasurementSample(
            k=self.k, t=self.k * self.inverter.T_s, i_abc=i_abc, i_ab=clarke(*i_abc),
            u_ab=self._u_now, u_dc=self.inverter.u_dc, encoder_position=pos,
            encoder_velocity=self.x[2], output_enabled=self.enabled)

    def truth(self) -> TruthSample:
        """Return the true state at sample k."""
        return TruthSample(k=self.k, i_ab=(self.x[0], self.x[1]), velocity=self.x[2],
                           position=self.x[3], theta_e=wrap_angle(self.model.theta_e(self.x[3])),
                           load_force=self.load.force(self.x[3], self.x[2]))

    def apply(self, u_ab: tuple, enabled: bool) -> None:
        """Take the command of sample k; a disabled or non-finite command applies zero."""
        ok = enabled and all(math.isfinite(u) for u in u_ab)
        self.enabled = ok
        if not ok:
            u_ab = (0.0, 0.0)
        u_a, u_b, self.voltage_limited = limit_voltage(u_ab[0], u_ab[1], self.inverter.u_max)
        self._u_next = (u_a, u_b)
        if not ok:
            self._u_now = (0.0, 0.0)   # safe state at once: no stale command is held

    def advance(self) -> None:
        """Integrate over [k, k+1] with the held voltage and move to sample k+1."""
        h = self.inverter.T_s / self.inverter.substeps
        x = self.x
        for _ in range(self.inverter.substeps):
            x = rk4_step(self.model, x, self._u_now, self.load, h)
            self.model.clamp(x)
        self.x = x
        self._u_now = self._u_next
        self.k += 1
