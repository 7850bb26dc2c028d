"""PI controller with conditional integration, Persson (3.25), (3.28)."""

import dataclasses

__all__ = ['PiController']


@dataclasses.dataclass
class PiController:
    """
    Discrete PI, u = K_P e + K_I sum(e T_s), Persson (3.25).

    Anti-windup by conditional integration, Persson (3.28): the integrator holds while
    |e| > e_freeze or while the output was limited at the previous sample. (The printed
    "I_n = I_Max if e > eps" is garbled; digest §10 item 6.)
    """

    K_P: float
    K_I: float
    T_s: float
    e_freeze: float
    integral: float = 0.0

    def output(self, e: float, saturated: bool) -> float:
        """Return the control output for error e; integrate only when allowed."""
        if abs(e) <= self.e_freeze and not saturated:
            self.integral += self.K_I * e * self.T_s
        return self.K_P * e + self.integral

    def reset(self) -> None:
        """Clear the integrator (output disabled)."""
        self.integral = 0.0
