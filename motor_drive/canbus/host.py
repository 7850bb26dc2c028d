"""
The host's side of a CiA 402 drive on a CANopen bus (canopen's RemoteNode): any vendor's
drive that has the standard objects. ``configure`` reads the drive's PDO mapping by SDO and
checks it carries the cyclic data, sets the drive's watch on the host's heartbeat (0x1016),
the cycle period (0x1006) and cyclic synchronous position (0x6060 = 8), and starts it
(NMT); then ``cycle(target)``
once per bus period sends RPDO1 (controlword, target) and SYNC. The drive's TPDOs, EMCY
and heartbeat arrive on python-can's thread and are kept as the latest feedback.

Lock-step (``wait_for_answer``): the next SYNC goes out only once the drive answered the
last one (TPDO1), so a simulated drive slower than real time is not flooded; a real drive
is driven free-running on the host's clock.
"""

import dataclasses
import pathlib
import threading
import time

import canopen

from motor_drive.canbus.dictionary import drive_dictionary
from motor_drive.core.cia402 import State
from motor_drive.core.cia402_host import Cia402Host
from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['HostConfig', 'DriveHost', 'Feedback']

# what the host must find in the drive's PDO mapping: RPDO1 in, TPDO1 and TPDO2 out
NEEDED_RPDO = (0x6040, 0x607A)
NEEDED_TPDO = {1: (0x6041, 0x6064), 2: (0x606C, 0x6077)}
# the bus runs cyclic synchronous position (0x6060 = 8): a joint's velocity commands are
# integrated into the position target by the host (core.joint_command)
CSP = 8


@dataclasses.dataclass(frozen=True)
class HostConfig:
    node_id: int = dataclasses.field(default=5, metadata=spec('', ge=1, le=127,
                                                              doc="the drive's node id"))
    host_id: int = dataclasses.field(default=1, metadata=spec('', ge=1, le=127,
                                                              doc="the host's own node id"))
    period: float = dataclasses.field(default=1e-3, metadata=spec(
        's', ge=1e-4, le=1.0, doc='bus cycle (SYNC) period'))
    counts_per_unit: float = dataclasses.field(default=0.0, metadata=spec(
        'increments/unit', ge=0.0, doc='0: the drive unit default (1 um, 40 000/rev)'))
    host_heartbeat: float = dataclasses.field(default=0.05, metadata=spec(
        's', gt=0.0, le=10.0, doc="period of the host's heartbeat"))
    drive_watch: float = dataclasses.field(default=0.2, metadata=spec(
        's', ge=0.0, le=60.0, doc="the drive faults if the host's heartbeat is silent this "
        'long (0x1016; 0: not watched)'))
    drive_timeout: float = dataclasses.field(default=0.5, metadata=spec(
        's', gt=0.0, le=600.0, doc="the host reports the drive lost after this long "
        'without its heartbeat or a TPDO'))
    sdo_timeout: float = dataclasses.field(default=5.0, metadata=spec(
        's', gt=0.0, le=60.0, doc='SDO response timeout'))
    boot_timeout: float = dataclasses.field(default=60.0, metadata=spec(
        's', gt=0.0, le=3600.0, doc='configure waits this long for the drive to be on the '
        'bus (its boot-up, a heartbeat or an SDO answer)'))
    wait_for_answer: bool = True
    eds: str = dataclasses.field(default='', metadata=spec(
        doc="the drive's EDS file ('': the CiA 402 objects of motor_drive's dictionary)"))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass
class Feedback:
    """The drive's latest cyclic data, in its raw units, with the host's arrival time."""
    statusword: int = 0
    position: int = 0
    velocity: int = 0
    torque: int = 0
    ekf_status: int = 0           # 0x2000 (motor_drive drives: 1 tracking, 2 lost)
    load: float = float('nan')    # 0x2001, N m or N (nan: the drive does not map it)
    received: float = None        # monotonic time of the last TPDO1
    cycles: int = 0               # TPDO1s received


class DriveHost:
    """The drive ``cfg.node_id`` on ``network`` (connected), seen from the host."""

    def __init__(self, network, cfg: HostConfig, od=None) -> None:
        self.cfg, self.network = cfg, network
        self.node = canopen.RemoteNode(cfg.node_id, od or self._dictionary(cfg))
        self.node.sdo.RESPONSE_TIMEOUT = cfg.sdo_timeout
        network.add_node(self.node)
        self.sm = Cia402Host()
        self.feedback = Feedback()
        self.emcy = []                # (code, wall time) of every EMCY received
        self.malformed = []           # what was wrong with each malformed frame
        self.drive_seen = None        # monotonic time of the drive's last heartbeat
        self.effort_per_count = 1e-3  # N m (or N) per count of 0x6077
        self._answered = threading.Event()
        self._beating = threading.Event()     # the drive's boot-up or a heartbeat came
        self._heartbeat = None
        self.sent_cycles = 0

    @staticmethod
    def _dictionary(cfg: HostConfig):
        """The drive's object dictionary: its EDS (any vendor's), or the standard objects."""
        if not cfg.eds:
            return drive_dictionary(cfg.node_id)
        path = pathlib.Path(cfg.eds)
        if not path.is_file():
            raise ConfigError(f'host.eds = {cfg.eds!r}: no such file')
        return canopen.import_od(str(path), cfg.node_id)

    # --- set-up -------------------------------------------------------------------------
    def configure(self) -> None:
        """Map, watch, mode, start; raise ConfigError naming what the drive lacks."""
        node, cfg = self.node, self.cfg
        self.network.subscribe(0x700 + cfg.node_id, self._on_heartbeat)
        self._wait_for_drive()
        node.nmt.state = 'PRE-OPERATIONAL'
        node.tpdo.read()
        node.rpdo.read()
        self._check_mapping()
        node.sdo[0x1006].raw = round(cfg.period * 1e6)
        node.sdo[0x1016][1].raw = cfg.host_id << 16 | round(cfg.drive_watch * 1e3)
        node.sdo[0x6060].raw = CSP
        # 0x6077 counts 1/1000 of the rated torque 0x6076 (mN m, or mN on a linear axis)
        self.effort_per_count = node.sdo[0x6076].raw * 1e-3 / 1e3
        node.tpdo[1].add_callback(self._on_tpdo1)
        node.tpdo[2].add_callback(self._on_tpdo2)
        if 3 in node.tpdo and [v.index for v in node.tpdo[3]] == [0x2000, 0x2001]:
            node.tpdo[3].add_callback(self._on_tpdo3)      # a motor_drive drive's extras
        node.emcy.add_callback(lambda e: self.emcy.append((e.code, time.time())))
        self._heartbeat = self.network.send_periodic(0x700 + cfg.host_id, [0x05],
                                                     cfg.host_heartbeat)
        node.nmt.state = 'OPERATIONAL'
        self.feedback.statusword = node.sdo[0x6041].raw
        self.feedback.position = node.sdo[0x6064].raw

    def _wait_for_drive(self) -> None:
        """
        Configure a drive only once it is on the bus (CiA 302's boot-up wait): an SDO sent
        before the drive listens is lost, and its timeout then fails the configure (seen
        on a loaded machine: the boot-up came 144 ms after the host's first request). The
        drive is there at its boot-up or heartbeat, or, without a heartbeat, when it
        answers an SDO upload of 0x1000 (device type, CiA 301 mandatory).
        """
        deadline = time.monotonic() + self.cfg.boot_timeout
        while time.monotonic() < deadline:
            if self._beating.wait(min(1.0, max(0.0, deadline - time.monotonic()))):
                return
            try:
                self.node.sdo.upload(0x1000, 0)
                return
            except canopen.SdoAbortedError:
                return        # it answered: there, without a device type
            except canopen.SdoCommunicationError:
                pass          # not booted yet: its heartbeat, or the next upload
        raise ConfigError(f'drive {self.cfg.node_id}: not on the bus within '
                          f'{self.cfg.boot_timeout:g} s (no boot-up, heartbeat or SDO '
                          f'answer; host.boot_timeout)')

    def _check_mapping(self) -> None:
        rpdo = [v.index for v in self.node.rpdo[1]] if self.node.rpdo[1].enabled else []
        missing = [f'RPDO1 {i:04X}h' for i in NEEDED_RPDO if i not in rpdo]
        for n, needed in NEEDED_TPDO.items():
            mapped = [v.index for v in self.node.tpdo[n]] if self.node.tpdo[n].enabled else []
            missing += [f'TPDO{n} {i:04X}h' for i in needed if i not in mapped]
        if missing:
            raise ConfigError(f'drive {self.cfg.node_id}: its PDO mapping lacks '
                              f'{", ".join(missing)} (CiA 402 cyclic synchronous mapping)')

    def close(self) -> None:
        """Stop the host's heartbeat (the network is the caller's)."""
        if self._heartbeat is not None:
            self._heartbeat.stop()
            self._heartbeat = None

    # --- the cycle ----------------------------------------------------------------------
    def _well_formed(self, pdo, name: str) -> bool:
        """A TPDO whose length fits its mapping (else kept in ``malformed``, not read)."""
        expected = sum(var.length for var in pdo) // 8
        if len(pdo.data) == expected:
            return True
        self.malformed.append(f'{name} ({pdo.cob_id:03X}h) with {len(pdo.data)} bytes, '
                              f'its mapping has {expected}: ignored')
        return False

    def _on_tpdo1(self, pdo) -> None:
        if not self._well_formed(pdo, 'TPDO1'):
            return
        fb = self.feedback
        fb.statusword, fb.position = pdo[0].raw, pdo[1].raw
        fb.received, fb.cycles = time.monotonic(), fb.cycles + 1
        self._answered.set()

    def _on_tpdo2(self, pdo) -> None:
        if not self._well_formed(pdo, 'TPDO2'):
            return
        self.feedback.velocity, self.feedback.torque = pdo[0].raw, pdo[1].raw

    def _on_tpdo3(self, pdo) -> None:
        if not self._well_formed(pdo, 'TPDO3'):
            return
        self.feedback.ekf_status, self.feedback.load = pdo[0].raw, pdo[1].raw

    def _on_heartbeat(self, _can_id, _data, _timestamp) -> None:
        self.drive_seen = time.monotonic()
        self._beating.set()

    def cycle(self, target: float, answer_timeout: float = 10.0, bits: int = 0) -> bool:
        """
        One bus period: RPDO1 (the controlword of the walk with the mode's ``bits``,
        ``target`` in increments), SYNC; lock-step waits for the answer. False if it did
        not come in time.
        """
        rpdo = self.node.rpdo[1]
        rpdo[0].raw = self.sm.controlword(self.feedback.statusword) | bits
        rpdo[1].raw = round(target)
        self._answered.clear()
        rpdo.transmit()
        self.network.sync.transmit()
        self.sent_cycles += 1
        if not self.cfg.wait_for_answer:
            return True
        return self._answered.wait(answer_timeout)

    def drive_lost(self) -> str:
        """
        Why the drive counts as lost ('' while it beats or answers), by ``drive_timeout``:
        a TPDO counts as a sign of life too, so that a host whose own process stalled reads
        the drive's answer to its next SYNC before it judges the drive.
        """
        if self.drive_seen is None:
            return ''
        silent = time.monotonic() - max(self.drive_seen, self.feedback.received or 0.0)
        if silent > self.cfg.drive_timeout:
            return (f'drive {self.cfg.node_id}: no heartbeat or TPDO for {silent:.2f} s '
                    f'(> {self.cfg.drive_timeout} s)')
        return ''

    @property
    def state(self) -> State:
        return self.sm.state
