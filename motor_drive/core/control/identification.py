"""
Power-on identification at rest: a staircase of d-axis currents (beyond the thesis; issue 8).

Drives commission their own bridge: dead time and device drops lose a voltage that follows
each current's sign, not its size, so the EKF's model of it (``ekf.inverter_drop``) is only
as good as the datasheet. On the ETEL motor a bridge 0.1 V per leg worse than the drive
assumes already reads as a speed of 17 mm/s at a stall (the error on the q axis / K_m), and
the held step against a spring loses the angle (README "Robustness"). At rest, d-axis
currents of several sizes give no force and no EMF, and they set R i (linear in the
current) apart from the bridge loss (saturated beyond a few fade currents): the estimator
fits both to these steps (``estimation.bridge_fit``), and the EKF's resistance state may
then walk as slowly as a winding heats.
"""

__all__ = ['DAxisStaircase']


class DAxisStaircase:
    """The d-axis current reference of each identification sample, ``levels`` in equal steps."""

    def __init__(self, levels: tuple, n_samples: int) -> None:
        self.levels = tuple(levels)
        self.n_samples = n_samples
        self.count = 0
        self.position = self.theta = None    # m, rad: the estimate where it began

    @property
    def active(self) -> bool:
        """True until every step has run."""
        return self.count < self.n_samples

    def step(self, x_p: float, theta: float) -> float:
        """Return this sample's i_d reference (A); the first call fixes the frame."""
        if self.position is None:
            self.position, self.theta = x_p, theta
        level = self.levels[self.count * len(self.levels) // self.n_samples]
        self.count += 1
        return level
