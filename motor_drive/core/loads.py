"""External load force on the axis: constant, position spring (L-E3), viscous, Coulomb."""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec

__all__ = ['LoadConfig']


@dataclasses.dataclass(frozen=True)
class LoadConfig:
    """
    Load force F_L opposing +x, with the sign of Persson (6.21): m dv/dt = F_em - K_f v - F_L.

    F_L = constant + spring_F0 + spring_k (x - spring_x0) + viscous v + coulomb sign(v).
    The L-E3 spring (Persson §6.7.3, Fig. 6.32) always pulls towards -x with 7-17 N over
    30-80 mm: spring_F0 = 7 N, spring_k = 200 N/m, spring_x0 = 0.03 m (digest's law).
    Coulomb friction uses tanh(v / coulomb_v_eps) so the integrator sees a smooth force.
    """

    constant: float = dataclasses.field(default=0.0, metadata=spec('N', ge=-1e4, le=1e4))
    spring_F0: float = dataclasses.field(default=0.0, metadata=spec('N', ge=-1e4, le=1e4))
    spring_k: float = dataclasses.field(default=0.0, metadata=spec('N/m', ge=-1e6, le=1e6))
    spring_x0: float = dataclasses.field(default=0.0, metadata=spec('m', ge=-100.0, le=100.0))
    viscous: float = dataclasses.field(default=0.0, metadata=spec('N s/m', ge=0.0, le=1e4))
    coulomb: float = dataclasses.field(default=0.0, metadata=spec('N', ge=0.0, le=1e4))
    coulomb_v_eps: float = dataclasses.field(default=1e-3, metadata=spec('m/s', gt=0.0, le=1.0))

    def __post_init__(self) -> None:
        check_fields(self)

    def force(self, x_p: float, v_p: float) -> float:
        """Return F_L (N) at position x_p (m) and speed v_p (m/s)."""
        f = self.constant + self.viscous * v_p
        if self.spring_F0 or self.spring_k:
            f += self.spring_F0 + self.spring_k * (x_p - self.spring_x0)
        if self.coulomb:
            f += self.coulomb * math.tanh(v_p / self.coulomb_v_eps)
        return f
