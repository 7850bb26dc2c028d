"""
Open-loop microstepping of the hybrid stepper below its sensorless speed range (beyond the
theses; issue 8's hidden losses).

Below 30-40 rpm the back-EMF no longer carries the angle (Persson §7.7): the EKF's angle
drifts, and at 20 rpm on the real-motor profile it passes 90 deg el without the innovation
showing it. A stepper does not need the angle to turn slowly: a current vector of fixed
magnitude turned at the reference speed drags the rotor along, lagging by the load angle
asin(T / (K_m I)) (Zhou (2.1), the classical microstep drive). The drive does that below
``below`` rpm and closes the loop on the EKF again above ``below + hysteresis``; meanwhile the
estimator is told that the rotor follows the field (``DriveEstimator.follow_field``), so the
EKF is still locked at the hand-back.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec

__all__ = ['MicrostepConfig', 'Microstepper']

# rad/s per rpm (not control.speed's: it imports control.position, which imports this)
RPM = 2.0 * math.pi / 60.0


@dataclasses.dataclass(frozen=True)
class MicrostepConfig:
    """When the stepper drive turns its field open loop, and with what current."""

    enabled: bool = dataclasses.field(default=False, metadata=spec(
        doc='beyond the thesis: open-loop microstepping below the sensorless speed range'))
    below: float = dataclasses.field(default=40.0, metadata=spec(
        'rpm', gt=0.0, le=1e4, source='Persson §7.7: sensorless from 30-40 rpm',
        doc='|speed reference| and |speed estimate| below this: open loop'))
    hysteresis: float = dataclasses.field(default=10.0, metadata=spec(
        'rpm', ge=0.0, le=1e4, doc='back on the EKF above below + this'))
    current: float = dataclasses.field(default=2.0, metadata=spec(
        'A', gt=0.0, le=100.0, doc='the field current (holds K_m I of load at 90 deg el)'))
    damping: float = dataclasses.field(default=0.03, metadata=spec(
        'A/rpm', ge=0.0, le=10.0, doc='q-axis current per rpm of speed error (EKF speed): '
        'damps the rotor swinging in the well of the field'))
    angle_std: float = dataclasses.field(default=30.0, metadata=spec(
        'deg el', gt=0.0, le=90.0, doc='how well the estimator is told the rotor follows '
        'the field (the load angle)'))

    def __post_init__(self) -> None:
        check_fields(self)


class Microstepper:
    """Open loop or closed: ``step`` returns 'enter', 'leave' or ''; ``theta`` the field's angle."""

    def __init__(self, cfg: MicrostepConfig, p: float, T_s: float) -> None:
        self.cfg, self.p, self.T_s = cfg, p, T_s
        self.reset()

    def reset(self) -> None:
        self.active = False
        self.theta = math.nan

    def step(self, w_ref: float, w_hat: float, theta_hat: float) -> str:
        """Sample k's speed reference and estimated speed (rad/s), estimated angle (rad el)."""
        c = self.cfg
        if self.active:
            if abs(w_ref) > (c.below + c.hysteresis) * RPM:
                self.reset()
                return 'leave'
            self.theta += self.p * w_ref * self.T_s
            return ''
        if abs(w_ref) < c.below * RPM and abs(w_hat) < c.below * RPM:
            # once the closed loop has slowed the rotor (a field stopped under a fast rotor
            # slips poles); from the angle the EKF still has at the edge of its range
            self.active, self.theta = True, theta_hat
            return 'enter'
        return ''
