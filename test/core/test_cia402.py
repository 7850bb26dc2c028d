"""
The CiA 402 state machine against a CANopen master no one here wrote: the canopen library's
BaseNode402 decodes our statusword with its own table (State402.SW_MASK), and every
transition of its TRANSITIONTABLE, sent as its controlword, lands where it says.
"""

from canopen.profiles.p402 import State402
import pytest

from motor_drive.core.cia402 import Cia402, State

S = State


def _decode(statusword: int) -> str:
    """canopen's BaseNode402.state, on a bare statusword."""
    for name, (mask, bits) in State402.SW_MASK.items():
        if statusword & mask == bits:
            return name
    return 'UNKNOWN'


def _drive_to(state: State, quick_stop_option: int = 2) -> Cia402:
    """A machine brought to ``state`` by the standard's own commands."""
    m = Cia402(quick_stop_option)
    m.booted()
    path = {S.SWITCH_ON_DISABLED: (), S.READY_TO_SWITCH_ON: (0x06,),
            S.SWITCHED_ON: (0x06, 0x07), S.OPERATION_ENABLED: (0x06, 0x07, 0x0F),
            S.QUICK_STOP_ACTIVE: (0x06, 0x07, 0x0F, 0x02)}
    if state is S.FAULT:
        m.fault(0x5000, 'test')
        m.stopped()
    for cw in path.get(state, ()):
        m.controlword(cw)
    assert m.state is state
    return m


@pytest.mark.parametrize('state', list(State))
def test_canopen_reads_each_statusword_as_its_state(state):
    m = Cia402()
    m.state = state
    assert _decode(m.statusword) == state.value


# the automatic transitions (0, 1, 14) are the drive's own, not commands: tested below
AUTOMATIC = ('START', 'NOT READY TO SWITCH ON', 'FAULT REACTION ACTIVE')


@pytest.mark.parametrize('pair', [p for p in State402.TRANSITIONTABLE if p[0] not in AUTOMATIC])
def test_every_transition_of_canopens_table_lands_where_it_says(pair):
    source, target = State(pair[0]), State(pair[1])
    # transition 16 (quick stop -> operation) exists for option codes 5-8 only
    m = _drive_to(source, quick_stop_option=6 if source is S.QUICK_STOP_ACTIVE else 2)
    m.controlword(State402.TRANSITIONTABLE[pair])
    assert m.state is target, (pair, m.log)


def test_a_fault_brakes_then_latches_until_a_rising_fault_reset():
    m = _drive_to(S.OPERATION_ENABLED)
    m.fault(0x8611, 'EKF lock lost')
    assert m.state is S.FAULT_REACTION_ACTIVE and m.output_enabled      # braking
    m.controlword(0x0F)                                                  # ignored
    m.stopped()
    assert m.state is S.FAULT and not m.output_enabled and m.error_code == 0x8611
    m.controlword(0x0F)
    m.controlword(0x80)
    assert m.state is S.SWITCH_ON_DISABLED and m.error_code == 0
    m = _drive_to(S.FAULT)
    m.controlword(0x80)
    m.controlword(0x80)                     # held high: no second edge needed, none taken
    assert m.state is S.SWITCH_ON_DISABLED and [t for t, _ in m.log][-1] == 15


def test_quick_stop_ends_by_option_code_and_illegal_commands_change_nothing():
    m = _drive_to(S.QUICK_STOP_ACTIVE, quick_stop_option=2)
    m.controlword(0x0F)                     # option 2: no way back to operation
    assert m.state is S.QUICK_STOP_ACTIVE
    m.stopped()
    assert m.state is S.SWITCH_ON_DISABLED
    m = _drive_to(S.SWITCH_ON_DISABLED)
    m.controlword(0x0F)                     # enable from switch on disabled: not a transition
    assert m.state is S.SWITCH_ON_DISABLED
    m = _drive_to(S.READY_TO_SWITCH_ON)
    m.controlword(0x0F)                     # switch on + enable operation: 3 then 4
    assert m.state is S.OPERATION_ENABLED and [t for t, _ in m.log][-2:] == [3, 4]
