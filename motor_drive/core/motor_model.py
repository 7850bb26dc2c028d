"""The interface a motor model offers to the plant: the linear PMSM now, the HSM next."""

__all__ = ['MotorModel']


class MotorModel:
    """
    A motor in the stator frame with four states [i_a, i_b, speed, position].

    The plant integrates ``derivatives``; the drive only needs the angle map. The hybrid
    stepper (Persson (7.1)-(7.5)) and rotary PMSMs plug in with their own derivatives.
    """

    n_states = 4

    def derivatives(self, x: tuple, u_ab: tuple, load: float) -> tuple:
        """Return dx/dt for state x, stator-frame voltage u_ab (V) and load (N or N m)."""
        raise NotImplementedError

    def theta_e(self, position: float) -> float:
        """Return the electrical angle (rad) of a mechanical position."""
        raise NotImplementedError

    def set_resistance(self, R: float) -> None:
        """Set the winding resistance (ohm): the plant's thermal model heats the winding."""
        raise NotImplementedError

    def clamp(self, x: list) -> None:
        """Apply end stops to state ``x`` in place (none by default)."""
