"""
Linear ironless PMSM (ETEL ILD 06-030) in the stator frame, Persson (6.3)-(6.9).

States x = [i_alpha, i_beta, v_p, x_p]; inputs u = [u_alpha, u_beta]; the external load
force F_L enters as in Persson (6.21): m dv/dt = F_em - K_f v - F_L. The mutual inductance
is zero (Persson §6.3.1), so the 3-phase model (6.3) reduces exactly to (6.9) with the
amplitude-invariant Clarke transform; hence the force constant 3/2 K_m. It is the shared
stator-frame model (``motors.stator_frame``) with k_F = 3/2, J = m and no detent.
"""

import dataclasses
import functools

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors.stator_frame import MotorParams, StatorFrameMotor

__all__ = ['LinearPmsmParams', 'LinearPmsm']


@dataclasses.dataclass(frozen=True)
class LinearPmsmParams(MotorParams):
    """
    Physical data of a linear ironless PMSM; defaults are Persson Table 6.1.

    Travel limits are the mechanical end stops of the axis; the thesis's strokes use
    30-140 mm, so 0-200 mm is assumed (not given in the thesis).
    """

    phases = 3
    position_unit = 'm'
    force_factor = 1.5        # Persson (6.9): 3/2 K_m, amplitude-invariant Clarke

    kind: str = dataclasses.field(default='linear_pmsm', metadata=spec(
        choices=('linear_pmsm',), doc='the motor model (motors.MOTOR_KINDS)'))
    name: str = 'ETEL ILD 06-030'
    R: float = dataclasses.field(default=4.43, metadata=spec(
        'ohm', gt=0.0, le=1e3, source='Persson Table 6.1', doc='phase resistance'))
    L: float = dataclasses.field(default=1.0e-3, metadata=spec(
        'H', gt=0.0, le=1.0, source='Persson Table 6.1', doc='phase inductance'))
    K_m: float = dataclasses.field(default=7.82, metadata=spec(
        'V s/m', gt=0.0, le=1e3, source='Persson Table 6.1', doc='back-EMF constant'))
    K_f: float = dataclasses.field(default=2.94, metadata=spec(
        'N s/m', ge=0.0, le=1e4, source='Persson Table 6.1', doc='viscous friction'))
    m: float = dataclasses.field(default=0.768, metadata=spec(
        'kg', gt=0.0, le=1e4, source='Persson Table 6.1', doc='moving mass'))
    pole_period: float = dataclasses.field(default=0.032, metadata=spec(
        'm', gt=0.0, le=10.0, source='Persson §6.2', doc='electrical period (2 pole pitches)'))
    x_min: float = dataclasses.field(default=0.0, metadata=spec(
        'm', ge=-100.0, le=100.0, source='assumed', doc='lower end stop'))
    x_max: float = dataclasses.field(default=0.2, metadata=spec(
        'm', ge=-100.0, le=100.0, source='assumed', doc='upper end stop'))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.x_max <= self.x_min:
            raise ConfigError(f'x_max = {self.x_max} m must be > x_min = {self.x_min} m')

    @functools.cached_property
    def inertia(self) -> float:
        """The moving mass m (kg)."""
        return self.m


class LinearPmsm(StatorFrameMotor):
    """Persson (6.9) as the plant's motor, with the axis end stops (inelastic)."""
