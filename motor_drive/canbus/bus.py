"""
The CAN bus of a process (python-can, configured from YAML) as a canopen Network, with
every frame both ways written to a BLF file when asked (python-can's BLF writer: lossless,
ROS_SETUP.md). A pty pair made by socat carries a bus between two processes here
(``slcan`` or ``serial``); ``socketcan`` is the choice for real hardware; ``virtual``
connects buses inside one process.
"""

import dataclasses
import pathlib
import threading
import time

import can
import canopen

from motor_drive.core.config import check_fields, spec

__all__ = ['BusConfig', 'open_network']


@dataclasses.dataclass(frozen=True)
class BusConfig:
    interface: str = dataclasses.field(default='virtual', metadata=spec(
        choices=('virtual', 'slcan', 'serial', 'socketcan'),
        doc="python-can interface ('socketcan' on real hardware)"))
    channel: str = dataclasses.field(default='motor_drive', metadata=spec(
        doc='python-can channel: a virtual name, a serial port (pty), a socketcan device'))
    bitrate: int = dataclasses.field(default=1000000, metadata=spec(
        'bit/s', ge=10000, le=1000000))
    log: str = dataclasses.field(default='', metadata=spec(
        doc="BLF file for every frame both ways ('' none)"))

    def __post_init__(self) -> None:
        check_fields(self)

    def bus_args(self) -> dict:
        args = {'interface': self.interface, 'channel': self.channel}
        if self.interface in ('slcan', 'socketcan'):
            args['bitrate'] = self.bitrate
        return args


class _LockedWriter(can.Listener):
    """One BLF writer fed from the receive thread and from every sender."""

    def __init__(self, path: pathlib.Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = can.BLFWriter(str(path))
        self.lock = threading.Lock()

    def on_message_received(self, msg: can.Message) -> None:
        self.write(msg)

    def stop(self) -> None:
        """Complete the file (once: the notifier stops its listeners too)."""
        with self.lock:
            if self.writer is not None:
                self.writer.stop()
                self.writer = None

    def write(self, msg: can.Message) -> None:
        with self.lock:
            if self.writer is not None:
                self.writer.on_message_received(msg)


def open_network(cfg: BusConfig):
    """Return (connected canopen.Network, close()); ``close`` also completes the log."""
    network = canopen.Network()
    writer = None
    if cfg.log:
        writer = _LockedWriter(pathlib.Path(cfg.log))
        network.listeners.append(writer)
    network.connect(**cfg.bus_args())
    if writer is not None:
        send = network.bus.send

        def logged_send(msg, timeout=None):
            # stamped as it leaves: a send can return late (the GIL, a full pty buffer),
            # after the answer to it arrived
            stamp = time.time()
            send(msg, timeout)
            writer.write(can.Message(
                timestamp=stamp, arbitration_id=msg.arbitration_id,
                is_extended_id=msg.is_extended_id, data=msg.data, is_rx=False,
                channel=msg.channel))
        network.bus.send = logged_send

    def close() -> None:
        network.disconnect()           # stops the notifier, and with it the log
        if writer is not None:
            writer.stop()
    return network, close
