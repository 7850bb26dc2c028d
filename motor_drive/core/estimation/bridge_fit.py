"""
The drive's own bridge and winding resistance from the d-axis staircase at rest (issue 8).

At rest, with the current settled on each step of ``control.identification``'s staircase,
the voltage balance has no EMF and no L di/dt: u_cmd = R i - U s(i), where s(i) is the
alpha-beta loss of the bridge per volt of per-leg drop (``inverter.inverter_voltage_error``:
against each phase current's sign, faded near zero). R i grows with the current, U s(i) does
not, so the steps' mean voltages and currents give R and U by linear least squares, and the
fade current of s (how the loss fades near zero current) by a search around it. Taken
on the settled second half of each step (L/R = 0.23 ms on the ETEL motor, steps of 20 ms).

Persson's EKF could in principle learn both as states, but its measurement covariance
(R2 = 100 A^2, (6.24)) makes each sample nearly worthless: a bridge state moved 0.05 of 0.2 V
in 0.2 s. The least-squares fit has the same data and no such prior.
"""

import math

import numpy as np
from scipy.optimize import minimize_scalar

from motor_drive.core.inverter import inverter_voltage_error, phase_currents

__all__ = ['BridgeFit', 'fit_bridge', 'fit_linear']


def fit_linear(i_ab: np.ndarray, u_ab: np.ndarray, theta: float, fade: float,
               phases: int) -> tuple:
    """
    Return (R ohm, U V per leg, rms residual V) fitting u = R i - U s(i) on the d axis at
    ``theta`` to mean currents ``i_ab`` and mean commanded voltages ``u_ab`` (one row per
    step, alpha and beta). On the d axis only: a creep of the glider (the lock is weak at
    the low steps) adds its EMF on the q axis, and so does nothing to the fit.
    """
    d = np.array([np.cos(theta), np.sin(theta)])
    s = np.array([inverter_voltage_error(phase_currents(a, b, phases), 1.0, fade)
                  for a, b in i_ab])
    A = np.column_stack([i_ab @ d, -(s @ d)])
    y = u_ab @ d
    (R, U), *_ = np.linalg.lstsq(A, y, rcond=None)
    residual = float(np.sqrt(np.mean((A @ (R, U) - y) ** 2)))
    return float(R), float(U), residual


def fit_bridge(i_ab: np.ndarray, u_ab: np.ndarray, theta: float, phases: int,
               fade_range: tuple = (0.005, 1.0)) -> tuple:
    """
    Return (R ohm, U V per leg, fade A, rms residual V): R and U linear for each fade, the
    fade by a bounded search on the residual (scipy.optimize.minimize_scalar, in log scale).
    The steps below a few fade currents are what tell it; above, every phase is saturated.
    """
    def residual(log_fade: float) -> float:
        return fit_linear(i_ab, u_ab, theta, math.exp(log_fade), phases)[2]

    lo, hi = (math.log(f) for f in fade_range)
    best = minimize_scalar(residual, bounds=(lo, hi), method='bounded',
                           options={'xatol': 1e-3})
    fade = math.exp(best.x)
    R, U, res = fit_linear(i_ab, u_ab, theta, fade, phases)
    return R, U, fade, res


class BridgeFit:
    """The staircase's samples (``n_levels`` equal steps in ``n_samples``), fitted at the end."""

    def __init__(self, n_levels: int, n_samples: int, phases: int) -> None:
        self.n_levels, self.n_samples = n_levels, n_samples
        self.phases = phases
        self.count = 0
        self._i = np.zeros((n_levels, 2))
        self._u = np.zeros((n_levels, 2))
        self._n = np.zeros(n_levels)
        self.result = None          # (R, U, fade, residual) once fitted

    @property
    def collecting(self) -> bool:
        return self.count < self.n_samples

    def add(self, i_ab: tuple, u_ab: tuple, theta: float) -> None:
        """
        One staircase sample: its measured currents, the voltage commanded over it and the
        staircase's d-axis angle (rad).
        """
        j, within = divmod(self.count * self.n_levels, self.n_samples)
        if 2 * within >= self.n_samples:           # the settled second half of the step
            self._i[j] += i_ab
            self._u[j] += u_ab
            self._n[j] += 1
        self.count += 1
        if not self.collecting:
            n = self._n[:, None]
            self.result = fit_bridge(self._i / n, self._u / n, theta, self.phases)
