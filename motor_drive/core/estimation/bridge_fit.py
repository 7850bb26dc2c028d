"""
The drive's own bridge and winding resistance from the d-axis staircase at rest (issue 8).

At rest, with the current settled on each step of ``control.identification``'s staircase,
the voltage balance has no EMF and no L di/dt: u_cmd = R i - U s(i), where s(i) is the
alpha-beta loss of the bridge per volt of per-leg drop (``inverter.inverter_voltage_error``:
against each phase current's sign, faded near zero). R i grows with the current, U s(i) does
not, so the steps' mean voltages and currents give R and U by linear least squares, and the
fade current of s (how the loss fades near zero current) by a search around it. Taken
on the settled second half of each step (L/R = 0.23 ms on the ETEL motor, steps of 20 ms).

The steps' transients give the winding's L as well (``fit_inductance``): where the
datasheet's L is further off than the fit's tolerance, the EKF and the current loops then run
on the L of this motor. A drive model with L x 0.3 or x 4 read as a lost lock on the
real-motor profile, and below L x 0.3 the angle was lost (README "Robustness").

Persson's EKF could in principle learn both as states, but its measurement covariance
(R2 = 100 A^2, (6.24)) makes each sample nearly worthless: a bridge state moved 0.05 of 0.2 V
in 0.2 s. The least-squares fit has the same data and no such prior.

With the staircase's turn (``control.identification``), the d-axis voltage over the turn
also gives the winding as the current sensors see it, u + U s(i) = T i_measured with T a
symmetric 2 x 2 "resistance" (R G^-1 for sensor gains G): ``fit_gains``. A symmetric
winding makes T R times the identity, so T / R is the sensors' gain error, which the drive
then takes out of every reading (``current_offsets``). Only the d part of the voltage is
used: the turn moves the rotor, whose EMF is on the q axis.
"""

import math

import numpy as np
from scipy.optimize import minimize_scalar

from motor_drive.core.control.identification import IdentificationPlan
from motor_drive.core.inverter import inverter_voltage_error, phase_currents

__all__ = ['BridgeFit', 'fit_bridge', 'fit_gains', 'fit_inductance', 'fit_linear']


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


def fit_gains(i_ab: np.ndarray, u_ab: np.ndarray, age: np.ndarray, weight: np.ndarray,
              fade: float, phases: int) -> tuple:
    """
    Return (T ohm, U V per leg): the symmetric 2 x 2 T of u = T i - U s(i) at age 0, fitted
    by weighted least squares to the d parts (along each measured current) of rows
    ``i_ab``, ``u_ab`` (the staircase's step means and the turn's samples) of ``age``
    (the copper's heat since, in turns' worth: R rises with it) and ``weight`` (samples
    per row).

    The turn goes out over a quarter turn or more and back: d^T T d = (T_aa + T_bb)/2 +
    (T_aa - T_bb)/2 cos 2 phi + T_ab sin 2 phi needs three angles of 2 phi. At the turn's
    one current the bridge's loss U s is a constant like R i, so the staircase's steps keep
    the two apart here as in ``fit_linear`` (a bridge 0.04 V per leg off is 0.25 % of R at
    4 A). A winding that heats during the turn (4 A for 0.5 s warms the ETEL coil by 1 K,
    R by 0.4 %) adds R's drift, linear in the heat (the coil's thermal time constant is
    minutes): a last column, zero at age 0, so that T is the winding's as the drive goes
    on. Out and back, the angle is even about the middle of the turn and the drift odd:
    the two do not mix.
    """
    s = np.array([inverter_voltage_error(phase_currents(a, b, phases), 1.0, fade)
                  for a, b in i_ab])
    size = np.linalg.norm(i_ab, axis=1)
    d = i_ab / size[:, None]
    A = np.column_stack([d[:, 0] * i_ab[:, 0], d[:, 0] * i_ab[:, 1] + d[:, 1] * i_ab[:, 0],
                         d[:, 1] * i_ab[:, 1], -np.sum(d * s, axis=1), -age * size])
    w = np.sqrt(weight)[:, None]
    y = np.sum(d * u_ab, axis=1)
    (t_aa, t_ab, t_bb, U, _), *_ = np.linalg.lstsq(A * w, y * w[:, 0], rcond=None)
    return np.array([[t_aa, t_ab], [t_ab, t_bb]]), float(U)


def fit_inductance(i_ab: np.ndarray, u_ab: np.ndarray, theta: float, R: float, U: float,
                   fade: float, T_s: float, phases: int, L_guess: float, first: int) -> float:
    """
    Return L (H) from the staircase's samples (measured currents ``i_ab``, the voltages
    commanded over the next period ``u_ab``, one row per sample) on the d axis at
    ``theta``, given the fitted R and bridge (U per leg, fade); samples before ``first`` are
    simulated but not compared.

    At rest the winding is R and L alone. The fit simulates the d-axis current from the
    commanded voltages, i+ = a i + (1 - a) / R (u + U s(i)) with a = exp(-T_s R / L) (exact
    for a voltage held over the period), and takes the L whose response is nearest the
    measured one (output error: scipy's bounded search over log L). The bridge's loss is
    evaluated on the simulated current. Two shortcuts gave L wrong, both measured on the
    ETEL motor: a regression of each sample's current change on its voltage (55 % low:
    the current loop answers each sample's sensor noise, so the two share it), and the
    bridge's loss on the measured currents (+50 % on the real-motor profile: a phase near
    zero current sits in the loss's fade, where the sensor noise moves it by volts). The
    first step, from zero current, crosses the fade within a period or two, faster than a
    loss held over the period can follow: compared too, it read 5 % high there.
    """
    if not R > 0.0:
        return math.nan                 # no winding to simulate: the caller says so
    d = np.array([math.cos(theta), math.sin(theta)])
    i_d, u_d = i_ab @ d, u_ab @ d

    def loss(i: float) -> float:
        e = inverter_voltage_error(phase_currents(i * d[0], i * d[1], phases), U, fade)
        return e[0] * d[0] + e[1] * d[1]

    def misfit(log_ratio: float) -> float:
        a = math.exp(-T_s * R / (L_guess * math.exp(log_ratio)))
        gain, i, total = (1.0 - a) / R, float(i_d[0]), 0.0
        for k, (measured, u) in enumerate(zip(i_d, u_d)):
            if k >= first:
                total += (i - measured) ** 2
            i = a * i + gain * (u + loss(i))
        return total

    best = minimize_scalar(misfit, bounds=(math.log(0.01), math.log(100.0)), method='bounded',
                           options={'xatol': 1e-3})
    return L_guess * math.exp(best.x)


class BridgeFit:
    """
    The staircase's samples (the plan's levels in equal steps), fitted at its end; then the
    turn's samples, from which ``correction`` is fitted at the end of the turn.
    """

    def __init__(self, plan: IdentificationPlan, phases: int, T_s: float,
                 L_guess: float) -> None:
        self.plan = plan
        self.n_levels = len(plan.levels)
        self.phases = phases
        self.T_s, self.L_guess = T_s, L_guess
        self.count = 0
        self._samples = np.zeros((plan.staircase_samples, 4))     # i_ab, u_ab of each
        self._i = np.zeros((self.n_levels, 2))
        self._u = np.zeros((self.n_levels, 2))
        self._n = np.zeros(self.n_levels)
        self._turn = np.zeros((plan.sweep_samples, 4))
        # the copper's heat so far, in A^2 samples (R rises with it), per row
        self._heat = 0.0
        self._step_heat = np.zeros(self.n_levels)
        self._turn_heat = np.zeros(plan.sweep_samples)
        self.result = None          # (R, U, fade, residual) once fitted (R: the turn's)
        self.inductance = None      # L (H) from the staircase's transients, once fitted
        # T / ((T_aa + T_bb)/2) once the turn is fitted: i = correction @ i_measured takes
        # the sensors' gain error out (their mean gain is R's, which the EKF estimates)
        self.correction = None

    @property
    def collecting(self) -> bool:
        return self.count < self.plan.n_samples

    def add(self, i_ab: tuple, u_ab: tuple, theta: float) -> None:
        """
        One identification sample: its measured currents, the voltage commanded over it and
        the staircase's d-axis angle where it began (rad).
        """
        n = self.plan.staircase_samples
        self._heat += i_ab[0] ** 2 + i_ab[1] ** 2
        if self.count < n:
            self._samples[self.count] = (*i_ab, *u_ab)
            j, within = divmod(self.count * self.n_levels, n)
            if 2 * within >= n:                    # the settled second half of the step
                self._i[j] += i_ab
                self._u[j] += u_ab
                self._n[j] += 1
                self._step_heat[j] += self._heat
        else:
            self._turn[self.count - n] = (*i_ab, *u_ab)
            self._turn_heat[self.count - n] = self._heat
        self.count += 1
        if self.count == n:
            m = self._n[:, None]
            self.result = fit_bridge(self._i / m, self._u / m, theta, self.phases)
            R, U, fade, _ = self.result
            self.inductance = fit_inductance(self._samples[:, :2], self._samples[:, 2:], theta,
                                             R, U, fade, self.T_s, self.phases, self.L_guess,
                                             first=n // self.n_levels)
        if self.count == self.plan.n_samples and self.plan.sweep_samples:
            self._fit_turn()

    def _fit_turn(self) -> None:
        """Fit the steps and the turn together; the correction is T over its mean R."""
        m = self._n
        heat = np.concatenate([self._step_heat / m, self._turn_heat])
        age = (heat - self._heat) / (self._heat - self._turn_heat[0])
        T, U = fit_gains(np.vstack([self._i / m[:, None], self._turn[:, :2]]),
                         np.vstack([self._u / m[:, None], self._turn[:, 2:]]),
                         age, np.concatenate([m, np.ones(self.plan.sweep_samples)]),
                         self.result[2], self.phases)
        R = 0.5 * np.trace(T)
        self.correction = T / R
        self.result = (float(R), U, *self.result[2:])       # of the corrected currents
