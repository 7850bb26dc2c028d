"""
Lock monitor of the sensorless estimator: a lost lock is declared, never hidden.

The EKF cannot tell that it converged to a wrong pole pair (Persson (4.50)), but a wrong
angle shows as persistent current innovations, an impossible speed, or a position outside
the travel. Once declared, the loss is latched until the estimator is re-initialised.

At speed the innovation is also weighed against the speed (beyond the thesis, issue 8): in
the one-step current prediction of (6.9), an angle error delta with the speed right puts
the EMF off by 2 sin(delta/2) K_m |v|, which the currents show as T_s / L of it. A large
innovation that is smaller than an angle error of ``angle_bound`` makes at this speed (a
model error, an upset the EKF recovers from) is not a loss.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec

__all__ = ['LockMonitorConfig', 'LockMonitor']


@dataclasses.dataclass(frozen=True)
class LockMonitorConfig:
    """
    Thresholds of the lock monitor and of the observability flag (Persson §4.10).

    innovation_max: in L-E2 the filtered innovation peaks at 0.08 A rms when locked and at
    0.31-0.35 A under drive-model errors that still move correctly (K_m, m, L, R off by
    10-80 %); runs that lose the angle (wrong start by 6-16 mm, R off by 20 %) reach
    0.6-2.5 A. 0.5 A separates the two.
    """

    innovation_max: float = dataclasses.field(default=0.5, metadata=spec(
        'A', gt=0.0, le=100.0, doc='limit of the filtered innovation magnitude'))
    innovation_samples: int = dataclasses.field(default=250, metadata=spec(
        'samples', ge=1, le=10 ** 6, doc='time constant of the innovation filter'))
    v_max: float = dataclasses.field(default=4.0, metadata=spec(
        'm/s', gt=0.0, le=1e3, doc='speed estimate beyond this is not physical'))
    travel_margin: float = dataclasses.field(default=0.01, metadata=spec(
        'm', ge=0.0, le=100.0, doc='position estimate may exceed the travel by this'))
    observable_speed: float = dataclasses.field(default=0.02, metadata=spec(
        'm/s', ge=0.0, le=100.0, doc='below this |v| the EMF carries no position (4.49)'))
    angle_bound: float = dataclasses.field(default=74.0, metadata=spec(
        'deg el', gt=0.0, le=180.0, doc='at speed, an innovation above innovation_max is a '
        'loss only if it exceeds what an angle error this large makes, 2 sin(angle/2) T_s '
        'K_m |v| / L: 90 deg el less a margin for the speed estimate, which a loss pulls '
        'down as well (90 declared the exact model\'s +180 deg el upset 1.3 ms late)'))
    angle_bound_speed: float = dataclasses.field(default=0.0, metadata=spec(
        'm/s', ge=0.0, le=1e4, doc='the speed (rms over innovation_samples) from which '
        'angle_bound applies; below it the EMF is not above the bridge\'s voltage error. '
        '0: never, innovation_max alone'))

    def __post_init__(self) -> None:
        check_fields(self)


class LockMonitor:
    """Filter the innovation and check speed/travel plausibility once per sample."""

    def __init__(self, cfg: LockMonitorConfig, x_min: float, x_max: float) -> None:
        self.cfg = cfg
        self.x_min = x_min - cfg.travel_margin
        self.x_max = x_max + cfg.travel_margin
        self.travel_check = True      # off while homing: the pole pair is not known yet
        self.reset()

    def reset(self) -> None:
        """Forget the history (after re-initialisation)."""
        self.innovation_rms = 0.0
        self.speed_rms = 0.0
        self._ms = 0.0
        self._v2 = 0.0
        self.fault = ''

    @property
    def locked(self) -> bool:
        """True while no loss of lock has been declared."""
        return not self.fault

    def observable(self, v_p: float) -> bool:
        """Return whether the speed carries position information (Persson §4.10)."""
        return abs(v_p) >= self.cfg.observable_speed

    def check(self, innovation: tuple, v_p: float, x_p: float,
              per_speed: float = 0.0) -> str:
        """
        Update with one sample; return the (latched) fault text, empty while locked.
        ``per_speed`` (A per unit of speed) is T_s K_m / L of the EKF's model: the current
        innovation an EMF error of one unit of speed makes (0: the innovation alone).
        """
        a = 1.0 / self.cfg.innovation_samples
        self._ms += a * (innovation[0] ** 2 + innovation[1] ** 2 - self._ms)
        self._v2 += a * (v_p * v_p - self._v2)
        self.innovation_rms = math.sqrt(self._ms)
        self.speed_rms = math.sqrt(self._v2)
        if self.fault:
            return self.fault
        bound = self._angle_bound(per_speed)
        if not all(math.isfinite(v) for v in (*innovation, v_p, x_p)):
            self.fault = 'estimate is not finite'
        elif self.innovation_rms > max(self.cfg.innovation_max, bound):
            at_speed = (f' and > {bound:.2f} A, a {self.cfg.angle_bound:g} deg el error at '
                        f'{self.speed_rms:.2f} m/s rms' if bound else '')
            self.fault = (f'current innovation {self.innovation_rms:.2f} A rms > '
                          f'{self.cfg.innovation_max} A{at_speed}: angle estimate '
                          'inconsistent')
        elif abs(v_p) > self.cfg.v_max:
            self.fault = f'speed estimate {v_p:.2f} m/s beyond {self.cfg.v_max} m/s'
        elif self.travel_check and not self.x_min <= x_p <= self.x_max:
            self.fault = f'position estimate {x_p * 1e3:.1f} mm outside the travel'
        return self.fault

    def _angle_bound(self, per_speed: float) -> float:
        """The innovation (A rms) that an angle error of angle_bound makes at this speed."""
        cfg = self.cfg
        if not cfg.angle_bound_speed or self.speed_rms < cfg.angle_bound_speed:
            return 0.0
        return 2.0 * math.sin(math.radians(cfg.angle_bound) / 2) * per_speed * self.speed_rms
