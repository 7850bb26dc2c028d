"""
AxisBridge (the can_bridge node's logic without ROS) on a virtual bus with the simulated
drive: a trapezoid commanded at 100 Hz as a robot stack would, the watchdog's controlled
stop, the refusals (bad commands, enable in FAULT), recover.
"""

import contextlib
import dataclasses
import itertools
import math
import os

import canopen
import pytest

from motor_drive.canbus.bridge import AxisBridge, BridgeConfig
from motor_drive.canbus.device import DriveDevice
from motor_drive.canbus.host import HostConfig
from motor_drive.canbus.simulated_axis import SimulatedAxis
from motor_drive.core.joint_command import FollowerConfig
from motor_drive.core.profiles import make_profile, ReferenceConfig
from motor_drive.core.scenario import load_scenario
from motor_drive.tools.scenarios import resolve_scenario

_CHANNELS = itertools.count()
QUIET = {'load': {'coulomb': 0.0, 'static': 0.0}, 'motor': {'K_C': 0.0},
         'plant': {'ripple_amplitude': 0.0}}


@contextlib.contextmanager
def _rig(scenario='z_sinusoid', overrides=QUIET, unit='rad', follower=None):
    """The simulated drive of ``scenario`` as a device and the bridge, on a virtual bus."""
    channel = f'motor_drive_bridge_{os.getpid()}_{next(_CHANNELS)}'
    nets = [canopen.Network(), canopen.Network()]
    for net in nets:
        net.connect(interface='virtual', channel=channel)
    cfg = load_scenario(resolve_scenario(scenario), overrides)
    device = DriveDevice(nets[0], 5, SimulatedAxis(cfg), unit=unit)
    # the drive watches the host's heartbeat with the shipped file's 1 s, not the hardware
    # default's 0.2 s: on a busy machine this process's heartbeat thread was starved 0.2 s
    # (EMCY 8130h in the profile-position test, beside a busy soak)
    bridge = AxisBridge(nets[1], BridgeConfig(unit=unit), HostConfig(drive_watch=1.0),
                        follower or FollowerConfig(deadline=0.05, deceleration=100.0))
    try:
        bridge.configure()
        yield bridge, device
    finally:
        bridge.close()
        device.close()
        for net in nets:
            net.disconnect()


@pytest.fixture
def rig(request):
    with _rig(overrides=getattr(request, 'param', QUIET)) as pair:
        yield pair


def _run(bridge, cycles: int):
    """``cycles`` bus cycles; the last snapshot and the error events on the way."""
    errors = []
    for _ in range(cycles):
        snap = bridge.step()
        errors += [text for level, text in snap.events if level == 'error']
    return snap, errors


def _enable(bridge):
    assert bridge.enable() == (True, 'enabling')
    for _ in range(5):
        snap = bridge.step()
    assert snap.state == 'OPERATION ENABLED' and snap.following
    return snap


def test_a_trapezoid_commanded_at_100_hz_is_followed(rig):
    bridge, _device = rig
    x0 = _enable(bridge).position
    move = make_profile(ReferenceConfig(kind='trapezoid', positions=(x0, x0 + 1.0),
                                        v_max=5.0, a_max=50.0, t_start=0.0, period=0.1))
    t0, errors = bridge.t, []
    for k in range(600):                             # 0.6 s: the 0.3 s move, then at rest
        t = bridge.t - t0
        if k % 10 == 0:
            assert bridge.command(position=move(t)) == (True, '')
        snap = bridge.step()
        errors.append(snap.position - move(snap.t - t0))
    assert snap.following and snap.reason.startswith('operation enabled')
    assert snap.position == pytest.approx(x0 + 1.0, abs=math.radians(0.1))
    # while moving at 5 rad/s the axis lags the reference by a few 1 ms cycles (one for
    # the bus, the drive's position loop), not by a 10 ms command period
    assert max(abs(e) for e in errors) < 5.0 * 0.01


def test_a_silent_commander_stops_the_axis_under_control(rig):
    bridge, _device = rig
    x0 = _enable(bridge).position
    for k in range(200):                             # 2 rad/s, commanded every cycle
        bridge.command(position=x0 + 2.0 * k * 1e-3)
        snap = bridge.step()
    trace = [bridge.step() for _ in range(300)]      # then silent
    warned = [text for s in trace for level, text in s.events if level == 'warn']
    assert len(warned) == 1 and 'no joint_commands for 0.05' in warned[0]
    stopped = trace[-1]
    assert not stopped.following and 'controlled stop' in stopped.reason
    # the target came to rest v^2 / 2a = 0.02 rad past the 0.05 s of coasting at 2 rad/s
    expected = snap.target + 2.0 * 0.051 + 2.0 ** 2 / (2 * 100.0)
    assert stopped.target == pytest.approx(expected, abs=2.0 * 2e-3)
    assert stopped.state == 'OPERATION ENABLED'     # stopped, still enabled
    assert bridge.command(position=stopped.target) == (True, '')   # a new command resumes


def test_bad_commands_are_refused_by_name(rig):
    bridge, _device = rig
    _enable(bridge)
    assert bridge.command(position=float('nan')) == (False, 'not finite (nan, None): ignored')
    assert bridge.command(velocity=1.0) == (False, 'cyclic_position mode: the command has no '
                                                   'position')
    ok, why = bridge.command(position=0.0, age=0.2)            # deadline 0.1 s
    assert not ok and why.startswith('stale: computed 0.200 s ago')
    assert bridge.set_mode('velocity')[0]
    ok, why = bridge.command(velocity=1.0)
    assert not ok and 'velocity mode: controlled stop' in why     # a mode switch halts
    assert bridge.enable() == (True, 'enabled: following again')
    assert bridge.command(velocity=1.0) == (True, '')


@pytest.mark.parametrize('rig', [{**QUIET, 'mrps': {'failure': 'nan', 'failure_time': 0.02}}],
                         indirect=True)
def test_a_drive_fault_is_reported_and_enable_refused_until_recover(rig):
    bridge, _device = rig
    _enable(bridge)
    snap, errors = _run(bridge, 200)
    assert snap.state == 'FAULT' and snap.error_code == 0x7300
    assert errors == ['EMCY 7300h position sensor from drive 5']
    ok, why = bridge.enable()
    assert not ok and 'is in FAULT (7300h position sensor): call ~/recover first' in why
    assert bridge.recover() == (True, 'fault reset sent, enabling')
    for _ in range(3):
        snap = bridge.step()
    assert snap.state == 'FAULT'                     # the sensor is still dead: again


def test_a_malformed_frame_is_named_and_ignored(rig):
    """A TPDO1 of 3 bytes (its mapping has 6) from a third node: warned, no crash."""
    bridge, device = rig
    _enable(bridge)
    device.network.send_message(0x185, b'\x37\x02\x00')
    warned = []
    for _ in range(20):
        snap = bridge.step()
        warned += [text for level, text in snap.events if level == 'warn']
    assert warned == ['drive 5: TPDO1 (185h) with 3 bytes, its mapping has 6: ignored']
    assert snap.state == 'OPERATION ENABLED' and snap.following     # the next ones are read


def test_a_silent_bus_is_named_and_the_output_goes_off(rig):
    bridge, device = rig
    _enable(bridge)
    device.network.unsubscribe(device.node.sdo[0x1005].raw)       # the drive stops answering
    bridge.cfg = dataclasses.replace(bridge.cfg, answer_timeout=0.2)
    snap = bridge.step()
    assert snap.events == [('error', 'drive 5: no answer to SYNC within 0.2 s: output off')]
    assert bridge.host.sm.goal.value == 'SWITCH ON DISABLED'
    ok, why = bridge.enable()
    assert not ok and 'no answer to SYNC' in why


def test_profile_position_the_drive_plans_each_set_point(rig):
    """
    Profile position (0x6060 = 1): one command, the new set-point handshake (bit 4 up,
    acknowledged by bit 12, down), the drive's own trapezoid at 0x6081/0x6083 (the
    follower's 20 rad/s, 200 rad/s^2), target reached (bit 10) at the end.
    """
    bridge, device = rig
    assert bridge.set_mode('profile_position') == (True, 'profile_position mode')
    assert device.node.sdo[0x6060].raw == 1
    x0 = _enable(bridge).position
    assert bridge.command(position=x0 + 1.0) == (True, '')
    trace = [bridge.step() for _ in range(400)]
    words = [s.statusword for s in trace]
    acked = next(i for i, w in enumerate(words) if w & 0x1000)
    assert any(not w & 0x1000 for w in words[acked:])       # the handshake closed
    # 1 rad at 200 rad/s^2 never reaches 20 rad/s: a triangle of 2 sqrt(1 / 200) = 0.141 s
    # peaking at 14.1 rad/s; reached once the plan ended and the axis is in the window
    t_move = 2 * math.sqrt(1.0 / 200.0)
    reached = next(i for i, w in enumerate(words) if i > acked and w & 0x400)
    assert t_move / 1e-3 <= reached - acked <= t_move / 1e-3 + 150
    assert trace[-1].position == pytest.approx(x0 + 1.0, abs=math.radians(0.5))
    steps = [b.position - a.position for a, b in zip(trace, trace[1:])]
    assert max(steps) < 200.0 * t_move / 2 * 1e-3 * 1.3      # about the peak speed
    # a second set-point: the handshake goes round again, the drive plans back
    assert bridge.command(position=x0) == (True, '')
    for _ in range(400):
        snap = bridge.step()
    assert snap.position == pytest.approx(x0, abs=math.radians(0.5))
    assert snap.statusword & 0x400 and not snap.statusword & 0x1000


def test_a_following_error_beyond_its_window_faults_the_drive(rig):
    """
    A demand at once at 20 rad/s (a far command, rate-limited) that the axis lags by more
    than a 0.01 rad window (0x6065) for more than 50 ms (0x6066): EMCY 8611h.
    """
    bridge, device = rig
    device.node.sdo[0x6065].raw = round(0.01 * 40000 / (2 * math.pi))
    x0 = _enable(bridge).position
    bridge.command(position=x0 + 5.0)
    _snap, errors = _run(bridge, 200)
    assert errors == ['EMCY 8611h following error / estimator lost from drive 5']
    assert 'following error' in device.sm.reason and '(0x6065, 0x6066)' in device.sm.reason


def test_an_over_current_trips_the_power_stage(rig):
    """
    The trip level set below what a 20 rad/s demand draws: the position loop (94 rad/s,
    z_sinusoid) accelerates the rotor to it in about 1/94 s, J v w / K_m = 5e-5 * 20 * 94 /
    0.35 = 0.27 A > 0.2 A: EMCY 2310h, FAULT.
    """
    bridge, device = rig
    device.axis.trip_current = 0.2
    x0 = _enable(bridge).position
    bridge.command(position=x0 + 5.0)
    snap, errors = _run(bridge, 100)
    assert errors == ['EMCY 2310h continuous over-current from drive 5']
    assert device.sm.reason.startswith('over-current: ') and snap.state == 'FAULT'


def test_the_linear_motor_behind_the_same_device_and_bridge():
    """Either motor (DESIGN §3): the ETEL of L-E2 in metres, 1 um increments, 20 mm."""
    with _rig('l_e2', {}, 'm', FollowerConfig(max_velocity=0.5, deceleration=10.0)) as (
            bridge, _device):
        x0 = _enable(bridge).position
        for k in range(500):                           # a 0.2 s ramp of 20 mm, then held
            bridge.command(position=x0 + 0.02 * min(k / 200, 1.0))
            snap = bridge.step()
        assert snap.following and snap.position == pytest.approx(x0 + 0.02, abs=1e-4)
