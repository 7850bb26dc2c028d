"""
The host's side (DriveHost + the joint-command follower) driving the drive device on a
python-can virtual bus (one process, ROS_SETUP.md): the state walk by controlword through
RPDO1, a move by CSP targets one per SYNC, faults by EMCY, the heartbeats both ways.
"""

import itertools
import math
import os
import threading
import time

import canopen
import pytest

from motor_drive.canbus.device import DriveDevice
from motor_drive.canbus.dictionary import COUNTS
from motor_drive.canbus.host import DriveHost, HostConfig
from motor_drive.canbus.simulated_axis import SimulatedAxis
from motor_drive.core.cia402 import State
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import load_scenario
from motor_drive.tools.scenarios import resolve_scenario

_CHANNELS = itertools.count()
QUIET = {'load': {'coulomb': 0.0, 'static': 0.0}, 'motor': {'K_C': 0.0},
         'plant': {'ripple_amplitude': 0.0}}


class Pair:
    """The drive device and the host on a virtual channel of their own."""

    def __init__(self, overrides=None, **host) -> None:
        channel = f'motor_drive_host_{os.getpid()}_{next(_CHANNELS)}'
        cfg = load_scenario(resolve_scenario('z_sinusoid'), overrides or QUIET)
        self.nets = [canopen.Network(), canopen.Network()]
        for net in self.nets:
            net.connect(interface='virtual', channel=channel)
        self.device = DriveDevice(self.nets[0], 5, SimulatedAxis(cfg), unit='rad')
        self.host = DriveHost(self.nets[1], HostConfig(**host))
        self.counts = COUNTS['rad']

    def run(self, cycles: int, target=None) -> None:
        """``cycles`` lock-step bus periods; ``target(k)`` in rad, else the actual position."""
        for k in range(cycles):
            fb = self.host.feedback
            goal = target(k) * self.counts if target else fb.position
            assert self.host.cycle(goal), f'no answer to SYNC {k}'

    def close(self) -> None:
        self.host.close()
        self.device.close()
        for net in self.nets:
            net.disconnect()


@pytest.fixture
def pair():
    p = Pair()
    yield p
    p.close()


def test_the_host_enables_the_drive_and_moves_it_by_csp(pair):
    host = pair.host
    host.configure()
    assert pair.device.node.nmt.state == 'OPERATIONAL'
    assert pair.device.node.sdo[0x1016][1].raw == 1 << 16 | 200
    host.sm.request(State.OPERATION_ENABLED)
    pair.run(5)                                    # 2, 3, 4: one step per cycle
    assert pair.device.sm.state is State.OPERATION_ENABLED and host.sm.reached
    x0 = host.feedback.position / pair.counts
    pair.run(800, lambda k: x0 + 0.2 * min(k / 400, 1.0))   # a ramp, then held 0.4 s
    actual = host.feedback.position / pair.counts
    assert actual == pytest.approx(x0 + 0.2, abs=math.radians(0.1))
    assert host.feedback.cycles == host.sent_cycles == pair.device.cycles
    host.sm.request(State.SWITCH_ON_DISABLED)
    pair.run(2)
    assert not pair.device.sm.output_enabled


def test_a_drive_fault_arrives_as_emcy_and_holds_until_recover():
    p = Pair({**QUIET, 'mrps': {'failure': 'nan', 'failure_time': 0.05}})
    try:
        p.host.configure()
        p.host.sm.request(State.OPERATION_ENABLED)
        p.run(100)
        assert _wait_for(lambda: p.host.emcy)
        assert [code for code, _t in p.host.emcy] == [0x7300]
        assert p.host.state is State.FAULT
        p.run(20)                                   # asked to enable: the fault holds
        assert p.host.state is State.FAULT and not p.device.sm.output_enabled
        p.host.sm.recover()
        p.run(3)
        assert p.device.sm.log[-3][0] == 15         # the reset reached the drive
        assert p.host.state is State.FAULT          # and the dead sensor faulted it again
    finally:
        p.close()


def test_a_mapping_without_the_cyclic_data_is_refused_by_name(pair):
    mapping = pair.device.node.sdo[0x1A01]          # TPDO2: velocity, torque
    mapping[0].raw = 0                              # the drive maps nothing there
    with pytest.raises(ConfigError, match=r'drive 5: its PDO mapping lacks TPDO2 606Ch'):
        pair.host.configure()


def test_a_drive_that_boots_after_the_host_began_is_configured():
    """
    Before: the host sent its first SDO at once, and a drive booting 144 ms later (a
    loaded machine) never answered it: configure failed after the SDO timeout. The host
    now waits for the drive's boot-up, then configures it.
    """
    channel = f'motor_drive_host_{os.getpid()}_{next(_CHANNELS)}'
    nets = [canopen.Network(), canopen.Network()]
    for net in nets:
        net.connect(interface='virtual', channel=channel)
    host = DriveHost(nets[1], HostConfig(sdo_timeout=0.3))
    done = []
    thread = threading.Thread(target=lambda: done.append(host.configure() or 'ok'))
    thread.start()
    time.sleep(0.5)                 # the host is waiting; the drive is not yet on the bus
    assert thread.is_alive() and not done
    cfg = load_scenario(resolve_scenario('z_sinusoid'), QUIET)
    device = DriveDevice(nets[0], 5, SimulatedAxis(cfg), unit='rad')
    try:
        thread.join(30.0)
        assert done == ['ok'] and device.node.nmt.state == 'OPERATIONAL'
    finally:
        host.close()
        device.close()
        for net in nets:
            net.disconnect()


def test_a_drive_that_never_boots_is_named():
    channel = f'motor_drive_host_{os.getpid()}_{next(_CHANNELS)}'
    net = canopen.Network()
    net.connect(interface='virtual', channel=channel)
    try:
        host = DriveHost(net, HostConfig(sdo_timeout=0.2, boot_timeout=1.0))
        with pytest.raises(ConfigError, match=r'drive 5: not on the bus within 1 s'):
            host.configure()
    finally:
        net.disconnect()


def test_a_silent_drive_is_reported_lost_after_its_timeout():
    p = Pair(drive_timeout=0.3)
    try:
        p.host.configure()
        assert _wait_for(lambda: p.host.drive_seen is not None)
        assert p.host.drive_lost() == ''
        p.device.node.sdo[0x1017].raw = 0          # the drive stops beating
        p.device.node.nmt.stop_heartbeat()
        assert _wait_for(lambda: p.host.drive_lost())
        assert 'drive 5: no heartbeat or TPDO for' in p.host.drive_lost()
        assert time.monotonic() - p.host.drive_seen > 0.3
    finally:
        p.close()


def test_a_silent_host_faults_the_drive(pair):
    """The host stops beating while the drive is enabled: 8130h within 0x1016's 200 ms."""
    pair.host.configure()
    pair.host.sm.request(State.OPERATION_ENABLED)
    pair.run(5)
    pair.host.close()                              # its heartbeat stops
    assert _wait_for(lambda: pair.host.emcy)
    assert [code for code, _t in pair.host.emcy] == [0x8130]
    assert pair.device.sm.state is State.FAULT


def _wait_for(predicate, timeout: float = 30.0):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


def test_the_host_drives_the_device_from_its_eds(tmp_path):
    """The device's dictionary written as an EDS (as a vendor ships one), read by the host."""
    import subprocess
    import sys
    eds = tmp_path / 'drive.eds'
    subprocess.run([sys.executable, '-m', 'motor_drive.tools.can_device', '--write-eds',
                    str(eds)], check=True, capture_output=True)
    p = Pair(eds=str(eds))
    try:
        p.host.configure()
        p.host.sm.request(State.OPERATION_ENABLED)
        p.run(5)
        assert p.device.sm.state is State.OPERATION_ENABLED
    finally:
        p.close()


def test_a_missing_eds_is_named():
    with pytest.raises(ConfigError, match=r"host.eds = 'nope.eds': no such file"):
        DriveHost(canopen.Network(), HostConfig(eds='nope.eds'))
