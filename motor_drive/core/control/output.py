"""What every controller design returns per sample."""

import dataclasses

__all__ = ['ControlOutput']


@dataclasses.dataclass(frozen=True)
class ControlOutput:
    """Voltage command and the dq quantities behind it."""

    u_ab: tuple
    i_d: float
    i_q: float
    i_d_ref: float
    i_q_ref: float
    u_d: float
    u_q: float
