"""The bus log read back (tools.can_figures): cycles paired by when frames crossed the bus."""

import struct

import can

from motor_drive.tools.can_figures import bus_cycles


def _frame(t: float, can_id: int, data: bytes, rx: bool) -> can.Message:
    return can.Message(timestamp=t, arbitration_id=can_id, data=data, is_rx=rx,
                       is_extended_id=False)


def test_an_answer_written_before_its_sync_is_paired_with_it(tmp_path):
    """
    Seen on a loaded machine: a send is written to the log once it returned, and the drive's
    answer to it can be written first. Before: the cycles ended at the first such SYNC
    (124 of 613), and the replay compared shifted cycles. The stamps are in bus order.
    """
    path = tmp_path / 'can.blf'
    writer = can.BLFWriter(str(path))
    rows = []
    for k in range(3):
        t = 1.0 + 1e-3 * k
        target, status, actual = 100 * k, 0x37, 100 * k - 5
        rpdo = _frame(t, 0x205, struct.pack('<Hi', 0x0F, target), rx=False)
        sync = _frame(t + 1e-5, 0x80, b'', rx=False)
        answer = _frame(t + 4e-4, 0x185, struct.pack('<Hi', status, actual), rx=True)
        # the file's order: the answer first for the middle cycle
        for f in ((rpdo, answer, sync) if k == 1 else (rpdo, sync, answer)):
            writer.on_message_received(f)
        rows.append((target, status, actual))
    writer.stop()
    cycles = bus_cycles(path, 5)
    assert list(zip(cycles['target'], cycles['statusword'], cycles['position'])) == rows
