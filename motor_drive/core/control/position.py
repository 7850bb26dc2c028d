"""
Sensorless position control of the linear motor with explicit force control, Persson §6.5.2.

Cascade: LQ position loop -> i_q reference (saturated) -> PI d/q current loops with the
decoupling feed-forward of (6.35), Park transform through the estimated angle.
"""

import dataclasses

from motor_drive.core.config import check_fields, spec
from motor_drive.core.control.field_hold import FieldHoldConfig
from motor_drive.core.control.microstep import MicrostepConfig
from motor_drive.core.control.lq import lq_gains, position_plant
from motor_drive.core.control.output import ControlOutput
from motor_drive.core.control.pi import PiController
from motor_drive.core.control.pid_position import PidPositionConfig
from motor_drive.core.errors import ConfigError
from motor_drive.core.inverter import limit_voltage
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import inverse_park, park

__all__ = ['ControllerConfig', 'ControlOutput', 'PositionController']


@dataclasses.dataclass(frozen=True)
class SpeedPiConfig:
    """The PI gains of Persson Table 7.2 in its units (digest §3.5), and the limits."""

    current_kp: float = dataclasses.field(default=20.0, metadata=spec(
        'V/A', gt=0.0, le=1e4, source='Persson Table 7.2'))
    current_ki: float = dataclasses.field(default=0.04, metadata=spec(
        'V/A per sample', ge=0.0, le=1e4, source='Persson Table 7.2'))
    speed_kp: float = dataclasses.field(default=5e-3, metadata=spec(
        'A/rpm', gt=0.0, le=1e3, source='Persson Table 7.2'))
    speed_ki: float = dataclasses.field(default=8e-6, metadata=spec(
        'A/rpm per sample', ge=0.0, le=1e3, source='Persson Table 7.2'))
    current_freeze: float = dataclasses.field(default=2.0, metadata=spec(
        'A', gt=0.0, le=100.0, source='Persson (3.28); value not given',
        doc='the current integrators hold while |e| > this'))
    # (3.28)'s threshold is not given. At 100 rpm the 0 -> 1000 rpm step (H1) takes 67 ms
    # with no overshoot but the current falls from 4 A at once; with the integrator held
    # only while the current is limited, 990 rpm comes at 19 ms (digest §6.2 H1 [V]) with
    # the current at 4 A while accelerating (Fig. 7.6) and 59 rpm overshoot
    speed_freeze: float = dataclasses.field(default=1e4, metadata=spec(
        'rpm', gt=0.0, le=1e5, source='Persson (3.28); value not given',
        doc='the speed integrator holds while |e| > this (and while the current is limited)'))
    psi: float = dataclasses.field(default=0.0, metadata=spec(
        'deg el', ge=-90.0, le=90.0, source='Persson §7.6.6',
        doc='commutation angle: i_d = |i| sin psi, i_q = i cos psi'))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """
    Position and current control design.

    Q1/Q2 are the LQ weights on [v_p, x_p] and i_q_ref; the defaults reproduce Persson's
    K_q = [11, 492], K_r = 492 (6.47) (weights not printed in the thesis; digest §3.4).
    The current PIs are placed by pole-zero cancellation, K_P = L w_c and K_I = R w_c, which
    gives a first-order current loop of bandwidth w_c (gains not printed; Persson §6.5).
    """

    Q1: tuple[float, ...] = dataclasses.field(default=(62.1, 2.42e5), metadata=spec(
        '', ge=0.0, le=1e12, length=2, source='digest §3.4 (reproduces (6.47))'))
    Q2: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=1e12))
    i_max: float = dataclasses.field(default=4.0, metadata=spec(
        'A', gt=0.0, le=100.0, source='Persson §6.7 (3.5 A in simulation §6.6)'))
    current_bandwidth: float = dataclasses.field(default=3000.0, metadata=spec(
        'rad/s', gt=0.0, le=1e5, doc='closed-loop bandwidth of the current PIs'))
    e_freeze: float = dataclasses.field(default=8.0, metadata=spec(
        'A', gt=0.0, le=100.0, source='Persson (3.28)', doc='integrate only if |e| <= this'))
    hold_current: float = dataclasses.field(default=1.5, metadata=spec(
        'A', ge=0.0, le=100.0, source='Persson (6.46)', doc='d-axis locking current'))
    hold_window: float = dataclasses.field(default=2e-3, metadata=spec(
        'm', ge=0.0, le=1.0, doc='|r - x| below which the locking rule (6.46) is active'))
    feedback: str = dataclasses.field(default='estimate', metadata=spec(
        choices=('estimate', 'encoder', 'sensor'),
        doc='sensorless (EKF), the encoder read directly (L-S1), or the estimator\'s '
            'processed position sensor (position_sensor: encoder, MRPS, MRPS + LRHC; Zhou)'))
    load_feedforward: bool = dataclasses.field(default=False, metadata=spec(
        doc='beyond the thesis: add the EKF load estimate to the force reference, '
            'i_q_ref += F_L / (3/2 K_m); the LQ alone leaves F_L / (3/2 K_m K_r) static error'))
    design: str = dataclasses.field(default='lq_position', metadata=spec(
        choices=('lq_position', 'pi_speed', 'pid_position'),
        source='Persson §6.5.2 / §7.5, Zhou §2.4',
        doc='LQ position loop (the linear motor), the HSM speed PI cascade, or Zhou\'s PID '
            'designs (i)-(iv); the reference is a position (m or rad) or a speed (m/s or rad/s)'))
    speed: SpeedPiConfig = SpeedPiConfig()
    pid: PidPositionConfig = PidPositionConfig()
    field_hold: FieldHoldConfig = FieldHoldConfig()
    microstep: MicrostepConfig = MicrostepConfig()

    def __post_init__(self) -> None:
        check_fields(self)
        hold = self.field_hold
        if hold.enabled and self.design != 'lq_position':
            raise ConfigError(f'field_hold needs design = lq_position, not {self.design!r}')
        for name in ('current', 'dither_current'):
            if hold.enabled and getattr(hold, name) > self.i_max:
                raise ConfigError(f'field_hold.{name} = {getattr(hold, name)} A must be <= '
                                  f'i_max = {self.i_max} A')
        step = self.microstep
        if step.enabled and self.design != 'pi_speed':
            raise ConfigError(f'microstep needs design = pi_speed (the stepper), not '
                              f'{self.design!r}')
        if step.enabled and step.current > self.i_max:
            raise ConfigError(f'microstep.current = {step.current} A must be <= i_max = '
                              f'{self.i_max} A')
        if self.hold_current > self.i_max:
            raise ConfigError(f'hold_current = {self.hold_current} A must be <= i_max = '
                              f'{self.i_max} A')


class PositionController:
    """
    LQ position + PI current control, Persson (6.41)-(6.47), one ``step`` per sample.

    Parameters
    ----------
    model : MotorParams
        The controller's model of the motor (may differ from the plant: Table 6.2 sweeps).
    cfg : ControllerConfig
    T_s : float
        Sampling period the controller assumes (s).
    u_max : float
        Largest |u_alpha_beta| the inverter can apply (V).

    """

    def __init__(self, model: MotorParams, cfg: ControllerConfig, T_s: float,
                 u_max: float) -> None:
        self.model = model
        self.cfg = cfg
        self.u_max = u_max
        A, B, M = position_plant(model)
        K_q, self.K_r = lq_gains(A, B, M, [[cfg.Q1[0], 0.0], [0.0, cfg.Q1[1]]], [[cfg.Q2]])
        self.K_q = (float(K_q[0]), float(K_q[1]))
        w = cfg.current_bandwidth
        self.pi_d = PiController(model.L * w, model.R * w, T_s, cfg.e_freeze)
        self.pi_q = PiController(model.L * w, model.R * w, T_s, cfg.e_freeze)
        self._saturated = False

    def retune(self, L: float) -> None:
        """
        Current loops for a measured inductance L (H): K_P = L w, Persson (3.25). K_I = R w
        stays: the integrator takes up R's error, while L sets the loop's gain.
        """
        self.model = dataclasses.replace(self.model, L=L)
        self.pi_d.K_P = self.pi_q.K_P = L * self.cfg.current_bandwidth

    def describe(self) -> str:
        """One line on the design, for the node's ready message."""
        return f'LQ position loop, K_q = [{self.K_q[0]:.1f}, {self.K_q[1]:.1f}]'

    def reset(self) -> None:
        """Clear the integrators (after a fault or before enabling)."""
        self.pi_d.reset()
        self.pi_q.reset()
        self._saturated = False

    def force_reference(self, v_p: float, x_p: float, x_ref: float, load: float = 0.0) -> float:
        """The i_q reference (A) of Persson (6.47), with the load feed-forward, saturated."""
        mp, cfg = self.model, self.cfg
        # Persson (6.47): i_q_ref = -K_q [v, x] + K_r r, saturated at the current limit
        i_q_ref = -self.K_q[0] * v_p - self.K_q[1] * x_p + self.K_r * x_ref
        if cfg.load_feedforward:
            # Persson (6.21): m dv/dt = 3/2 K_m i_q - K_f v - F_L; cancel F_L
            i_q_ref += load / mp.force_constant
        return min(max(i_q_ref, -cfg.i_max), cfg.i_max)

    def step(self, i_ab: tuple, theta_e: float, v_p: float, x_p: float,
             x_ref: float, load: float = 0.0) -> ControlOutput:
        """
        Return the voltage command for measured currents and the (estimated) state; ``load``
        is the estimated load force F_L (N), used with ``load_feedforward``.
        """
        cfg = self.cfg
        i_d, i_q = park(i_ab[0], i_ab[1], theta_e)
        i_q_ref = self.force_reference(v_p, x_p, x_ref, load)
        # Persson (6.46), with |i_q| (erratum): lock the glider near the target
        i_d_ref = 0.0
        if abs(x_ref - x_p) < cfg.hold_window:
            i_d_ref = max(0.0, cfg.hold_current - abs(i_q))
        return self._current_loop(i_d, i_q, theta_e, v_p, i_d_ref, i_q_ref)

    def hold(self, i_ab: tuple, theta: float, i_d_ref: float, i_q_ref: float) -> ControlOutput:
        """The current loops alone on a frame frozen at ``theta`` (field_hold): at rest."""
        i_d, i_q = park(i_ab[0], i_ab[1], theta)
        return self._current_loop(i_d, i_q, theta, 0.0, i_d_ref, i_q_ref)

    def _current_loop(self, i_d: float, i_q: float, theta_e: float, v_p: float,
                      i_d_ref: float, i_q_ref: float) -> ControlOutput:
        mp = self.model
        w_L = mp.L * mp.p * v_p
        # Persson (6.41): u_d = F_d(i_d_ref - i_d) - L p v i_q
        u_d = self.pi_d.output(i_d_ref - i_d, self._saturated) - w_L * i_q
        # Persson (6.42) without its spurious minus (erratum): + L p v i_d + K_m v
        u_q = self.pi_q.output(i_q_ref - i_q, self._saturated) + w_L * i_d + mp.K_m * v_p
        u_a, u_b = inverse_park(u_d, u_q, theta_e)
        u_a, u_b, self._saturated = limit_voltage(u_a, u_b, self.u_max, mp.phases)
        return ControlOutput((u_a, u_b), i_d, i_q, i_d_ref, i_q_ref, u_d, u_q)
