"""
Simulated plant: motor + load integrated with fixed-step RK4, voltage held over T_s.

This is the physics behind ``inverter_sim`` and the in-process runner. It owns the truth
state and the measurement noise generator; it knows nothing of the estimator.
"""

import collections
import dataclasses
import math

import numpy as np

from motor_drive.core.errors import ConfigError
from motor_drive.core.inverter import (CurrentSensorConfig, inverter_voltage_error,
                                       InverterConfig, limit_voltage, phase_currents, quantise,
                                       stator_currents)
from motor_drive.core.loads import LoadConfig
from motor_drive.core.motor_instance import force_ripple, PlantConfig, WindingThermal
from motor_drive.core.motors.stator_frame import MotorModel
from motor_drive.core.transforms import wrap_angle

__all__ = ['MeasurementSample', 'TruthSample', 'SimulatedPlant', 'rk4_step', 'REST_SPEED']

REST_SPEED = 1e-3     # m/s (rad/s): above this a standstill reading is not valid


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
    mrps_angle: float = math.nan    # rad in [0, 2 pi): the low-cost sensor (NaN: none fitted)


@dataclasses.dataclass(frozen=True)
class TruthSample:
    """Plant state at sample k, for evaluation only."""

    k: int
    i_ab: tuple
    velocity: float
    position: float
    theta_e: float
    load_force: float
    winding_temperature: float = math.nan      # degC, NaN without the thermal model


def rk4_step(model: MotorModel, x: list, u_ab: tuple, force, h: float) -> list:
    """Advance the 4-element state ``x`` by one RK4 step of h (s); ``force(x_p, v_p)`` per stage."""
    f = model.derivatives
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
        Truth model of the motor (this instance's parameters, not the drive's).
    inverter, sensor, load
        Power stage, current/encoder sensor and load configuration.
    x0 : float
        Initial position (m); the motor starts at rest with zero current.
    rng : numpy.random.Generator
        Source of the measurement noise (the only randomness of a run).
    instance : PlantConfig
        What this motor adds to the model: heating, inverter errors, sensor errors, ripple.
    mrps : core.sensors.mrps.Mrps, optional
        A low-cost magnetic position sensor on the shaft (Zhou 2018).

    """

    def __init__(self, model: MotorModel, inverter: InverterConfig,
                 sensor: CurrentSensorConfig, load: LoadConfig, x0: float,
                 rng: np.random.Generator, instance: PlantConfig = PlantConfig(),
                 mrps=None) -> None:
        self.model = model
        self.inverter = inverter
        self.sensor = sensor
        self.load = load
        self.rng = rng
        self.instance = instance
        self.mrps = mrps                # core.sensors.mrps.Mrps or None
        model.core_loss_resistance = instance.core_loss_resistance
        self.phases = model.params.phases
        self.u_max = inverter.voltage_limit(self.phases)
        self.thermal = None
        if instance.thermal.enabled:
            self.thermal = WindingThermal(instance.thermal, model.params.R, self.phases)
            model.set_resistance(self.thermal.R)      # the winding starts at T_initial
        self._inverter_drop = instance.inverter_drop(inverter.u_dc, inverter.T_s)
        self._ripple = instance.ripple_amplitude > 0.0
        self._sticks = load.stiction and bool(load.coulomb or load.static)
        self.x = [0.0, 0.0, 0.0, float(x0)]
        # encoder readings of the last samples, for a speed from counts (as the drive's
        # encoder interface has it, never the true speed; issue 8)
        self._encoder = collections.deque([self._encoder_reading()] * (
            sensor.encoder_speed_window + 1), maxlen=sensor.encoder_speed_window + 1)
        self.k = 0
        self.enabled = True
        self._u_now = (0.0, 0.0)      # held over [k, k+1]
        self._u_next = (0.0, 0.0)     # commanded at k, held over [k+1, k+2]
        self.voltage_limited = False

    def measure(self) -> MeasurementSample:
        """Sample the currents (noise + ADC) and report the voltage held over [k, k+1]."""
        i_abc = phase_currents(*self.winding_currents(), self.phases)
        noise = self.rng.standard_normal(self.phases) * self.sensor.noise_std
        step, fs = self.sensor.lsb, self.sensor.adc_full_scale
        gain, offset = self.instance.current_gain, self.instance.current_offset
        i_abc = tuple(quantise(g * i + o + float(n), step, fs)
                      for i, g, o, n in zip(i_abc, gain, offset, noise))
        enc = self._encoder
        speed = (enc[-1] - enc[0]) / ((len(enc) - 1) * self.inverter.T_s)
        return MeasurementSample(
            k=self.k, t=self.k * self.inverter.T_s, i_abc=i_abc, i_ab=stator_currents(i_abc),
            u_ab=self._u_now, u_dc=self.inverter.u_dc, encoder_position=enc[-1],
            encoder_velocity=speed, output_enabled=self.enabled,
            mrps_angle=(self.mrps.read(self.x[3], self.k * self.inverter.T_s)
                        if self.mrps is not None else math.nan))

    def truth(self) -> TruthSample:
        """Return the true state at sample k."""
        return TruthSample(k=self.k, i_ab=self.winding_currents(), velocity=self.x[2],
                           position=self.x[3], theta_e=wrap_angle(self.model.theta_e(self.x[3])),
                           load_force=self.force(self.x[3], self.x[2])
                           + self.load.transient(self.k * self.inverter.T_s),
                           winding_temperature=self.thermal.T if self.thermal else math.nan)

    def winding_currents(self) -> tuple:
        """The stator-frame currents in the windings now (the states, unless iron losses)."""
        return self.model.terminal_currents(self.x)

    def mam_measure(self, front_end, phase: str, f: float, i_hat: float, sign: int) -> float:
        """
        One reading of the MAM front end (core.standstill.mam_physics) on this glider; the
        front end needs it at rest, so a moving glider is refused here, on the plant's side:
        the drive never reads the true speed.
        """
        self._at_rest(f'glider moving at {self.x[2]:.3f} m/s: MAM needs standstill')
        return front_end.measure(self.x[3], phase, f, i_hat, sign)

    def pulse_measure(self, front_end, phase: str, sign: int, u: float,
                      duration: float) -> float:
        """
        One current pulse of the HSM pulse method (core.standstill.pulse_physics) on this
        rotor; refused while it turns, like ``mam_measure``.
        """
        self._at_rest(f'rotor turning at {self.x[2]:.3f} rad/s: the current pulses need '
                      f'standstill')
        return front_end.measure(self.x[3], phase, sign, u, duration)

    def _encoder_reading(self) -> float:
        """The position the encoder reports: whole counts of its resolution."""
        res = self.sensor.encoder_resolution
        return self.x[3] if res == 0.0 else math.floor(self.x[3] / res) * res

    def _at_rest(self, refusal: str) -> None:
        if abs(self.x[2]) > REST_SPEED:
            raise ConfigError(refusal)

    def force(self, x_p: float, v_p: float) -> float:
        """External force on the motor (N): the load plus this motor's force ripple."""
        f = self.load.force(x_p, v_p)
        if self._ripple:
            f += force_ripple(x_p, self.instance, self.model.params.pole_period)
        return f

    def _with(self, transient: float):
        def force(x_p, v_p):
            return self.force(x_p, v_p) + transient
        return force

    def _stick(self, before: list, after: list, u_ab: tuple, force) -> list:
        """
        Karnopp's stick (``load.stiction``): an axis that slowed below coulomb_v_eps or
        reversed within the substep stays where it was, at rest, while the other forces on
        it (the motor's, the load's without the dry friction, which is 0 at rest) stay
        within the breakaway friction.
        """
        v0, v1 = before[2], after[2]
        if v0 * v1 > 0.0 and abs(v1) >= self.load.coulomb_v_eps:
            return after
        rest = [after[0], after[1], 0.0, before[3]]
        push = self.model.derivatives(rest, u_ab, force(before[3], 0.0))[2] \
            * self.model.params.inertia
        return rest if abs(push) <= self.load.breakaway(push) else after

    def apply(self, u_ab: tuple, enabled: bool) -> None:
        """Take the command of sample k; a disabled or non-finite command applies zero."""
        ok = enabled and all(math.isfinite(u) for u in u_ab)
        self.enabled = ok
        if not ok:
            u_ab = (0.0, 0.0)
        u_a, u_b, self.voltage_limited = limit_voltage(u_ab[0], u_ab[1], self.u_max,
                                                       self.phases)
        self._u_next = (u_a, u_b)
        if not ok:
            self._u_now = (0.0, 0.0)   # safe state at once: no stale command is held

    def advance(self) -> None:
        """Integrate over [k, k+1] with the held voltage and move to sample k+1."""
        inv = self.inverter
        h = inv.T_s / inv.substeps
        x = self.x
        force = self.force if self._ripple else self.load.force
        for j in range(inv.substeps):
            if self.load.timed:       # held over the substep (T_s/4 = 10 us vs a 0.5 ms rise)
                tr = self.load.transient(self.k * inv.T_s + j * h)
                force = self._with(tr)
            u = self._u_now
            if self._inverter_drop and self.enabled:
                # the error follows the current's sign: evaluated per substep, held over it
                i_ab = self.model.terminal_currents(x)
                e = inverter_voltage_error(phase_currents(*i_ab, self.phases),
                                           self._inverter_drop,
                                           self.instance.dead_time_current)
                u = (u[0] + e[0], u[1] + e[1])
            moved = rk4_step(self.model, x, u, force, h)
            x = self._stick(x, moved, u, force) if self._sticks else moved
            self.model.clamp(x)
        if self.thermal is not None:
            self.thermal.advance(self.model.terminal_currents(x), inv.T_s)
            self.model.set_resistance(self.thermal.R)
        self.x = x
        self._encoder.append(self._encoder_reading())
        self._u_now = self._u_next
        self.k += 1
