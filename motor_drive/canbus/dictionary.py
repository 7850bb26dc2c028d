"""
The object dictionary of motor_drive as a CiA 402 servo drive (CiA 301 communication
objects, the CiA 402 drive objects, two manufacturer objects), built with canopen's classes.

Positions and speeds travel as integers in the drive's increments: ``COUNTS`` per unit of
position (m or rad) and per unit of speed; torque actual (0x6077) in per mille of the rated
torque/force (0x6076).
"""

import math

from canopen import objectdictionary as od
from canopen.objectdictionary import ObjectDictionary

__all__ = ['drive_dictionary', 'COUNTS', 'MODES']

# increments per m (1 um) and per rad (40 000 per revolution: Zhou's encoder)
COUNTS = {'m': 1e6, 'rad': 40000 / (2 * math.pi)}
# 0x6060: profile position, profile velocity, cyclic synchronous position / velocity
MODES = {1: 'profile position', 3: 'profile velocity', 8: 'cyclic synchronous position',
         9: 'cyclic synchronous velocity'}

I8, I16, I32 = od.INTEGER8, od.INTEGER16, od.INTEGER32
U8, U16, U32 = od.UNSIGNED8, od.UNSIGNED16, od.UNSIGNED32
# (index, name, type, access, default, min, max)
OBJECTS = (
    (0x1000, 'Device type', U32, 'ro', 0x00020192, None, None),     # CiA 402, servo drive
    (0x1001, 'Error register', U8, 'ro', 0, None, None),
    (0x1005, 'COB-ID SYNC', U32, 'rw', 0x80, None, None),
    (0x1006, 'Communication cycle period', U32, 'rw', 1000, 100, 10 ** 6),   # us
    (0x1017, 'Producer heartbeat time', U16, 'rw', 100, None, None),   # ms
    (0x603F, 'Error code', U16, 'ro', 0, None, None),
    (0x6040, 'Controlword', U16, 'rw', 0, None, None),
    (0x6041, 'Statusword', U16, 'ro', 0, None, None),
    (0x605A, 'Quick stop option code', I16, 'rw', 2, 0, 8),
    (0x6060, 'Modes of operation', I8, 'rw', 8, 1, 9),
    (0x6061, 'Modes of operation display', I8, 'ro', 8, None, None),
    (0x6064, 'Position actual value', I32, 'ro', 0, None, None),
    (0x6065, 'Following error window', U32, 'rw', 2000, 0, 10 ** 8),
    (0x6066, 'Following error time out', U16, 'rw', 50, 0, 60000),    # ms
    (0x6067, 'Position window', U32, 'rw', 100, 0, 10 ** 8),         # profile position
    (0x6081, 'Profile velocity', U32, 'rw', 10 ** 5, 1, 10 ** 9),    # increments/s
    (0x6083, 'Profile acceleration', U32, 'rw', 10 ** 6, 1, 10 ** 10),   # increments/s^2
    (0x606C, 'Velocity actual value', I32, 'ro', 0, None, None),
    (0x6076, 'Rated torque', U32, 'rw', 1000, 1, 10 ** 6),    # mN m or mN
    (0x6077, 'Torque actual value', I16, 'ro', 0, None, None),
    (0x607A, 'Target position', I32, 'rw', 0, -2 ** 31, 2 ** 31 - 1),
    (0x60FF, 'Target velocity', I32, 'rw', 0, -2 ** 31, 2 ** 31 - 1),
    (0x2000, 'EKF status', U8, 'ro', 0, None, None),          # 0 none, 1 tracking, 2 lost
    (0x2001, 'Load estimate', od.REAL32, 'ro', 0.0, None, None),   # N or N m
)


# the cyclic data (CiA 402 default mapping for cyclic synchronous position): RPDO1 carries
# controlword + target position, TPDO1 statusword + position actual, TPDO2 velocity and
# torque actual, TPDO3 the manufacturer's EKF status and load estimate; synchronous
# (transmission type 1: every SYNC)
RPDOS = (((0x6040, 16), (0x607A, 32)),)
TPDOS = (((0x6041, 16), (0x6064, 32)), ((0x606C, 32), (0x6077, 16)),
         ((0x2000, 8), (0x2001, 32)))


def _variable(name: str, index: int, sub: int, kind, access: str, default, lo=None, hi=None):
    var = od.ODVariable(name, index, sub)
    var.data_type, var.access_type, var.default = kind, access, default
    var.min, var.max = lo, hi
    return var


def _record(name: str, index: int, members, access: str = 'rw') -> od.ODRecord:
    """A record with sub-index 0 (its highest sub-index) and ``members`` (name, kind, value)."""
    rec = od.ODRecord(name, index)
    rec.add_member(_variable('Highest sub-index supported', index, 0, U8, 'ro', len(members)))
    for sub, (member, kind, value) in enumerate(members, 1):
        rec.add_member(_variable(member, index, sub, kind, access, value))
    return rec


def _pdos(d: ObjectDictionary, node_id: int, maps, com: int, mapping: int, cob: int) -> None:
    for n, entries in enumerate(maps):
        d.add_object(_record(f'PDO {n + 1} communication', com + n, (
            ('COB-ID', U32, cob + 0x100 * n + node_id), ('Transmission type', U8, 1))))
        d.add_object(_record(f'PDO {n + 1} mapping', mapping + n, [
            (f'Mapped object {k + 1}', U32, index << 16 | bits)
            for k, (index, bits) in enumerate(entries)]))


def drive_dictionary(node_id: int) -> ObjectDictionary:
    """A fresh object dictionary for ``node_id`` (canopen keeps values in it)."""
    d = ObjectDictionary()
    for index, name, kind, access, default, lo, hi in OBJECTS:
        d.add_object(_variable(name, index, 0, kind, access, default, lo, hi))
    d.add_object(_record('Identity object', 0x1018, [
        (name, U32, 0) for name in ('Vendor-ID', 'Product code', 'Revision number',
                                    'Serial number')], 'ro'))
    # the host's heartbeat this drive watches: (host node id << 16) | time in ms; 0: none
    d.add_object(_record('Consumer heartbeat time', 0x1016, [('Consumer 1', U32, 0)]))
    _pdos(d, node_id, RPDOS, 0x1400, 0x1600, 0x200)
    _pdos(d, node_id, TPDOS, 0x1800, 0x1A00, 0x180)
    return d
