"""
Message <-> core record conversion, with the checks of DESIGN.md §7 (NaN/inf, sizes).

Each ``*_from_msg`` raises MessageError naming the topic field; callers disable their
output and report it, never use the bad value. The ``*_to_msg`` functions fill ``msg``
when given: a node reuses one message per topic (publishing serialises at once), which
saves the constructor's cost in the per-sample loop.
"""

import math

from builtin_interfaces.msg import Time
from motor_drive_msgs.msg import (DqCurrents, EstimatorState, Measurement, PlantTruth,
                                  VoltageCommand)

from motor_drive.core.drive import CommandSample, EstimateSample
from motor_drive.core.plant import MeasurementSample

__all__ = ['MessageError', 'stamp', 'measurement_to_msg', 'measurement_from_msg',
           'estimate_to_msg', 'estimate_from_msg', 'command_to_msgs', 'command_from_msg',
           'truth_to_msg']


class MessageError(ValueError):
    """A received message is malformed (non-finite value, wrong array size)."""


def stamp(t: float) -> Time:
    """Return the builtin Time of simulated time t (s)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _finite(name: str, values, size: int = None) -> tuple:
    values = tuple(float(v) for v in values)
    if size is not None and len(values) != size:
        raise MessageError(f'{name} has {len(values)} elements, expected {size}')
    for i, v in enumerate(values):
        if not math.isfinite(v):
            raise MessageError(f'{name}[{i}] is {v}')
    return values


def measurement_to_msg(m: MeasurementSample, frame: str, msg=None) -> Measurement:
    msg = msg or Measurement()
    msg.header.stamp = stamp(m.t)
    msg.header.frame_id = frame
    msg.k, msg.t = m.k, m.t
    msg.i_abc, msg.i_ab, msg.u_ab = list(m.i_abc), list(m.i_ab), list(m.u_ab)
    msg.u_dc = m.u_dc
    msg.encoder_valid = True
    msg.encoder_position = m.encoder_position
    msg.encoder_velocity = m.encoder_velocity
    msg.output_enabled = m.output_enabled
    msg.mrps_angle = m.mrps_angle
    return msg


def _sensor_angle(value: float) -> float:
    """NaN (no sensor) passes; anything else must be an angle in [0, 2 pi)."""
    v = float(value)
    if math.isnan(v) or 0.0 <= v < 2.0 * math.pi:
        return v
    raise MessageError(f'measurement.mrps_angle is {v}: expected [0, 2 pi) or NaN (no sensor)')


def measurement_from_msg(msg: Measurement) -> MeasurementSample:
    i_abc = _finite('measurement.i_abc', msg.i_abc)
    if len(i_abc) not in (2, 3):
        raise MessageError(f'measurement.i_abc has {len(i_abc)} elements, expected 3 phases '
                           f'or 2 windings')
    (t, u_dc) = _finite('measurement.t/u_dc', (msg.t, msg.u_dc))
    enc = (msg.encoder_position, msg.encoder_velocity) if msg.encoder_valid else (0.0, 0.0)
    enc = _finite('measurement.encoder', enc)
    return MeasurementSample(
        k=int(msg.k), t=t, i_abc=i_abc, i_ab=_finite('measurement.i_ab', msg.i_ab, 2),
        u_ab=_finite('measurement.u_ab', msg.u_ab, 2), u_dc=u_dc, encoder_position=enc[0],
        encoder_velocity=enc[1], output_enabled=bool(msg.output_enabled),
        mrps_angle=_sensor_angle(msg.mrps_angle))


def truth_to_msg(tr, t: float, frame: str, msg=None) -> PlantTruth:
    msg = msg or PlantTruth()
    msg.header.stamp = stamp(t)
    msg.header.frame_id = frame
    msg.k = tr.k
    msg.i_ab = list(tr.i_ab)
    msg.velocity, msg.position = tr.velocity, tr.position
    msg.theta_e, msg.load_force = tr.theta_e, tr.load_force
    msg.winding_temperature = tr.winding_temperature
    return msg


def estimate_to_msg(e: EstimateSample, t: float, frame: str, msg=None) -> EstimatorState:
    msg = msg or EstimatorState()
    msg.header.stamp = stamp(t)
    msg.header.frame_id = frame
    msg.k = e.k
    msg.x = list(e.x)
    msg.covariance = list(e.P)
    msg.theta_e = e.theta_e
    msg.velocity, msg.position, msg.load = e.x[2], e.x[3], e.x[4]
    msg.resistance = e.resistance
    msg.inductance = e.inductance
    msg.sensor_position = e.sensor_position
    msg.innovation = list(e.innovation)
    msg.nis = e.nis
    msg.observable = e.observable
    msg.status = e.status
    msg.fault = e.fault
    return msg


def estimate_from_msg(msg: EstimatorState) -> EstimateSample:
    x = tuple(float(v) for v in msg.x)
    if len(x) != 5:
        raise MessageError(f'estimator_state.x has {len(x)} elements, expected 5')
    status, fault = int(msg.status), msg.fault
    if not all(math.isfinite(v) for v in x) or not math.isfinite(msg.theta_e):
        status, fault = EstimatorState.STATUS_LOST, 'estimator_state.x is not finite'
    return EstimateSample(k=int(msg.k), x=x, P=tuple(msg.covariance), theta_e=msg.theta_e,
                          innovation=tuple(msg.innovation), nis=msg.nis,
                          observable=msg.observable, status=status, fault=fault,
                          resistance=msg.resistance, inductance=msg.inductance,
                          sensor_position=msg.sensor_position)


def command_to_msgs(c: CommandSample, t: float, frame: str, source: str,
                    msgs=(None, None)) -> tuple:
    cmd = msgs[0] or VoltageCommand()
    cmd.header.stamp = stamp(t)
    cmd.header.frame_id = frame
    cmd.k = c.k
    cmd.u_ab = list(c.u_ab)
    cmd.enabled = c.enabled
    cmd.source = source
    cmd.fault = c.fault
    cmd.start_up = c.start_up
    dq = msgs[1] or DqCurrents()
    dq.header = cmd.header
    dq.k = c.k
    dq.theta_e, dq.i_d, dq.i_q = c.theta_e, c.i_d, c.i_q
    dq.i_d_ref, dq.i_q_ref, dq.u_d, dq.u_q = c.i_d_ref, c.i_q_ref, c.u_d, c.u_q
    dq.position_ref = c.position_ref
    return cmd, dq


def command_from_msg(msg: VoltageCommand) -> tuple:
    """Return (k, u_ab, enabled, fault); a malformed command becomes a disabled one."""
    try:
        u_ab = _finite('voltage_command.u_ab', msg.u_ab, 2)
    except MessageError as exc:
        return int(msg.k), (0.0, 0.0), False, str(exc)
    return int(msg.k), u_ab, bool(msg.enabled), msg.fault
