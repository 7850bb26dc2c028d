"""
The rotor angle from the back-EMF, Zhou 2018 (3.7)-(3.8), digest §1.6 and §8.3.

    e = u - R i - L di/dt (stator frame),   theta_e = atan2(-e_a, e_b)  (both signs flipped
    when turning backwards),   theta = (theta_e + 2 pi n) / N

with the drive's model R, L, the voltage held over the last sample and the mean and the
difference of the last two current samples. The electrical angle repeats N = 50 times a
turn: the period n is taken from a second, absolute sensor (the MRPS: Zhou's
"realignment", §3.4). The EMF is proportional to the speed: below ``cutoff`` the angle is
not valid (NaN).
"""

import math

from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import wrap_angle

__all__ = ['BackEmfAngle']


class BackEmfAngle:
    """``step(meas, speed, absolute)``: the mechanical angle (rad) from the EMF, or NaN."""

    def __init__(self, model: MotorParams, T_s: float, cutoff: float) -> None:
        self.model, self.T_s, self.cutoff = model, T_s, cutoff
        self.last = None            # (i_ab, u_ab) of the previous sample
        self.angle = math.nan       # the last result

    def emf(self, i_ab: tuple, i_prev: tuple, u_prev: tuple) -> tuple:
        """e over the last sample (V): u - R i_mean - L di/dt."""
        mp = self.model
        return tuple(u - mp.R * 0.5 * (i + j) - mp.L * (i - j) / self.T_s
                     for u, i, j in zip(u_prev, i_ab, i_prev))

    def step(self, meas, speed: float, absolute: float) -> float:
        """
        The angle at the middle of the last sample, advanced half a sample by ``speed``
        (rad/s, the estimate's), into the electrical period of ``absolute`` (rad).
        """
        last, self.last = self.last, (meas.i_ab, meas.u_ab)
        self.angle = math.nan
        if last is None or abs(speed) < self.cutoff or not math.isfinite(absolute):
            return math.nan
        e_a, e_b = self.emf(meas.i_ab, *last)
        sign = 1.0 if speed > 0 else -1.0
        theta_e = math.atan2(-sign * e_a, sign * e_b) + self.model.p * speed * 0.5 * self.T_s
        # the period: the one whose angle is nearest the absolute sensor's
        p = self.model.p
        self.angle = absolute + wrap_angle(theta_e - p * absolute) / p
        return self.angle
