"""
The host's side of CiA 402 (IEC 61800-7-201), for any vendor's drive: the statusword
decoded into the drive's state, and the controlword that walks it, one bus cycle at a
time, towards the state the host asks for. Plain classes without a bus (DESIGN.md §3).

The walk is the standard one (CiA 402 Table 4 commands, canopen's State402 and
ros2_canopen's command table): shutdown 0x06 -> READY TO SWITCH ON, switch on 0x07 ->
SWITCHED ON, enable operation 0x0F -> OPERATION ENABLED; disable voltage 0x00 -> SWITCH ON
DISABLED; quick stop 0x02; fault reset 0x80 on a rising edge, so 0x00 is sent first when
the last controlword already had bit 7.
"""

from motor_drive.core.cia402 import State

__all__ = ['decode_statusword', 'Cia402Host', 'SHUTDOWN', 'SWITCH_ON', 'ENABLE_OPERATION',
           'DISABLE_VOLTAGE', 'QUICK_STOP', 'FAULT_RESET']

S = State
SHUTDOWN, SWITCH_ON, ENABLE_OPERATION = 0x06, 0x07, 0x0F
DISABLE_VOLTAGE, QUICK_STOP, FAULT_RESET = 0x00, 0x02, 0x80

# (mask, value) of the statusword per state (CiA 402 Table 30; the first that matches)
DECODE = ((0x4F, 0x00, S.NOT_READY_TO_SWITCH_ON), (0x4F, 0x40, S.SWITCH_ON_DISABLED),
          (0x6F, 0x21, S.READY_TO_SWITCH_ON), (0x6F, 0x23, S.SWITCHED_ON),
          (0x6F, 0x27, S.OPERATION_ENABLED), (0x6F, 0x07, S.QUICK_STOP_ACTIVE),
          (0x4F, 0x0F, S.FAULT_REACTION_ACTIVE), (0x4F, 0x08, S.FAULT))

# the command that takes a state one step towards OPERATION ENABLED / SWITCH ON DISABLED
TOWARDS_ENABLED = {S.SWITCH_ON_DISABLED: SHUTDOWN, S.READY_TO_SWITCH_ON: SWITCH_ON,
                   S.SWITCHED_ON: ENABLE_OPERATION, S.OPERATION_ENABLED: ENABLE_OPERATION,
                   S.QUICK_STOP_ACTIVE: DISABLE_VOLTAGE}
GOALS = (S.OPERATION_ENABLED, S.SWITCH_ON_DISABLED)


def decode_statusword(word: int):
    """The state a statusword reports (None for a word no state has)."""
    return next((state for mask, value, state in DECODE if word & mask == value), None)


class Cia402Host:
    """
    ``goal`` is OPERATION ENABLED or SWITCH ON DISABLED (the output off);
    ``controlword(statusword)`` returns the word to send this cycle. A drive in FAULT stays
    there until ``recover()``: then one fault reset, and the walk to the goal goes on.
    """

    def __init__(self) -> None:
        self.goal = S.SWITCH_ON_DISABLED
        self.state = None
        self._reset_pending = False
        self._last = DISABLE_VOLTAGE

    def request(self, goal: State) -> None:
        if goal not in GOALS:
            raise ValueError(f'{goal.value} is not a state the host can ask for '
                             f'({", ".join(g.value for g in GOALS)})')
        self.goal = goal

    def recover(self) -> None:
        """Ask for a fault reset (sent once the drive is in FAULT), then the walk on."""
        self._reset_pending = True

    @property
    def reached(self) -> bool:
        return self.state is self.goal

    def controlword(self, statusword: int) -> int:
        self.state = decode_statusword(statusword)
        self._last = self._next(self.state)
        return self._last

    def _next(self, state) -> int:
        if state is S.FAULT:
            if not self._reset_pending:
                return self._last & ~FAULT_RESET
            if self._last & FAULT_RESET:      # no rising edge from a word that had bit 7
                return DISABLE_VOLTAGE
            self._reset_pending = False
            return FAULT_RESET
        if state in (None, S.NOT_READY_TO_SWITCH_ON, S.FAULT_REACTION_ACTIVE):
            return DISABLE_VOLTAGE            # the drive is busy: nothing to command
        if self.goal is S.SWITCH_ON_DISABLED:
            return DISABLE_VOLTAGE
        return TOWARDS_ENABLED[state]
