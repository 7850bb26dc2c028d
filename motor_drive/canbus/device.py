"""
motor_drive as a CiA 402 device on a CANopen bus (canopen's LocalNode): the object
dictionary of ``dictionary``, the state machine of ``core.cia402`` behind the controlword
and statusword, heartbeat, EMCY on a drive fault, and SDO writes checked against each
object's range (an out-of-range value is refused with the CiA 301 abort code, 0609 0031h
too high or 0609 0032h too low), a watchdog on the host's heartbeat (0x1016): lost
while the output is enabled, it is a drive fault (8130h), the following-error watch
(0x6065/0x6066, 8611h), and profile position (0x6060 = 1, core.profile_position) beside
cyclic synchronous position. Behind it, an axis
(``SimulatedAxis``: the simulated sensorless drive) that ``step(dt)`` advances by one bus
cycle. SDO, SYNC and the watchdog run on different threads: one lock orders them.
"""

import threading
import time

import canopen
from canopen.sdo import SdoAbortedError

from motor_drive.canbus.dictionary import COUNTS, drive_dictionary
from motor_drive.core.cia402 import Cia402, State
from motor_drive.core.profile_position import ProfilePosition

__all__ = ['DriveDevice', 'EMCY_CODES', 'ABORT_TOO_HIGH', 'ABORT_TOO_LOW']

ABORT_TOO_HIGH, ABORT_TOO_LOW = 0x06090031, 0x06090032
# EMCY error codes (CiA 402 Table 14 / CiA 301), by the words of the drive's fault, the
# first that matches ("estimator: position sensor: ..." is a sensor fault)
EMCY_CODES = (('sensor', 0x7300), ('current', 0x2310), ('start-up', 0x8A00),
              ('standstill', 0x8A00), ('estimator', 0x8611), ('lock', 0x8611))
GENERIC_FAULT = 0x1000
HEARTBEAT_LOST = 0x8130         # CiA 301: life guard / heartbeat error
FOLLOWING_ERROR = 0x8611        # CiA 402: following error
FOLLOWING_WINDOW = {'rad': 2000, 'm': 10000}      # increments (0x6065)
WATCH_PERIOD = 0.01             # s between the watchdog's looks
STALL = 0.1                     # s: a look this much late means the process had stopped


def emcy_code(reason: str) -> int:
    """The EMCY code of a fault: following/estimation 8611h, current 2310h, sensor 7300h."""
    text = reason.lower()
    return next((code for word, code in EMCY_CODES if word in text), GENERIC_FAULT)


class DriveDevice:
    """The drive at ``node_id`` on ``network`` (a connected canopen.Network)."""

    def __init__(self, network, node_id: int, axis, unit: str = 'rad') -> None:
        self.axis = axis
        self.counts = COUNTS[unit]
        self.node = canopen.LocalNode(node_id, drive_dictionary(node_id))
        network.add_node(self.node)
        for pdo in (self.node.rpdo, self.node.tpdo):
            pdo.read(from_od=True)
        self.node.rpdo.subscribe()
        network.subscribe(self.node.sdo[0x1005].raw, self._on_sync)
        self.cycles = 0
        # the following-error window by the unit: 0.31 rad of a rotor, 10 mm of a glider
        # (the ETEL's LQ loop lags 2.2 mm at 0.1 m/s)
        self.node.sdo[0x6065].raw = FOLLOWING_WINDOW[unit]
        self.sm = Cia402(self.node.sdo[0x605A].raw)
        self.pp = ProfilePosition()          # 0x6060 = 1
        self.cw = 0                          # the last controlword
        self.target = axis.target            # 0x607A, in the unit of position
        self._following_since = 0.0          # s beyond the following-error window
        self.node.add_read_callback(self._read)
        self.node.add_write_callback(self._write)
        self.sm.booted()
        self.emcy_sent = []
        self.lock = threading.RLock()
        self.network = network
        self.host_seen = {}          # host node id -> monotonic time of its last heartbeat
        self._stop = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, daemon=True)
        self._watchdog.start()
        # CiA 301 boot-up: the boot-up message, then PRE-OPERATIONAL, heartbeat (0x1017)
        self.node.nmt.state = 'INITIALISING'
        self.node.nmt.state = 'PRE-OPERATIONAL'

    def close(self) -> None:
        """Stop the watchdog (the network is the caller's)."""
        self._stop.set()
        self._watchdog.join(1.0)

    def _on_heartbeat(self, can_id: int, _data, _timestamp) -> None:
        self.host_seen[can_id - 0x700] = time.monotonic()

    def _watch(self) -> None:
        """
        CiA 301 heartbeat consumer: the host silent for longer than 0x1016 -> fault.

        Only time this process ran counts: after a stall of its own (a look later than
        WATCH_PERIOD + STALL; a drive's firmware never stalls, a simulated drive's process
        on a loaded machine does), the silence counts from the stall's end, so that the
        beats the bus queued meanwhile are read before the host is judged (a busy soak
        faulted the drive 0.1 s after its process had stalled 1.3 s).
        """
        last = awake_since = time.monotonic()
        while not self._stop.wait(WATCH_PERIOD):
            now = time.monotonic()
            if now - last > WATCH_PERIOD + STALL:
                awake_since = now
            last = now
            entry = self.node.sdo[0x1016][1].raw
            host, limit = entry >> 16 & 0x7F, (entry & 0xFFFF) / 1e3
            if not limit or not self.sm.output_enabled:
                continue
            seen = self.host_seen.get(host)
            if seen is None:
                continue            # CiA 301: the watch starts with the first heartbeat
            silent = now - max(seen, awake_since)
            if silent > limit:
                with self.lock:
                    self._drive_fault(HEARTBEAT_LOST, f'heartbeat of the host (node {host}) '
                                      f'lost: silent {silent:.3f} s > {limit:.3f} s (0x1016)')

    def _read(self, index: int, subindex: int, od):
        axis = self.axis
        values = {0x6041: self._statusword, 0x603F: lambda: self.sm.error_code,
                  0x1001: lambda: 0x01 if self.sm.error_code else 0,
                  0x6061: lambda: self.node.sdo[0x6060].raw,
                  0x6064: lambda: round(axis.position * self.counts),
                  0x606C: lambda: round(axis.velocity * self.counts),
                  0x6077: lambda: round(axis.torque / (self.node.sdo[0x6076].raw * 1e-6)),
                  0x2000: lambda: axis.ekf_status, 0x2001: lambda: axis.load}
        return values[index]() if index in values else None

    def _mode(self) -> int:
        return self.node.sdo[0x6060].raw

    def _statusword(self) -> int:
        word = self.sm.statusword
        if self._mode() == 1 and self.sm.state is State.OPERATION_ENABLED:
            word |= self.pp.bits(self.axis.position, self.node.sdo[0x6067].raw / self.counts)
        return word

    def _write(self, index: int, subindex: int, od, data: bytes) -> None:
        if index == 0x1017:
            return                       # the NMT slave's own callback handles it
        value = od.decode_raw(data)
        if od.max is not None and value > od.max:
            raise SdoAbortedError(ABORT_TOO_HIGH)
        if od.min is not None and value < od.min:
            raise SdoAbortedError(ABORT_TOO_LOW)
        self._apply(index, value)

    def _apply(self, index: int, value: int) -> None:
        """A written value takes effect (by SDO now, by the synchronous RPDO at SYNC)."""
        with self.lock:
            self._apply_locked(index, value)

    def _apply_locked(self, index: int, value: int) -> None:
        if index == 0x1016:              # watch this host's heartbeat from now on
            self.network.subscribe(0x700 + (value >> 16 & 0x7F), self._on_heartbeat)
        elif index == 0x6040:
            self.cw = value
            was = self.sm.state
            self.sm.controlword(value)
            if was is State.FAULT and self.sm.state is not State.FAULT:
                self.axis.clear_fault()      # transition 15: the drive tries again
        elif index == 0x607A:
            self.target = value / self.counts
            if self._mode() != 1:         # cyclic synchronous: the target is the reference
                self.axis.target = self.target
        elif index == 0x605A:
            self.sm.quick_stop_option = value

    def _on_sync(self, _can_id, _data, _timestamp) -> None:
        """SYNC: apply the RPDOs received, run one cycle (0x1006), send the TPDOs."""
        for rpdo in self.node.rpdo.values():
            if rpdo.enabled and rpdo.is_received:
                for var in rpdo:
                    self._apply(var.index, var.raw)
        try:
            self.step(self.node.sdo[0x1006].raw * 1e-6)
        except Exception as exc:        # a drive that breaks faults; the bus still answers
            with self.lock:
                self._drive_fault(GENERIC_FAULT, f'drive cycle failed: {exc!r}')
        for tpdo in self.node.tpdo.values():
            if tpdo.enabled:
                for var in tpdo:
                    var.raw = self._read(var.index, 0, var.od)
                tpdo.transmit()

    def step(self, dt: float) -> None:
        """One bus cycle: run the axis, turn its fault into the fault reaction and an EMCY."""
        with self.lock:
            self.cycles += 1
            enabled = self.sm.state is State.OPERATION_ENABLED
            if self._mode() == 1:            # profile position: the drive plans the move
                self._profile_position(dt, enabled)
            self.axis.advance(dt, enabled)
            if self.axis.fault:
                self._drive_fault(emcy_code(self.axis.fault), self.axis.fault)
            self._watch_following(dt, enabled)
            if self.sm.state is State.QUICK_STOP_ACTIVE:
                self.sm.stopped()        # the output is cut at once: the braking is done

    def _watch_following(self, dt: float, enabled: bool) -> None:
        """CiA 402: |demand - actual| beyond 0x6065 for longer than 0x6066 -> 8611h."""
        sdo = self.node.sdo
        error = abs(self.axis.target - self.axis.position) * self.counts
        if not enabled or error <= sdo[0x6065].raw:
            self._following_since = 0.0
            return
        self._following_since += dt
        if self._following_since * 1e3 > sdo[0x6066].raw:
            self._drive_fault(FOLLOWING_ERROR, f'following error: {error:.0f} increments > '
                              f'{sdo[0x6065].raw} for {self._following_since * 1e3:.0f} ms '
                              f'(0x6065, 0x6066)')

    def _profile_position(self, dt: float, enabled: bool) -> None:
        if not enabled:
            self.pp.reset(self.axis.position)
            return
        sdo = self.node.sdo
        self.pp.update(self.cw, self.target, sdo[0x6081].raw / self.counts,
                       sdo[0x6083].raw / self.counts)
        self.axis.target = self.pp.reference(dt, self.axis.position)

    def _drive_fault(self, code: int, reason: str) -> None:
        """Fault reaction (13, then 14: the output is cut at once) and EMCY, once."""
        if self.sm.state in (State.FAULT, State.FAULT_REACTION_ACTIVE):
            return
        self.sm.fault(code, reason)
        self.node.emcy.send(code, 0x01)
        self.emcy_sent.append(code)
        self.sm.stopped()
