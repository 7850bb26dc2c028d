"""
The host's side of CiA 402 against the device's state machine (core.cia402, itself tested
against canopen's State402 tables) and canopen's own statusword table; the joint-command
follower against closed forms (constant-deceleration stop, rate limit).
"""

import math

from canopen.profiles.p402 import State402
import pytest

from motor_drive.core.cia402 import Cia402, State, STATUSWORD
from motor_drive.core.cia402_host import Cia402Host, decode_statusword, FAULT_RESET
from motor_drive.core.errors import ConfigError
from motor_drive.core.config import from_dict
from motor_drive.core.joint_command import FollowerConfig, JointCommandFollower, stop_ramp


def test_every_statusword_decodes_as_canopen_decodes_it():
    """canopen's State402.SW_MASK, with the don't-care bits of each state flipped."""
    for name, (mask, value) in State402.SW_MASK.items():
        for noise in (0x0000, 0xFF90 & ~mask, 0x0010 & ~mask):
            assert decode_statusword(value | noise).value == name, (name, hex(value | noise))
    for state, word in STATUSWORD.items():          # the device's own words
        assert decode_statusword(word) is state


def _walk(host, drive, cycles=10):
    """The host's controlword applied to the device state machine, cycle by cycle."""
    for _ in range(cycles):
        drive.controlword(host.controlword(drive.statusword))
        if drive.state is State.FAULT_REACTION_ACTIVE:
            drive.stopped()
    return drive.state


def test_the_host_walks_the_drive_up_and_down():
    host, drive = Cia402Host(), Cia402()
    drive.booted()
    host.request(State.OPERATION_ENABLED)
    assert _walk(host, drive) is State.OPERATION_ENABLED and host.reached
    assert [t for t, _ in drive.log] == [1, 2, 3, 4]
    host.request(State.SWITCH_ON_DISABLED)
    assert _walk(host, drive) is State.SWITCH_ON_DISABLED and not drive.output_enabled
    assert drive.log[-1][0] == 9                      # disable voltage from operation


def test_a_fault_stays_until_recover_then_one_reset_and_up_again():
    host, drive = Cia402Host(), Cia402()
    drive.booted()
    host.request(State.OPERATION_ENABLED)
    _walk(host, drive)
    drive.fault(0x7300, 'position sensor')
    drive.stopped()
    assert _walk(host, drive) is State.FAULT          # the host asks, the fault holds
    host.recover()
    assert _walk(host, drive) is State.OPERATION_ENABLED
    assert [t for t, _ in drive.log][-4:] == [15, 2, 3, 4]
    assert drive.error_code == 0


def test_a_reset_needs_a_rising_edge():
    host = Cia402Host()
    host.recover()
    host._last = FAULT_RESET                          # the last word already had bit 7
    fault = STATUSWORD[State.FAULT]
    assert host.controlword(fault) == 0x00
    assert host.controlword(fault) == FAULT_RESET
    assert host.controlword(fault) == 0x00            # once, not a stream of resets


def test_only_enabled_and_disabled_can_be_asked_for():
    with pytest.raises(ValueError, match='FAULT is not a state the host can ask for'):
        Cia402Host().request(State.FAULT)


def test_stop_ramp_is_the_constant_deceleration_closed_form():
    p, v = stop_ramp(1.0, 2.0, 4.0, 0.25)
    assert (p, v) == pytest.approx((1.0 + 2.0 * 0.25 - 0.5 * 4.0 * 0.25 ** 2, 1.0))
    p, v = stop_ramp(1.0, -2.0, 4.0, 10.0)            # stopped after 0.5 s, 0.5 further
    assert (p, v) == pytest.approx((0.5, 0.0))


def _follower(**kw):
    f = JointCommandFollower(FollowerConfig(**kw))
    f.arm(0.0, 0.5)
    return f


def test_a_far_command_is_rate_limited_not_jumped_to():
    f = _follower(max_velocity=2.0)
    assert f.command(0.0, position=10.0)
    positions = [f.target(k * 1e-3)[0] for k in range(1, 101)]
    assert positions[-1] == pytest.approx(0.5 + 2.0 * 0.1)
    assert max(abs(b - a) for a, b in zip([0.5] + positions, positions)) <= 2.0e-3 + 1e-12


def test_a_silent_commander_brings_the_axis_to_a_controlled_stop():
    f = _follower(deadline=0.05, max_velocity=100.0, deceleration=50.0)
    dt = 1e-3
    for k in range(1, 200):                           # 5 rad/s ramp commanded, 1 kHz
        f.command(k * dt, position=0.5 + 5.0 * k * dt)
        f.target(k * dt)
    t_last = 199 * dt
    trace = []
    for j in range(1, 400):                           # silent from here
        p, v = f.target(t_last + j * dt)
        trace.append((p, v, f.stop_reason))
    begin = next(j for j, (_p, _v, why) in enumerate(trace) if why)
    assert 0.05 < (begin + 1) * dt <= 0.05 + dt + 1e-12    # after the deadline, at once
    assert 'no joint_commands for 0.05' in trace[begin][2]
    assert all(v == pytest.approx(5.0) for _p, v, _w in trace[:begin])   # moved on meanwhile
    v = [v for _p, v, _w in trace]
    assert max(abs(b - a) for a, b in zip(v, v[1:])) <= 50.0 * dt + 1e-9   # no jump
    assert v[-1] == 0.0
    # stopped 5^2 / (2 * 50) = 0.25 rad beyond where the stop began
    assert trace[-1][0] == pytest.approx(trace[begin - 1][0] + 0.25, abs=1e-9)
    t = t_last + 400 * dt
    assert f.command(t, position=trace[-1][0])        # a new command resumes
    assert f.stop_reason == ''


def _late_ramp(stamped: bool) -> list:
    """A 5 rad/s ramp commanded at 100 Hz, each command 2..27 ms late, two bunched."""
    f = _follower(max_velocity=100.0)
    late = {k: 0.002 + 0.005 * (k % 6) for k in range(30)}
    late[12], late[13] = 0.0172, 0.0075       # both come in the gap before cycle 138
    errors, k = [], 0
    for n in range(1, 301):                   # 1 ms cycles
        t = n * 1e-3
        while k < 30 and k * 0.01 + late[k] <= t - 1e-9:
            f.command(t, position=0.5 + 5.0 * k * 0.01, age=(t - k * 0.01) if stamped else 0)
            k += 1
        if n > 40:                            # from the third command on
            errors.append(f.target(t)[0] - (0.5 + 5.0 * t))
        else:
            f.target(t)
    return errors, f.max_age


def test_stamped_commands_place_late_and_bunched_ones_in_time():
    # on a ramp the secant of two commands is the ramp: placed at their stamps, late
    # commands leave no error; placed at their arrival, each lateness becomes one
    errors, max_age = _late_ramp(stamped=True)
    assert max(abs(e) for e in errors) < 1e-12
    # the command period plus the worst lateness, to the 1 ms cycle it was seen in
    assert 0.01 + 0.027 <= max_age <= 0.01 + 0.027 + 1e-3 + 1e-9
    unstamped, _ = _late_ramp(stamped=False)
    assert max(abs(e) for e in unstamped) > 5.0 * 0.02      # tens of ms of lag, at 5 rad/s


def test_a_command_older_than_the_deadline_is_refused():
    f = _follower(deadline=0.05)
    assert not f.command(1.0, position=1.0, age=0.06)
    assert f.command(1.0, position=1.0, age=0.04)


def test_a_halt_stops_and_refuses_commands_until_enabled_again():
    f = _follower(deceleration=10.0)
    f.command(0.0, position=0.5, velocity=1.0)
    f.target(0.01)
    f.halt(0.01, 'halt requested')
    assert not f.command(0.02, position=3.0)
    for k in range(2, 50):
        p, v = f.target(k * 0.01)
    assert v == 0.0 and p == pytest.approx(0.51 + 1.0 ** 2 / (2 * 10.0))
    f.arm(1.0, p)
    assert f.command(1.0, position=p)


def test_velocity_commands_integrate_the_clamped_speed():
    f = _follower(max_velocity=3.0)
    f.command(0.0, velocity=10.0)
    for k in range(1, 11):
        p, v = f.target(k * 0.01)
    assert (p, v) == pytest.approx((0.5 + 3.0 * 0.1, 3.0))


def test_follower_config_refuses_a_zero_deadline_by_name():
    with pytest.raises(ConfigError, match=r'follower.deadline = 0.0 s: must be > 0.0'):
        from_dict(FollowerConfig, {'deadline': 0.0}, prefix='follower.')
    assert math.isclose(FollowerConfig().deadline, 0.1)
