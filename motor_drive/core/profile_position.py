"""
CiA 402 profile position mode (0x6060 = 1), the drive's side: the host hands over a target
with a new set-point (controlword bit 4, rising edge); the drive acknowledges it
(statusword bit 12, set-point acknowledge, held while bit 4 stays set) and plans the move
itself, a trapezoid with the profile velocity 0x6081 and acceleration 0x6083, from where
its reference is; statusword bit 10 (target reached) is set once the plan has ended and the
actual position is within the position window 0x6067. A new set-point replaces the move in
progress at once (as with controlword bit 5, change set immediately). Plain class.
"""

from motor_drive.core.profiles import trapezoid_move

__all__ = ['ProfilePosition', 'NEW_SET_POINT', 'SET_POINT_ACK', 'TARGET_REACHED']

NEW_SET_POINT = 0x10          # controlword bit 4
SET_POINT_ACK = 0x1000        # statusword bit 12
TARGET_REACHED = 0x400        # statusword bit 10


class ProfilePosition:
    """``update(cw, target, ...)`` once per cycle, then ``reference(dt)``; ``bits(...)``."""

    def __init__(self) -> None:
        self.ack = False
        self._last_cw = 0
        self._plan = None            # (x0, target, duration, position(tau))
        self._tau = 0.0
        self._ref = None

    def reset(self, position: float) -> None:
        """Output off: no move; the reference is where the axis is."""
        self._plan, self._ref, self.ack = None, position, False

    def update(self, cw: int, target: float, velocity: float, acceleration: float) -> None:
        """A controlword and the target (0x607A) of this cycle."""
        rising = cw & NEW_SET_POINT and not self._last_cw & NEW_SET_POINT
        self._last_cw = cw
        if rising and velocity > 0 and acceleration > 0:
            x0 = self._ref if self._ref is not None else target
            duration, pos = trapezoid_move(target - x0, velocity, acceleration)
            self._plan, self._tau, self.ack = (x0, target, duration, pos), 0.0, True
        elif not cw & NEW_SET_POINT:
            self.ack = False

    def reference(self, dt: float, position: float) -> float:
        """The position reference of this cycle (the actual position when there is no move)."""
        if self._plan is None:
            self._ref = position if self._ref is None else self._ref
            return self._ref
        x0, _target, duration, pos = self._plan
        self._tau = min(self._tau + dt, duration)
        self._ref = x0 + pos(self._tau)
        return self._ref

    def bits(self, position: float, window: float) -> int:
        """Statusword bits 10 and 12 of profile position."""
        done = self._plan is None or self._tau >= self._plan[2]
        goal = self._plan[1] if self._plan is not None else self._ref
        reached = done and goal is not None and abs(position - goal) <= window
        return (SET_POINT_ACK if self.ack else 0) | (TARGET_REACHED if reached else 0)
