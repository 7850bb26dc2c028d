"""
Steady state of a motor with iron losses at a commutation angle psi (Persson §7.6.6, H6).

The plant's iron-loss model (``MotorModel.core_loss_resistance``): a resistance R_c across
the speed voltage of the flux, so in the rotor frame, at speed w_e = p w and constant
currents, with i = (i_d, i_q) the winding currents and i_o the torque-making ones:

    i_d = i_od - w_e L i_oq / R_c          i_q = i_oq + w_e (lambda_m + L i_od) / R_c
    u_d = R i_d - w_e L i_oq               u_q = R i_q + w_e (lambda_m + L i_od)
    torque = k_F K_m i_oq,                 P_fe = w_e^2 |lambda|^2 / R_c

The controller sets the winding currents, i_d = |i| sin psi and i_q = |i| cos psi, and the
speed loop picks |i| for the torque the load takes. ``operating_point`` solves that by
algebra, the reference the time-domain simulation of ``motor_drive_sweep efficiency`` is
held to. With R_c -> infinity the optimum is psi = 0 ([31] in the thesis); with iron losses
it moves towards the psi that cancels the d-axis flux, L i_d = -lambda_m.
"""

import dataclasses
import math

from scipy.optimize import brentq

__all__ = ['OperatingPoint', 'operating_point']


@dataclasses.dataclass(frozen=True)
class OperatingPoint:
    """Currents (A) and powers (W) of one steady state; ``efficiency`` = P_load / P_el."""

    current: float
    i_od: float
    i_oq: float
    electrical: float
    copper: float
    iron: float
    friction: float
    load: float

    @property
    def efficiency(self) -> float:
        return self.load / self.electrical


def _torque_currents(mp, R_c: float, w_e: float, i_d: float, i_q: float) -> tuple:
    """Solve the two current equations above for (i_od, i_oq)."""
    a = w_e * mp.L / R_c
    # i_od - a i_oq = i_d ;  a i_od + i_oq = i_q - w_e lambda_m / R_c
    b = i_q - w_e * (mp.K_m / mp.p) / R_c
    det = 1.0 + a * a
    return (i_d + a * b) / det, (b - a * i_d) / det


def operating_point(mp, R_c: float, psi_deg: float, speed: float,
                    load_torque: float) -> OperatingPoint:
    """
    The steady state at ``speed`` (rad/s, or m/s) and commutation angle psi (deg el) with a
    load of ``load_torque`` (N m, or N) and the motor's viscous friction K_f; R_c in ohm.
    Raises ValueError when no current up to 100 A makes that torque.
    """
    w_e = mp.p * speed
    s, c = math.sin(math.radians(psi_deg)), math.cos(math.radians(psi_deg))
    needed = load_torque + mp.K_f * speed

    def surplus(i):
        return mp.force_constant * _torque_currents(mp, R_c, w_e, i * s, i * c)[1] - needed

    i = brentq(surplus, 0.0, 100.0)
    i_od, i_oq = _torque_currents(mp, R_c, w_e, i * s, i * c)
    lam_d, lam_q = mp.K_m / mp.p + mp.L * i_od, mp.L * i_oq
    i_d, i_q = i * s, i * c
    u_d = mp.R * i_d - w_e * lam_q
    u_q = mp.R * i_q + w_e * lam_d
    # two windings: the rotor-frame products are the stator-frame power (no 3/2)
    k = 1.5 if mp.phases == 3 else 1.0
    return OperatingPoint(
        current=i, i_od=i_od, i_oq=i_oq, electrical=k * (u_d * i_d + u_q * i_q),
        copper=k * mp.R * i * i, iron=k * w_e ** 2 * (lam_d ** 2 + lam_q ** 2) / R_c,
        friction=mp.K_f * speed ** 2, load=load_torque * speed)
