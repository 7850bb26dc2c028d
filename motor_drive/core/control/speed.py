"""
Speed control of the hybrid stepper, Persson §7.5 (Fig. 7.5, Table 7.2).

Classical vector control: a speed PI in cascade gives the current magnitude, the commutation
angle psi (§7.6.6) splits it into i_d = |i| sin psi and i_q = i cos psi (psi = 0: pure i_q),
and PI d/q current loops give the voltage, through the estimated angle. All three PIs use
conditional integration (3.28). No decoupling feed-forward: the thesis's controller has none
(three PIs, hand-tuned without the dq model).

Table 7.2 prints no units. The reading of digest §3.5, which works: the current gains in V/A
with K_I an increment per sample; the speed error in rpm, K_P in A/rpm and K_I in A/rpm per
sample. ``SpeedPiConfig`` (in control.position, beside the design it is chosen with) keeps
the thesis's numbers and units; the controller converts.
"""

import math

from motor_drive.core.control.pi import PiController
from motor_drive.core.control.output import ControlOutput
from motor_drive.core.control.position import SpeedPiConfig
from motor_drive.core.inverter import limit_voltage
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import inverse_park, park

__all__ = ['SpeedController', 'RPM']

RPM = 2.0 * math.pi / 60.0      # rad/s per rpm


class SpeedController:
    """
    Speed PI -> current PIs, Persson Fig. 7.5; ``step`` has the position controller's
    signature, with the speed reference (rad/s) in place of the position reference.
    """

    def __init__(self, model: MotorParams, cfg: SpeedPiConfig, i_max: float, T_s: float,
                 u_max: float) -> None:
        self.model = model
        self.cfg = cfg
        self.i_max = i_max
        self.u_max = u_max
        # per-sample increments over T_s: PiController integrates K_I e T_s
        self.pi_d = PiController(cfg.current_kp, cfg.current_ki / T_s, T_s, cfg.current_freeze)
        self.pi_q = PiController(cfg.current_kp, cfg.current_ki / T_s, T_s, cfg.current_freeze)
        self.pi_w = PiController(cfg.speed_kp / RPM, cfg.speed_ki / RPM / T_s, T_s,
                                 cfg.speed_freeze * RPM)
        self.sin_psi = math.sin(math.radians(cfg.psi))
        self.cos_psi = math.cos(math.radians(cfg.psi))
        self._saturated = False
        self._i_limited = False

    def describe(self) -> str:
        """One line on the design, for the node's ready message."""
        return f'speed PI cascade (Persson Table 7.2), psi = {self.cfg.psi:g} deg el'

    def reset(self) -> None:
        """Clear the integrators (after a fault or before enabling)."""
        for pi in (self.pi_d, self.pi_q, self.pi_w):
            pi.reset()
        self._saturated = self._i_limited = False

    def step(self, i_ab: tuple, theta_e: float, w: float, _position: float,
             w_ref: float, load: float = 0.0) -> ControlOutput:
        """Return the voltage command for the measured currents and speed (estimate)."""
        i_d, i_q = park(i_ab[0], i_ab[1], theta_e)
        i = self.pi_w.output(w_ref - w, self._i_limited)
        self._i_limited = abs(i) > self.i_max
        i = min(max(i, -self.i_max), self.i_max)
        return self._current_loop(i_d, i_q, theta_e, abs(i) * self.sin_psi, i * self.cos_psi)

    def hold(self, i_ab: tuple, theta: float, i_d_ref: float, i_q_ref: float) -> ControlOutput:
        """The current loops alone on a frame frozen at ``theta``: at rest (identification)."""
        i_d, i_q = park(i_ab[0], i_ab[1], theta)
        return self._current_loop(i_d, i_q, theta, i_d_ref, i_q_ref)

    def _current_loop(self, i_d: float, i_q: float, theta_e: float, i_d_ref: float,
                      i_q_ref: float) -> ControlOutput:
        u_d = self.pi_d.output(i_d_ref - i_d, self._saturated)
        u_q = self.pi_q.output(i_q_ref - i_q, self._saturated)
        u_a, u_b = inverse_park(u_d, u_q, theta_e)
        u_a, u_b, self._saturated = limit_voltage(u_a, u_b, self.u_max, self.model.phases)
        return ControlOutput((u_a, u_b), i_d, i_q, i_d_ref, i_q_ref, u_d, u_q)
