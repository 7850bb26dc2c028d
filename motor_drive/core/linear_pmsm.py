"""
Linear ironless PMSM (ETEL ILD 06-030) in the stator frame, Persson (6.3)-(6.9).

States x = [i_alpha, i_beta, v_p, x_p]; inputs u = [u_alpha, u_beta]; the external load
force F_L enters as in Persson (6.21): m dv/dt = F_em - K_f v - F_L. The mutual inductance
is zero (Persson §6.3.1), so the 3-phase model (6.3) reduces exactly to (6.9) with the
amplitude-invariant Clarke transform; hence the force constant 3/2 K_m.
"""

import copy
import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.motor_model import MotorModel

__all__ = ['LinearPmsmParams', 'derivatives', 'LinearPmsm']


@dataclasses.dataclass(frozen=True)
class LinearPmsmParams:
    """
    Physical data of a linear ironless PMSM; defaults are Persson Table 6.1.

    Travel limits are the mechanical end stops of the axis; the thesis's strokes use
    30-140 mm, so 0-200 mm is assumed (not given in the thesis).
    """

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

    @property
    def p(self) -> float:
        """Electrical angle per metre, theta_e = p x_p (rad/m), Persson §6.3."""
        return 2.0 * math.pi / self.pole_period

    @property
    def force_constant(self) -> float:
        """Force per q-axis ampere, 3/2 K_m (N/A), Persson (6.9)/(6.10)."""
        return 1.5 * self.K_m

    def scaled(self, **factors: float) -> 'LinearPmsmParams':
        """Return a copy with named parameters multiplied by factors (model mismatch)."""
        return dataclasses.replace(self, **{k: getattr(self, k) * v for k, v in factors.items()})


def derivatives(i_alpha: float, i_beta: float, v_p: float, x_p: float, u_alpha: float,
                u_beta: float, F_L: float, mp: LinearPmsmParams) -> tuple:
    """Return dx/dt of Persson (6.9) with the load force of (6.21)."""
    theta = mp.p * x_p
    s = math.sin(theta)
    c = math.cos(theta)
    L = mp.L
    di_alpha = (u_alpha - mp.R * i_alpha + mp.K_m * v_p * s) / L
    di_beta = (u_beta - mp.R * i_beta - mp.K_m * v_p * c) / L
    # Persson (6.9): force = 3/2 K_m (i_beta cos - i_alpha sin), the amplitude-invariant 3/2.
    dv_p = (1.5 * mp.K_m * (i_beta * c - i_alpha * s) - mp.K_f * v_p - F_L) / mp.m
    return di_alpha, di_beta, dv_p, v_p


class LinearPmsm(MotorModel):
    """Persson (6.9) as a MotorModel, with the axis end stops (inelastic)."""

    def __init__(self, params: LinearPmsmParams) -> None:
        self.params = params

    def derivatives(self, x, u_ab, load):
        return derivatives(x[0], x[1], x[2], x[3], u_ab[0], u_ab[1], load, self.params)

    def theta_e(self, position):
        return self.params.p * position

    def set_resistance(self, R: float) -> None:
        # once per sample under the thermal model: a copy with R set, not dataclasses.replace,
        # whose re-validation costs 20 us; R > 0 holds by construction (R_ref (1 + a dT))
        params = copy.copy(self.params)
        object.__setattr__(params, 'R', R)
        self.params = params

    def clamp(self, x):
        if x[3] < self.params.x_min:
            x[3] = self.params.x_min
            x[2] = max(x[2], 0.0)
        elif x[3] > self.params.x_max:
            x[3] = self.params.x_max
            x[2] = min(x[2], 0.0)
