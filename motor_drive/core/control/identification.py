"""
Power-on identification at rest: a staircase of d-axis currents, then optionally a slow turn
of its frame (beyond the thesis; issue 8).

Drives commission their own bridge: dead time and device drops lose a voltage that follows
each current's sign, not its size, so the EKF's model of it (``ekf.inverter_drop``) is only
as good as the datasheet. On the ETEL motor a bridge 0.1 V per leg worse than the drive
assumes already reads as a speed of 17 mm/s at a stall (the error on the q axis / K_m), and
the held step against a spring loses the angle (README "Robustness"). At rest, d-axis
currents of several sizes give no force and no EMF, and they set R i (linear in the
current) apart from the bridge loss (saturated beyond a few fade currents): the estimator
fits both to these steps (``estimation.bridge_fit``), and the EKF's resistance state may
then walk as slowly as a winding heats.

The turn: current sensors whose gains differ by a percent make the winding look anisotropic
(u = R G^-1 i_measured), and at rest the q part of that error reads as a speed (10 mm/s at
1.2 A on the ETEL motor: the glider slid 2.9 mm off a held target, README). One angle
cannot tell it apart from R; the d-axis voltage over a quarter turn of the field can
(``estimation.bridge_fit.fit_gains``). The field drags the rotor along as a stepper's does,
out and back on a raised-cosine profile: in the field of 2 A the ETEL glider is a spring of
4.6 kN/m that rings at 12 Hz with 3 % damping, so the turn starts and stops smoothly.
"""

import dataclasses
import math

__all__ = ['IdentificationPlan', 'DAxisStaircase']


@dataclasses.dataclass(frozen=True)
class IdentificationPlan:
    """The samples of the identification: ``levels`` in equal steps, then the frame's turn."""

    levels: tuple = ()
    staircase_samples: int = 0
    sweep: float = 0.0          # rad el the frame turns (and back)
    sweep_samples: int = 0
    sweep_current: float = 0.0  # A on the d axis while it turns (0: the last level)
    inductance_tolerance: float = 0.2   # the fitted L replaces the model's beyond this

    @property
    def n_samples(self) -> int:
        """Every sample of the identification (0: none)."""
        return self.staircase_samples + self.sweep_samples if self.staircase_samples else 0

    def level(self, j: int) -> float:
        """The d-axis current reference of sample j (A)."""
        if j < self.staircase_samples:
            return self.levels[j * len(self.levels) // self.staircase_samples]
        return self.sweep_current or self.levels[-1]

    def turn(self, j: int) -> float:
        """
        The frame's angle at sample j from where it began (rad el): out to ``sweep`` and
        back on one raised-cosine period, so that the field leaves the rotor where the
        staircase held it, and a rotor that lags the field under a load moves through each
        angle once each way (the EMF's d part, v sin(lag), cancels).
        """
        if j < self.staircase_samples or not self.sweep_samples:
            return 0.0
        s = min(1.0, (j - self.staircase_samples + 1) / self.sweep_samples)
        return 0.5 * self.sweep * (1.0 - math.cos(2.0 * math.pi * s))


class DAxisStaircase:
    """The d-axis current reference and frame of each identification sample."""

    def __init__(self, plan: IdentificationPlan) -> None:
        self.plan = plan
        self.count = 0
        self.position = self.theta = None    # m, rad: the estimate where it began

    @property
    def active(self) -> bool:
        """True until every sample has run."""
        return self.count < self.plan.n_samples

    def step(self, x_p: float, theta: float) -> tuple:
        """Return this sample's (i_d reference A, frame angle rad); the first fixes the frame."""
        if self.position is None:
            self.position, self.theta = x_p, theta
        j = self.count
        self.count += 1
        return self.plan.level(j), self.theta + self.plan.turn(j)
