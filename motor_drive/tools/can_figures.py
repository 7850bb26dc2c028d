"""
Figures of a run over the CAN bus: the SYNC period held and the SYNC -> TPDO1 round trip
from the BLF log (python-can's reader), what crossed the bus in each cycle, and the tracking
of a move against its reference.
"""

import math
import struct

import can
import numpy as np

__all__ = ['bus_cycles', 'bus_figures', 'tracking_figures']


def _p(values, q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else math.nan


def bus_cycles(blf_path, node_id: int) -> dict:
    """
    Each SYNC of the host's log with the RPDO1 sent before it (controlword, target) and the
    TPDO1 answered after it (statusword, position actual), in increments; a cycle without
    its answer ends the arrays (CiA 402 default mapping: RPDO1 6040h + 607Ah, TPDO1 6041h +
    6064h, little-endian).
    """
    rows, rpdo = [], (0, 0)
    # in time order, not the file's: a sent frame is written once its send returned, and
    # the answer to it can be written before that (seen on a loaded machine); its stamp
    # is taken before it leaves (canbus.bus), an answer's when it arrives
    frames = sorted(can.BLFReader(str(blf_path)), key=lambda f: f.timestamp)
    for f in frames:
        if f.arbitration_id == 0x200 + node_id and not f.is_rx:
            rpdo = struct.unpack_from('<Hi', bytes(f.data))
        elif f.arbitration_id == 0x80 and not f.is_rx:
            rows.append([*rpdo, None, None])
        elif f.arbitration_id == 0x180 + node_id and f.is_rx and rows and rows[-1][2] is None:
            rows[-1][2:] = struct.unpack_from('<Hi', bytes(f.data))
    n = next((i for i, r in enumerate(rows) if r[2] is None), len(rows))
    a = np.array(rows[:n], dtype=np.int64).reshape(-1, 4)
    return {'controlword': a[:, 0], 'target': a[:, 1], 'statusword': a[:, 2],
            'position': a[:, 3]}


def bus_figures(blf_path, node_id: int, period: float = 1e-3) -> dict:
    """SYNC periods (wall) and SYNC -> TPDO1 round trips of the host's log, in ms."""
    frames = list(can.BLFReader(str(blf_path)))
    syncs = np.array([f.timestamp for f in frames if f.arbitration_id == 0x80 and not f.is_rx])
    answers = np.array([f.timestamp for f in frames
                        if f.arbitration_id == 0x180 + node_id and f.is_rx])
    trips = []
    for i, t in enumerate(syncs):
        end = syncs[i + 1] if i + 1 < len(syncs) else math.inf
        j = np.searchsorted(answers, t)
        if j < len(answers) and answers[j] < end:
            trips.append(answers[j] - t)
    periods = np.diff(syncs)
    span = syncs[-1] - syncs[0] if len(syncs) > 1 else math.nan
    return {'cycles': int(len(syncs)), 'frames': len(frames),
            'period_ms_p50': 1e3 * _p(periods, 50), 'period_ms_p99': 1e3 * _p(periods, 99),
            'real_time_ratio': (len(syncs) - 1) * period / span,
            'round_trip_ms_p50': 1e3 * _p(trips, 50), 'round_trip_ms_p99': 1e3 * _p(trips, 99),
            'all_answered': len(trips) == len(syncs),
            'answered_in_cycle': len(trips) / len(syncs) if len(syncs) else math.nan}


def tracking_figures(t, position, reference, t_move: float, period: float,
                     max_lag: int = 50) -> dict:
    """
    Tracking of ``position`` (rad, at times t) against ``reference(t)``: rms and max error
    during the move, the error at the end, and the lag (cycles) that fits best.
    """
    t, x = np.asarray(t), np.asarray(position)
    ref = np.array([reference(ti) for ti in t])
    moving = t <= t_move
    err = x - ref

    def rms_at(lag: int) -> float:
        shifted = np.array([reference(ti - lag * period) for ti in t[moving]])
        return float(np.sqrt(np.mean((x[moving] - shifted) ** 2)))
    lag = min(range(max_lag + 1), key=rms_at)
    return {'rms_deg': math.degrees(float(np.sqrt(np.mean(err[moving] ** 2)))),
            'max_deg': math.degrees(float(np.max(np.abs(err[moving])))),
            'final_deg': math.degrees(abs(float(err[-1]))), 'lag_cycles': int(lag),
            'samples': int(len(t))}
