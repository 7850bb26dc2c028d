"""
The CiA 402 (IEC 61800-7-201) drive state machine: controlword 0x6040 in, statusword 0x6041
out, as a plain class (DESIGN.md §3: state machines live in core, nodes and the CANopen
device only wire them).

    NOT READY TO SWITCH ON -1-> SWITCH ON DISABLED -2-> READY TO SWITCH ON -3-> SWITCHED ON
    -4-> OPERATION ENABLED; back 5 (disable operation), 6/8 (shutdown), 7/9/10/12 (disable
    voltage, quick stop), 11 -> QUICK STOP ACTIVE -16-> OPERATION ENABLED (option codes 5-8)
    or -12-> SWITCH ON DISABLED once stopped; any state -13-> FAULT REACTION ACTIVE -14->
    FAULT -15-> SWITCH ON DISABLED on a rising edge of the fault-reset bit 7.

The commands are decoded from controlword bits 7, 3, 2, 1, 0 (CiA 402 Table 4); the output
stage may carry current only in OPERATION ENABLED and, while it brakes, QUICK STOP ACTIVE
and FAULT REACTION ACTIVE.
"""

import enum

__all__ = ['State', 'Cia402', 'STATUSWORD']


class State(enum.Enum):
    NOT_READY_TO_SWITCH_ON = 'NOT READY TO SWITCH ON'
    SWITCH_ON_DISABLED = 'SWITCH ON DISABLED'
    READY_TO_SWITCH_ON = 'READY TO SWITCH ON'
    SWITCHED_ON = 'SWITCHED ON'
    OPERATION_ENABLED = 'OPERATION ENABLED'
    QUICK_STOP_ACTIVE = 'QUICK STOP ACTIVE'
    FAULT_REACTION_ACTIVE = 'FAULT REACTION ACTIVE'
    FAULT = 'FAULT'


S = State
# statusword bits 0-3, 5, 6 of each state (CiA 402 Table 30): ready to switch on, switched
# on, operation enabled, fault, quick stop (1 = not active), switch on disabled; bit 4
# (voltage enabled) is set where the power stage is energised
STATUSWORD = {S.NOT_READY_TO_SWITCH_ON: 0x00, S.SWITCH_ON_DISABLED: 0x40,
              S.READY_TO_SWITCH_ON: 0x21, S.SWITCHED_ON: 0x33, S.OPERATION_ENABLED: 0x37,
              S.QUICK_STOP_ACTIVE: 0x17, S.FAULT_REACTION_ACTIVE: 0x1F, S.FAULT: 0x08}

FAULT_RESET = 0x80
# the commands of CiA 402 Table 4: (mask, value) of bits 7, 3, 2, 1, 0 -> the transitions
SHUTDOWN, SWITCH_ON, DISABLE_VOLTAGE, QUICK_STOP, ENABLE = range(5)
COMMANDS = ((0x87, 0x06, SHUTDOWN), (0x8F, 0x07, SWITCH_ON), (0x82, 0x00, DISABLE_VOLTAGE),
            (0x86, 0x02, QUICK_STOP), (0x8F, 0x0F, ENABLE))
# (state, command) -> (next state, transition number)
TRANSITIONS = {
    (S.SWITCH_ON_DISABLED, SHUTDOWN): (S.READY_TO_SWITCH_ON, 2),
    (S.READY_TO_SWITCH_ON, SWITCH_ON): (S.SWITCHED_ON, 3),
    (S.READY_TO_SWITCH_ON, ENABLE): (S.SWITCHED_ON, 3),     # then 4 at once (Table 4 note)
    (S.SWITCHED_ON, ENABLE): (S.OPERATION_ENABLED, 4),
    (S.OPERATION_ENABLED, SWITCH_ON): (S.SWITCHED_ON, 5),
    (S.SWITCHED_ON, SHUTDOWN): (S.READY_TO_SWITCH_ON, 6),
    (S.READY_TO_SWITCH_ON, DISABLE_VOLTAGE): (S.SWITCH_ON_DISABLED, 7),
    (S.READY_TO_SWITCH_ON, QUICK_STOP): (S.SWITCH_ON_DISABLED, 7),
    (S.OPERATION_ENABLED, SHUTDOWN): (S.READY_TO_SWITCH_ON, 8),
    (S.OPERATION_ENABLED, DISABLE_VOLTAGE): (S.SWITCH_ON_DISABLED, 9),
    (S.SWITCHED_ON, DISABLE_VOLTAGE): (S.SWITCH_ON_DISABLED, 10),
    (S.SWITCHED_ON, QUICK_STOP): (S.SWITCH_ON_DISABLED, 10),
    (S.OPERATION_ENABLED, QUICK_STOP): (S.QUICK_STOP_ACTIVE, 11),
    (S.QUICK_STOP_ACTIVE, DISABLE_VOLTAGE): (S.SWITCH_ON_DISABLED, 12),
    (S.QUICK_STOP_ACTIVE, ENABLE): (S.OPERATION_ENABLED, 16),
}


class Cia402:
    """
    The drive's state; ``controlword(cw)`` applies a command, ``fault(code, why)`` enters
    the fault reaction, ``stopped()`` ends a quick stop or a fault reaction (the drive
    reached standstill or switched its output off). ``log`` lists (transition, state).
    """

    def __init__(self, quick_stop_option: int = 2) -> None:
        # 0x605A: 1-4 end a quick stop in SWITCH ON DISABLED, 5-8 stay in QUICK STOP ACTIVE
        self.quick_stop_option = quick_stop_option
        self.state = S.NOT_READY_TO_SWITCH_ON
        self.error_code = 0          # 0x603F
        self.reason = ''
        self.log = []
        self._last_cw = 0

    def _go(self, state: State, transition: int) -> None:
        self.state = state
        self.log.append((transition, state))

    def booted(self) -> None:
        """Transition 1: initialisation done."""
        if self.state is S.NOT_READY_TO_SWITCH_ON:
            self._go(S.SWITCH_ON_DISABLED, 1)

    @property
    def statusword(self) -> int:
        return STATUSWORD[self.state]

    @property
    def output_enabled(self) -> bool:
        """True while the power stage may drive current (operation, or braking to a stop)."""
        return self.state in (S.OPERATION_ENABLED, S.QUICK_STOP_ACTIVE,
                              S.FAULT_REACTION_ACTIVE)

    def controlword(self, cw: int) -> State:
        """Apply controlword ``cw`` (0x6040); an illegal command leaves the state as it is."""
        rising_reset = cw & FAULT_RESET and not self._last_cw & FAULT_RESET
        self._last_cw = cw
        if self.state is S.FAULT:
            if rising_reset:
                self.error_code, self.reason = 0, ''
                self._go(S.SWITCH_ON_DISABLED, 15)
            return self.state
        if cw & FAULT_RESET:
            return self.state          # bit 7 is only a fault reset
        command = next((c for mask, value, c in COMMANDS if cw & mask == value), None)
        step = TRANSITIONS.get((self.state, command))
        if step is not None:
            if step[1] == 16 and self.quick_stop_option < 5:
                return self.state      # back to operation only with option codes 5-8
            self._go(*step)
            if command == ENABLE and step[1] == 3:
                self._go(S.OPERATION_ENABLED, 4)
        return self.state

    def fault(self, code: int, reason: str) -> None:
        """Transition 13 (any state but FAULT): a drive fault, with its 0x603F code."""
        if self.state in (S.FAULT, S.FAULT_REACTION_ACTIVE):
            return
        self.error_code, self.reason = code, reason
        self._go(S.FAULT_REACTION_ACTIVE, 13)

    def stopped(self) -> None:
        """The braking of a fault reaction (14) or of a quick stop (12, options 1-4) ended."""
        if self.state is S.FAULT_REACTION_ACTIVE:
            self._go(S.FAULT, 14)
        elif self.state is S.QUICK_STOP_ACTIVE and self.quick_stop_option < 5:
            self._go(S.SWITCH_ON_DISABLED, 12)
