"""
motor_drive as a CiA 402 device, driven by a CANopen master no one here wrote: canopen's
BaseNode402 on a python-can virtual bus (one process, ROS_SETUP.md), the simulated drive
behind the device.
"""

import itertools
import logging
import math
import os
import threading
import time

import can
import canopen
from canopen.sdo import SdoAbortedError
import pytest

from motor_drive.canbus.device import ABORT_TOO_HIGH, DriveDevice
from motor_drive.canbus.dictionary import COUNTS, drive_dictionary
from motor_drive.canbus.bus import BusConfig, open_network
from motor_drive.canbus.simulated_axis import SimulatedAxis
from motor_drive.core.cia402 import State
from motor_drive.core.scenario import load_scenario
from motor_drive.tools.scenarios import resolve_scenario

NODE = 5
# the statusword and controlword go by SDO here (no PDO mapped yet): canopen warns per read
logging.getLogger('canopen.profiles.p402').setLevel(logging.ERROR)
_CHANNELS = itertools.count()


def _bus(overrides=None, log=''):
    """
    A master and the device on a virtual channel of their own; Zhou's stepper behind; the
    master's traffic, both ways, to the BLF file ``log`` if given.
    """
    channel = f'motor_drive_test_{os.getpid()}_{next(_CHANNELS)}'
    cfg = load_scenario(resolve_scenario('z_sinusoid'), overrides or {})
    dev_net = canopen.Network()
    dev_net.connect(interface='virtual', channel=channel)
    master_net, close_master = open_network(BusConfig('virtual', channel, log=str(log)))
    master_net.close_log = close_master
    device = DriveDevice(dev_net, NODE, SimulatedAxis(cfg), unit='rad')
    master = canopen.BaseNode402(NODE, drive_dictionary(NODE))
    master_net.add_node(master)
    # canopen's own waits (SDO 0.3 s, statusword 0.2-0.8 s) are tighter than this machine
    # gives with both cores busy: seconds instead
    master.sdo.RESPONSE_TIMEOUT = 10.0
    master.TIMEOUT_CHECK_TPDO = master.TIMEOUT_SWITCH_STATE_SINGLE = 10.0
    master.TIMEOUT_SWITCH_STATE_FINAL = 30.0
    return device, master, (dev_net, master_net, channel)


def _heartbeat_says(master, state: str, timeout: float = 10.0) -> bool:
    """Wait for a heartbeat with ``state`` (one sent before the command may come first)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if master.nmt.wait_for_heartbeat(timeout=timeout) == state:
            return True
    return False


@pytest.fixture
def bus():
    # no dry friction and no detent: their hunting at rest (+-0.4-0.6 deg under the PID,
    # Table 5.1's figures) is not this test's
    device, master, nets = _bus({'load': {'coulomb': 0.0, 'static': 0.0},
                                 'motor': {'K_C': 0.0}, 'plant': {'ripple_amplitude': 0.0}})
    yield device, master, nets
    _close(device, nets)


def _close(device, nets) -> None:
    device.close()
    nets[0].disconnect()
    nets[1].close_log()


def test_canopens_master_enables_the_drive_and_it_moves_to_the_target(bus):
    device, master, _nets = bus
    master.nmt.state = 'OPERATIONAL'
    assert _heartbeat_says(master, 'OPERATIONAL')
    assert master.state == 'SWITCH ON DISABLED'
    master.state = 'OPERATION ENABLED'          # BaseNode402's own walk: 2, 3, 4
    assert [t for t, _ in device.sm.log] == [1, 2, 3, 4]
    target = 0.3                                  # rad
    master.sdo[0x607A].raw = round(target * COUNTS['rad'])
    for _ in range(800):                          # 0.8 s of 1 ms bus cycles
        device.step(1e-3)
    actual = master.sdo[0x6064].raw / COUNTS['rad']
    assert actual == pytest.approx(target, abs=math.radians(0.1))
    assert master.sdo[0x2000].raw == 1                       # EKF tracking
    master.state = 'SWITCH ON DISABLED'
    assert not device.sm.output_enabled


def test_an_sdo_write_out_of_range_is_aborted_with_its_code(bus):
    _device, master, _nets = bus
    with pytest.raises(SdoAbortedError) as err:
        master.sdo[0x605A].raw = 9                # quick stop option codes are 0..8
    assert err.value.code == ABORT_TOO_HIGH
    with pytest.raises(SdoAbortedError) as err:
        master.sdo[0x6041].raw = 0                # the statusword is read-only
    assert err.value.code == 0x06010002


def test_a_drive_fault_sends_emcy_and_latches_until_a_fault_reset():
    device, master, nets = _bus({'mrps': {'failure': 'nan', 'failure_time': 0.05}})
    try:
        master.nmt.state = 'OPERATIONAL'
        master.state = 'OPERATION ENABLED'
        for _ in range(80):
            device.step(1e-3)
        deadline = time.monotonic() + 10.0
        while not master.emcy.log and time.monotonic() < deadline:
            time.sleep(0.01)
        assert [e.code for e in master.emcy.log] == [0x7300]     # the sensor fault
        assert master.state == 'FAULT' and master.sdo[0x603F].raw == 0x7300
        master.controlword = 0x0F                       # enable: refused in FAULT
        assert master.state == 'FAULT' and not device.sm.output_enabled
        master.controlword = 0x80                       # fault reset
        assert master.state == 'SWITCH ON DISABLED'
        master.state = 'OPERATION ENABLED'
        device.step(1e-3)                               # the sensor is still dead
        assert master.state == 'FAULT'
    finally:
        _close(device, nets)


class Cycle:
    """The host's bus cycle, lock-step: RPDO1, SYNC, then wait for the drive's TPDO1."""

    def __init__(self, master, network) -> None:
        self.master, self.network = master, network
        self.count = 0
        self.running = True
        self.answered = threading.Event()       # set by TPDO1's arrival: no lost wake-up
        master.tpdo[1].add_callback(lambda _map: self.answered.set())
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while self.running:
            self.answered.clear()
            self.master.rpdo[1].transmit()
            self.network.sync.transmit()
            self.answered.wait(timeout=5.0)
            self.count += 1

    def wait(self, cycles: int) -> None:
        end = self.count + cycles
        while self.count < end:
            time.sleep(0.005)

    def stop(self) -> None:
        self.running = False
        self.thread.join(10.0)


def test_cyclic_synchronous_position_over_pdos_and_sync(tmp_path):
    """
    BaseNode402 reads the PDO mapping from the drive (setup_402_state_machine), enables it
    through RPDO1's controlword, and one target per SYNC moves the axis; TPDO1/2 report it.
    The host's traffic goes to a BLF file that python-can's reader reads back frame by frame.
    """
    log = tmp_path / 'can.blf'
    device, master, nets = _bus({'load': {'coulomb': 0.0, 'static': 0.0},
                                 'motor': {'K_C': 0.0}, 'plant': {'ripple_amplitude': 0.0}},
                                log=log)
    cycle = None
    try:
        master.nmt.state = 'PRE-OPERATIONAL'
        master.setup_402_state_machine()                   # the mapping, read by SDO
        assert 0x6041 in master.tpdo_values and 0x6040 in master.rpdo_pointers
        master.nmt.state = 'OPERATIONAL'
        cycle = Cycle(master, nets[1])
        master.state = 'OPERATION ENABLED'
        master.rpdo[1]['Target position'].raw = round(0.2 * COUNTS['rad'])
        cycle.wait(800)                                    # 0.8 s at 1 ms per SYNC
        cycle.stop()
        nets[1].close_log()                                # the log is complete
        frames = list(can.BLFReader(str(log)))
        ids = [f.arbitration_id for f in frames]
        # every SYNC was answered by TPDO1 and TPDO2, and every RPDO1 logged
        assert ids.count(0x80) == cycle.count >= 800
        assert ids.count(0x185) == ids.count(0x285) == ids.count(0x205) == cycle.count
        actual = master.tpdo[1]['Position actual value'].raw / COUNTS['rad']
        assert actual == pytest.approx(0.2, abs=math.radians(0.1))
        # at rest, within the noise of the filter's speed (0.18 rad/s rms, README)
        assert abs(master.tpdo[2]['Velocity actual value'].raw) < COUNTS['rad'] * 1.0
        assert device.cycles >= 800
    finally:
        if cycle is not None:
            cycle.stop()
        _close(device, nets)


def _wait_for(predicate, timeout: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


def test_a_silent_host_faults_the_drive_after_its_heartbeat_time(bus):
    """
    Issue 11 §3: heartbeat lost -> the drive's safe state. The host (node 1) beats every
    50 ms; the drive watches it with 500 ms (0x1016; ten beats, so a busy machine's thread
    jitter is no silence); the host falls silent: EMCY 8130h and FAULT, not before 500 ms.
    """
    device, master, nets = bus
    beat = nets[1].send_periodic(0x701, [0x05], 0.05)
    master.sdo[0x1016][1].raw = 1 << 16 | 500
    master.nmt.state = 'OPERATIONAL'
    master.state = 'OPERATION ENABLED'
    time.sleep(1.0)                                    # beating: no fault
    assert device.sm.state is State.OPERATION_ENABLED
    beat.stop()
    assert _wait_for(lambda: master.emcy.log)
    assert time.monotonic() - device.host_seen[1] >= 0.5   # counted from the last beat
    assert [e.code for e in master.emcy.log] == [0x8130]
    assert master.state == 'FAULT' and not device.sm.output_enabled
    assert 'heartbeat of the host (node 1) lost' in device.sm.reason
