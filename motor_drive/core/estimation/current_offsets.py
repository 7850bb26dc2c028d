"""
Power-on calibration of the current sensors' offsets (beyond the thesis; issue 8).

A drive measures what its current ADCs read with the bridge off and the motor at rest (the
current is then zero) and subtracts that from every later reading. Persson's EKF has no
offset state: an offset c of the phase sensors is a stator-fixed error R c in the voltage
balance, and at a stall, where the EMF carries only the speed, the part of it on the q-axis
reads as a speed of R c_q / K_m. With R 1.4 x Table 6.1 and the real-motor profile's 10-20 mA
that creep lost the angle while homing on the end stop: README "Robustness".

``CurrentOffsets.correct(meas)`` takes the first ``n_samples`` readings (the controller holds
the output off for them) and returns every later one less their mean; once the power-on
identification has fitted the sensors' gain error (``bridge_fit``), also times its
``correction``.
"""

import dataclasses

from motor_drive.core.inverter import phase_currents, stator_currents
from motor_drive.core.plant import MeasurementSample

__all__ = ['CurrentOffsets']


class CurrentOffsets:
    """The mean of the first ``n_samples`` phase-current readings, subtracted from the rest."""

    def __init__(self, n_samples: int) -> None:
        self.n_samples = n_samples
        self.count = 0
        self._sums = None
        self.offset = None          # A per phase, once calibrated
        self.correction = None      # ((c_aa, c_ab), (c_ba, c_bb)): the gain error undone

    @property
    def calibrating(self) -> bool:
        """True while the readings are being averaged (the output must stay off)."""
        return self.count < self.n_samples

    def correct(self, meas: MeasurementSample) -> MeasurementSample:
        """Return ``meas`` less the offsets (and the gain error); unchanged while calibrating."""
        if self.calibrating:
            self._accumulate(meas.i_abc)
            return meas
        if self.offset is None and self.correction is None:
            return meas
        i_abc = tuple(i - o for i, o in zip(meas.i_abc, self.offset or (0.0,) * 3))
        i_ab = stator_currents(i_abc)
        if self.correction is not None:
            (c00, c01), (c10, c11) = self.correction
            i_ab = (c00 * i_ab[0] + c01 * i_ab[1], c10 * i_ab[0] + c11 * i_ab[1])
            i_abc = phase_currents(*i_ab, len(i_abc))
        return dataclasses.replace(meas, i_abc=i_abc, i_ab=i_ab)

    def _accumulate(self, i_abc: tuple) -> None:
        self._sums = i_abc if self._sums is None else tuple(
            s + i for s, i in zip(self._sums, i_abc))
        self.count += 1
        if self.count == self.n_samples:
            self.offset = tuple(s / self.n_samples for s in self._sums)
