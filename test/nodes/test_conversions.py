"""Message checks at the node boundary (DESIGN.md §7): non-finite and wrong-size fields."""

import types

from motor_drive_msgs.msg import EstimatorState
import numpy as np
import pytest

from motor_drive.nodes.conversions import (estimate_from_msg, MessageError,
                                           measurement_from_msg)


def _meas(**fields):
    m = dict(k=3, t=0.1, i_abc=[0.1, 0.2, -0.3], i_ab=[0.1, 0.2], u_ab=[1.0, 2.0], u_dc=80.0,
             encoder_valid=False, encoder_position=0.0, encoder_velocity=0.0,
             output_enabled=True, mrps_angle=float('nan'))
    m.update(fields)
    return types.SimpleNamespace(**m)


@pytest.mark.parametrize('field,value,text', [
    ('i_abc', [0.1], 'measurement.i_abc has 1 elements, expected 3 phases or 2 windings'),
    ('u_ab', [1.0, float('inf')], r'measurement.u_ab\[1\] is inf'),
    ('u_dc', float('nan'), r'measurement.t/u_dc\[1\] is nan'),
    ('mrps_angle', 7.0, r'measurement.mrps_angle is 7.0: expected \[0, 2 pi\) or NaN'),
])
def test_bad_measurement_fields_are_named(field, value, text):
    with pytest.raises(MessageError, match=text):
        measurement_from_msg(_meas(**{field: value}))


def test_two_windings_are_a_measurement_too():
    """The HSM's two shunts: i_abc carries a and b (issue 9)."""
    m = measurement_from_msg(_meas(i_abc=[0.5, -0.25], i_ab=[0.5, -0.25]))
    assert m.i_abc == (0.5, -0.25) == m.i_ab


def test_non_finite_estimate_is_treated_as_lost():
    msg = EstimatorState()
    msg.x = np.array([0.0, 0.0, float('nan'), 0.05, 0.0])
    est = estimate_from_msg(msg)
    assert est.status == EstimatorState.STATUS_LOST
    assert 'not finite' in est.fault
