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
    (0x1017, 'Producer heartbeat time', U16, 'rw', 100, None, None),   # ms
    (0x603F, 'Error code', U16, 'ro', 0, None, None),
    (0x6040, 'Controlword', U16, 'rw', 0, None, None),
    (0x6041, 'Statusword', U16, 'ro', 0, None, None),
    (0x605A, 'Quick stop option code', I16, 'rw', 2, 0, 8),
    (0x6060, 'Modes of operation', I8, 'rw', 8, 1, 9),
    (0x6061, 'Modes of operation display', I8, 'ro', 8, None, None),
    (0x6064, 'Position actual value', I32, 'ro', 0, None, None),
    (0x6065, 'Following error window', U32, 'rw', 2000, 0, 10 ** 8),
    (0x606C, 'Velocity actual value', I32, 'ro', 0, None, None),
    (0x6076, 'Rated torque', U32, 'rw', 1000, 1, 10 ** 6),    # mN m or mN
    (0x6077, 'Torque actual value', I16, 'ro', 0, None, None),
    (0x607A, 'Target position', I32, 'rw', 0, -2 ** 31, 2 ** 31 - 1),
    (0x60FF, 'Target velocity', I32, 'rw', 0, -2 ** 31, 2 ** 31 - 1),
    (0x2000, 'EKF status', U8, 'ro', 0, None, None),          # 0 none, 1 tracking, 2 lost
    (0x2001, 'Load estimate', od.REAL32, 'ro', 0.0, None, None),   # N or N m
)


def drive_dictionary() -> ObjectDictionary:
    """A fresh object dictionary (one per node: canopen keeps values in it)."""
    d = ObjectDictionary()
    for index, name, kind, access, default, lo, hi in OBJECTS:
        var = od.ODVariable(name, index)
        var.data_type, var.access_type, var.default = kind, access, default
        var.min, var.max = lo, hi
        d.add_object(var)
    identity = od.ODRecord('Identity object', 0x1018)
    for sub, name in enumerate(('Vendor-ID', 'Product code', 'Revision number',
                                'Serial number'), 1):
        var = od.ODVariable(name, 0x1018, sub)
        var.data_type, var.access_type, var.default = U32, 'ro', 0
        identity.add_member(var)
    d.add_object(identity)
    return d
