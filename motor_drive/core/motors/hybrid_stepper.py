"""
Hybrid stepper motor (Sonceboz 6600-20) in the stator frame, Persson (7.1)-(7.5).

Two orthogonal windings a, b (no Clarke transform), 50 pole pairs, theta_e = 50 theta_m,
torque K_m i_q with no 3/2 (two phases, e = K_m Omega), and the cogging torque
K_C sin(4 theta_e + phi) of (7.3). It is the shared stator-frame model
(``motors.stator_frame``) with k_F = 1, J and the cogging as its detent term. Position is
the rotor angle theta_m (rad), speed Omega (rad/s).
"""

import dataclasses
import functools
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.motors.stator_frame import MotorParams, StatorFrameMotor

__all__ = ['HybridStepperParams', 'HybridStepper', 'COGGING_HARMONIC']

COGGING_HARMONIC = 4      # Persson (7.3): sin(4 theta_e + phi), four detents per period


@dataclasses.dataclass(frozen=True)
class HybridStepperParams(MotorParams):
    """Physical data of a 2-phase hybrid stepper; defaults are Persson Table 7.1 (p. 164)."""

    phases = 2
    position_unit = 'rad'
    force_factor = 1.0        # Persson (7.3): torque K_m i_q, two phases
    inertia_field = 'J'

    kind: str = dataclasses.field(default='hybrid_stepper', metadata=spec(
        choices=('hybrid_stepper',), doc='the motor model (motors.MOTOR_KINDS)'))
    name: str = 'Sonceboz 6600-20'
    R: float = dataclasses.field(default=0.50, metadata=spec(
        'ohm', gt=0.0, le=1e3, source='Persson Table 7.1', doc='phase resistance'))
    L: float = dataclasses.field(default=1.26e-3, metadata=spec(
        'H', gt=0.0, le=1.0, source='Persson Table 7.1', doc='phase inductance'))
    K_m: float = dataclasses.field(default=0.099, metadata=spec(
        'V s/rad', gt=0.0, le=100.0, source='Persson Table 7.1',
        doc='back-EMF constant (= torque constant, N m/A)'))
    K_f: float = dataclasses.field(default=32e-5, metadata=spec(
        'N m s/rad', ge=0.0, le=10.0, source='Persson Table 7.1 (printed Ns/rad)',
        doc='viscous friction'))
    K_C: float = dataclasses.field(default=0.035, metadata=spec(
        'N m', ge=0.0, le=100.0, source='Persson Table 7.1', doc='cogging torque amplitude'))
    cogging_phase: float = dataclasses.field(default=0.0, metadata=spec(
        'rad', ge=-math.pi, le=math.pi, source='not given (digest §10.19): 0 assumed',
        doc='phi of the cogging term sin(4 theta_e + phi)'))
    J: float = dataclasses.field(default=3.0e-5, metadata=spec(
        'kg m^2', gt=0.0, le=10.0, source='Persson Table 7.1 (configuration not stated)',
        doc='rotor inertia with its load'))
    pole_pairs: int = dataclasses.field(default=50, metadata=spec(
        '', ge=1, le=1000, source='Persson §7.2 (200 steps/rev)', doc='rotor pole pairs'))

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def pole_period(self) -> float:
        """Rotor angle of one electrical period, 2 pi / pole pairs (rad)."""
        return 2.0 * math.pi / self.pole_pairs

    @functools.cached_property
    def p(self) -> float:
        """theta_e = 50 theta_m, Persson (7.4)."""
        return float(self.pole_pairs)

    @functools.cached_property
    def inertia(self) -> float:
        return self.J

    @functools.cached_property
    def detent(self) -> tuple:
        return (self.K_C, COGGING_HARMONIC, self.cogging_phase)

    # a rotary motor has no end stops
    x_min = -math.inf
    x_max = math.inf


class HybridStepper(StatorFrameMotor):
    """Persson (7.1)-(7.5) as the plant's motor (the plant adds the HSM's extra effects)."""
