"""
The stator-frame model both motors of the theses share, and the interface of a motor.

Persson's linear ironless PMSM (6.9) and hybrid stepper (7.1)-(7.5) are one model in the
stator frame (a, b orthogonal; alpha, beta after Clarke for the 3-phase motor):

    L di_a/dt = u_a - R i_a + K_m w sin(theta_e)
    L di_b/dt = u_b - R i_b - K_m w cos(theta_e)
    J dw/dt   = k_F K_m (i_b cos(theta_e) - i_a sin(theta_e)) - K_C sin(h theta_e + phi)
                - K_f w - load
    dpos/dt   = w,        theta_e = p pos

with, per motor (``MotorParams``): the inertia J (the mass m of a linear motor), the force
factor k_F (3/2 for three phases and the amplitude-invariant Clarke transform, 1 for two
phases), the electrical angle per unit of position p (rad/m, or the pole pairs for a rotary
motor), and the detent term of the model (the HSM's cogging (7.3); none on the ironless
motor). The EKF, the LQ design, the current loops and the plant take any ``MotorParams``.
"""

import copy
import dataclasses
import functools
import math

__all__ = ['display_unit', 'MotorParams', 'MotorModel', 'StatorFrameMotor', 'derivatives']


def display_unit(position_unit: str) -> tuple:
    """(scale, label) to show a position of this unit ('m' or 'rad'): mm, or deg mech."""
    return (1e3, 'mm') if position_unit == 'm' else (180.0 / math.pi, 'deg')


class MotorParams:
    """
    What a motor's parameter set offers the rest of the core (documentation and defaults;
    the parameter sets are frozen dataclasses that inherit these properties, cached: the
    EKF reads them every sample).

    Fields every set has: ``kind`` (its key in motors.MOTOR_KINDS), ``name``, ``R`` (ohm),
    ``L`` (H), ``K_m`` (V s per unit of position), ``K_f`` (viscous friction per unit of
    speed), ``pole_period`` (position of one electrical period), ``x_min``/``x_max`` (end
    stops; infinite for a rotary motor).
    """

    phases = 3              # 3 (star, Clarke) or 2 (orthogonal windings a, b)
    position_unit = 'm'     # 'm' or 'rad'
    force_factor = 1.5      # k_F: force or torque per q-axis ampere is k_F K_m
    inertia_field = 'm'     # the field that holds the inertia

    def position_text(self, position: float) -> str:
        """A position in words: mm, or deg mech for a rotary motor."""
        scale, unit = display_unit(self.position_unit)
        return f'{scale * position:.2f} {unit}'

    @functools.cached_property
    def p(self) -> float:
        """Electrical angle per unit of position, theta_e = p pos (rad/m or rad/rad)."""
        return 2.0 * math.pi / self.pole_period

    @functools.cached_property
    def inertia(self) -> float:
        """Moving mass (kg) or rotor inertia (kg m^2)."""
        raise NotImplementedError

    @functools.cached_property
    def force_constant(self) -> float:
        """Force (N) or torque (N m) per q-axis ampere, k_F K_m."""
        return self.force_factor * self.K_m

    @functools.cached_property
    def detent(self) -> tuple:
        """The model's detent term (amplitude, harmonic h, phase phi): none by default."""
        return (0.0, 0, 0.0)

    def scaled(self, **factors: float):
        """
        Return a copy with named parameters multiplied by factors (model mismatch);
        ``inertia`` names the motor's own field (m or J).
        """
        names = {k: self.inertia_field if k == 'inertia' else k for k in factors}
        return dataclasses.replace(self, **{names[k]: getattr(self, names[k]) * v
                                            for k, v in factors.items()})


def derivatives(x, u_ab, load: float, mp: MotorParams) -> tuple:
    """Return dx/dt of the stator-frame model above, x = [i_a, i_b, speed, position]."""
    return StatorFrameMotor(mp).derivatives(x, u_ab, load)


class MotorModel:
    """
    A motor the plant integrates: four states [i_a, i_b, speed, position] in the stator frame.

    ``params`` is its ``MotorParams``; a plant-side motor may add effects the drive's model
    leaves out (its ``derivatives`` then differs from the shared model's). With a
    ``core_loss_resistance`` R_c the iron losses are a resistance across the speed voltage
    of the flux, the usual PMSM iron-loss circuit (Morimoto et al., IEEE Trans. Ind.
    Electron. 41(5), 1994, in dq; the thesis's §1 points to the topic, [62], [66]): the
    states are then the torque-making currents i_o, a winding carries i = i_o + i_c with
    i_c = j omega_e lambda / R_c, lambda = L i_o + lambda_m e^(j theta_e), and the iron
    takes omega_e^2 |lambda|^2 / R_c (``terminal_currents``). The transformer voltage
    L di/dt is left out of it: eddy currents have leakage of their own, and without it a
    PWM-averaged R_c would pass the voltage straight to the sampled current.
    """

    n_states = 4
    core_loss_resistance = 0.0      # ohm, 0: none; the plant sets it from its PlantConfig

    def __init__(self, params: MotorParams) -> None:
        self.params = params

    @property
    def params(self) -> MotorParams:
        return self._params

    @params.setter
    def params(self, mp: MotorParams) -> None:
        # the plant calls derivatives 4 x substeps per sample: its coefficients, once
        self._params = mp
        self._p, self._fc, self._J = mp.p, mp.force_constant, mp.inertia
        self._detent = mp.detent

    def derivatives(self, x: tuple, u_ab: tuple, load: float) -> tuple:
        """Return dx/dt for state x, stator-frame voltage u_ab (V) and load (N or N m)."""
        raise NotImplementedError

    def terminal_currents(self, x) -> tuple:
        """The winding currents (A) at state x: the states, plus the iron's with R_c."""
        if not self.core_loss_resistance:
            return x[0], x[1]
        c_a, c_b = self.iron_currents(x)
        return x[0] + c_a, x[1] + c_b

    def iron_currents(self, x) -> tuple:
        """i_c = j omega_e lambda / R_c (A, stator frame): the iron losses' share."""
        mp = self._params
        theta = self._p * x[3]
        lam_m = mp.K_m / self._p           # K_m w = omega_e lambda_m
        lam_a = mp.L * x[0] + lam_m * math.cos(theta)
        lam_b = mp.L * x[1] + lam_m * math.sin(theta)
        g = self._p * x[2] / self.core_loss_resistance
        return -g * lam_b, g * lam_a

    def theta_e(self, position: float) -> float:
        """Return the electrical angle (rad) of a mechanical position."""
        return self.params.p * position

    def set_resistance(self, R: float) -> None:
        """Set the winding resistance (ohm): the plant's thermal model heats the winding."""
        # once per sample under the thermal model: a copy with R set, not dataclasses.replace,
        # whose re-validation costs 20 us; R > 0 holds by construction (R_ref (1 + a dT))
        params = copy.copy(self.params)
        object.__setattr__(params, 'R', R)
        self.params = params

    def clamp(self, x: list) -> None:
        """Apply the end stops (inelastic) to state ``x`` in place; none on a rotary motor."""
        mp = self.params
        if x[3] < mp.x_min:
            x[3] = mp.x_min
            x[2] = max(x[2], 0.0)
        elif x[3] > mp.x_max:
            x[3] = mp.x_max
            x[2] = min(x[2], 0.0)


class StatorFrameMotor(MotorModel):
    """The shared model as the plant's motor: exactly what the estimator assumes."""

    def derivatives(self, x, u_ab, load):
        mp = self._params
        i_a, i_b, w, pos = x[0], x[1], x[2], x[3]
        theta = self._p * pos
        s = math.sin(theta)
        c = math.cos(theta)
        L = mp.L
        u_a, u_b = u_ab
        if self.core_loss_resistance:
            # the winding's R carries the iron's current too: L di_o/dt = u - R (i_o + i_c) - e
            c_a, c_b = self.iron_currents(x)
            u_a -= mp.R * c_a
            u_b -= mp.R * c_b
        di_a = (u_a - mp.R * i_a + mp.K_m * w * s) / L
        di_b = (u_b - mp.R * i_b - mp.K_m * w * c) / L
        # Persson (6.9) with the 3/2 of the amplitude-invariant Clarke; (7.3) with 1
        torque = self._fc * (i_b * c - i_a * s) - mp.K_f * w - load
        K_C, h, phi = self._detent
        if K_C:
            torque -= K_C * math.sin(h * theta + phi)        # Persson (7.3): cogging
        return di_a, di_b, torque / self._J, w
