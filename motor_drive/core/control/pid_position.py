"""
Position control of the hybrid stepper on a position sensor, Zhou 2018 §2.3-2.5.

A torque reference from one of the four designs (Zhou (2.4)-(2.6), digest §2.3; e = r - x)

    (i)   tau = K_P e + K_I int e + K_D de/dt
    (ii)  (i) + K_w (w_ref - w)                     speed feedback
    (iii) (i) + K_v w_ref + J a_ref                 speed and acceleration feed-forward
    (iv)  (ii) + K_v w_ref + J a_ref

with the friction compensation (2.8) in place of K_v w_ref on (iii)/(iv), then vector control
(i_d* = 0, i_q* = tau / K_m) with PI d/q current loops and the decoupling and back-EMF
feed-forward of (3.3), through the sensor's electrical angle. Zhou prints no gains: the
position loop is placed as a triple pole at ``bandwidth`` (digest §2.4: K_P = 3 J w^2,
K_D = 3 J w - K_v, K_I = J w^3), the current loop by pole-zero cancellation (digest §2.2).
K_v and J of the feed-forward are the drive's model (``model_error`` makes them wrong).
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.control.output import ControlOutput
from motor_drive.core.control.pi import PiController
from motor_drive.core.inverter import limit_voltage
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import inverse_park, park

__all__ = ['PidPositionConfig', 'PidPositionController', 'DESIGNS', 'friction_feedforward']

# design -> (speed feedback, feed-forward, integral); Zhou §5.2.3: (ii) was run without the
# integral ("if an integral controller is applied the position error increases")
DESIGNS = {'i': (False, False, True), 'ii': (True, False, False),
           'iii': (False, True, True), 'iv': (True, True, True)}


@dataclasses.dataclass(frozen=True)
class PidPositionConfig:
    """Zhou's designs; every gain the thesis leaves to the implementation has a default here."""

    design: str = dataclasses.field(default='iii', metadata=spec(
        choices=tuple(DESIGNS), source='Zhou §2.4 (2.4)-(2.6)'))
    friction_compensation: bool = dataclasses.field(default=False, metadata=spec(
        source='Zhou (2.8)', doc='m tanh(w_ref / w_s) in place of K_v w_ref below w_th '
        '(designs iii and iv)'))
    bandwidth: float = dataclasses.field(default=2 * math.pi * 20.0, metadata=spec(
        'rad/s', gt=0.0, le=1e4, source='digest §2.4 (not given)',
        doc='triple pole of the position loop'))
    k_w: float = dataclasses.field(default=0.02, metadata=spec(
        'N m s/rad', ge=0.0, le=100.0, source='not given', doc='speed feedback (ii, iv)'))
    speed_source: str = dataclasses.field(default='estimate', metadata=spec(
        choices=('estimate', 'derivative'), source='digest §8.4',
        doc='w of the speed feedback: the EKF estimate (as Zhou) or the filtered derivative '
            'of the sensor position'))
    derivative_cutoff: float = dataclasses.field(default=2 * math.pi * 300.0, metadata=spec(
        'rad/s', gt=0.0, le=1e6, doc='low-pass of de/dt (the encoder steps 0.009 deg)'))
    fc_magnitude: float = dataclasses.field(default=0.015, metadata=spec(
        'N m', ge=0.0, le=100.0, source='Zhou (2.8) m, not given', doc='of the tanh'))
    fc_speed: float = dataclasses.field(default=1.0, metadata=spec(
        'rad/s', gt=0.0, le=1e4, source='digest §3.3 w_s', doc='tanh(w_ref / this)'))
    fc_threshold: float = dataclasses.field(default=2.0, metadata=spec(
        'rad/s', ge=0.0, le=1e4, source='Zhou (2.8) w_th, not given',
        doc='above it the feed-forward is K_v w_ref again'))
    current_bandwidth: float = dataclasses.field(default=2 * math.pi * 1000.0, metadata=spec(
        'rad/s', gt=0.0, le=1e6, source='digest §2.2', doc='of the PI current loops'))
    decoupling: bool = dataclasses.field(default=True, metadata=spec(
        source='Zhou (3.3)', doc='-N w L i_q on d, +N w L i_d + K_m w on q'))

    def __post_init__(self) -> None:
        check_fields(self)

    def gains(self, J: float, K_v: float) -> tuple:
        """(K_P, K_I, K_D) of the triple pole, digest §2.4; (ii) has no integral."""
        w = self.bandwidth
        integral = DESIGNS[self.design][2]
        return 3.0 * J * w * w, J * w ** 3 if integral else 0.0, max(3.0 * J * w - K_v, 0.0)


def friction_feedforward(cfg: PidPositionConfig, K_v: float, w_ref: float) -> float:
    """Zhou (2.8): m tanh(w / w_s) below the threshold, K_v w above (the thesis's law)."""
    # the sign follows w_ref: (2.7) prints sgn inverted, a typo (digest §3.2)
    if cfg.friction_compensation and abs(w_ref) < cfg.fc_threshold:
        return cfg.fc_magnitude * math.tanh(w_ref / cfg.fc_speed)
    return K_v * w_ref


class PidPositionController:
    """
    ``step`` has the other controllers' signature; its reference is the motion
    (position, speed, acceleration) of ``profiles.Motion``.
    """

    def __init__(self, model: MotorParams, cfg: PidPositionConfig, i_max: float, T_s: float,
                 u_max: float) -> None:
        self.model, self.cfg = model, cfg
        self.i_max, self.T_s, self.u_max = i_max, T_s, u_max
        self.speed_fb, self.feedforward, _ = DESIGNS[cfg.design]
        self.K_P, self.K_I, self.K_D = cfg.gains(model.inertia, model.K_f)
        w = cfg.current_bandwidth
        self.pi_d = PiController(model.L * w, model.R * w, T_s, math.inf)
        self.pi_q = PiController(model.L * w, model.R * w, T_s, math.inf)
        self.alpha = 1.0 - math.exp(-cfg.derivative_cutoff * T_s)   # first-order low-pass
        self.reset()

    def describe(self) -> str:
        """One line on the design, for the node's ready message."""
        fc = ' + friction compensation' if self.cfg.friction_compensation else ''
        return (f'Zhou design ({self.cfg.design}){fc}: K_P = {self.K_P:.3g} N m/rad, '
                f'K_I = {self.K_I:.3g}, K_D = {self.K_D:.3g}')

    def reset(self) -> None:
        """Clear the integrators and the derivative filter (after a fault, before enabling)."""
        self.pi_d.reset()
        self.pi_q.reset()
        self.integral = 0.0
        self.x_last = None
        self.w_filtered = 0.0
        self._saturated = self._i_limited = False

    def _speed(self, x_p: float) -> float:
        """The sensor position's derivative, low-passed (rad/s)."""
        if self.x_last is not None:
            raw = (x_p - self.x_last) / self.T_s
            self.w_filtered += self.alpha * (raw - self.w_filtered)
        self.x_last = x_p
        return self.w_filtered

    def torque(self, x_p: float, w: float, motion: tuple) -> float:
        """The torque reference (N m) of the configured design."""
        mp, cfg = self.model, self.cfg
        x_ref, w_ref, a_ref = motion
        w_sensor = self._speed(x_p)
        e = x_ref - x_p
        if not self._i_limited:           # the position integrator holds while i_q is limited
            self.integral += e * self.T_s
        tau = self.K_P * e + self.K_I * self.integral + self.K_D * (w_ref - w_sensor)
        if self.speed_fb:
            w_fb = w if cfg.speed_source == 'estimate' else w_sensor
            tau += cfg.k_w * (w_ref - w_fb)
        if self.feedforward:
            tau += friction_feedforward(cfg, mp.K_f, w_ref) + mp.inertia * a_ref
        return tau

    def step(self, i_ab: tuple, theta_e: float, w: float, x_p: float, motion: tuple,
             load: float = 0.0):
        """Return the voltage command (ControlOutput) for the sensor position x_p (rad)."""
        mp = self.model
        i_q_ref = self.torque(x_p, w, motion) / mp.force_constant
        self._i_limited = abs(i_q_ref) > self.i_max
        i_q_ref = min(max(i_q_ref, -self.i_max), self.i_max)
        i_d, i_q = park(i_ab[0], i_ab[1], theta_e)
        u_d = self.pi_d.output(-i_d, self._saturated)
        u_q = self.pi_q.output(i_q_ref - i_q, self._saturated)
        if self.cfg.decoupling:            # Zhou (3.3), with the sign of digest §1.4
            w_L = mp.L * mp.p * w
            u_d -= w_L * i_q
            u_q += w_L * i_d + mp.K_m * w
        u_a, u_b = inverse_park(u_d, u_q, theta_e)
        u_a, u_b, self._saturated = limit_voltage(u_a, u_b, self.u_max, mp.phases)
        return ControlOutput((u_a, u_b), i_d, i_q, 0.0, i_q_ref, u_d, u_q)
