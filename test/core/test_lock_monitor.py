"""
The lock monitor judged against the truth (issue 8): each case runs with the monitor's
bounds lifted, so the run shows whether the angle was really lost; the drive's monitor is
then replayed on the run's estimates (motor_drive_sweep lock-monitor runs all the cases).
"""

import pytest

from motor_drive.tools.sweep import LOCK_CASES, lock_case

CASES = dict(LOCK_CASES)


@pytest.mark.parametrize('profile, label', [
    # the case: a weak drive (2 A) on a motor 20 % more resistive than its model;
    # the angle reached 150 deg el and the monitor of the time never said so
    ('exact', 'i_max 2 A, plant R x 1.2'),
    ('exact', 'start +12 mm off'),                  # 135 deg el wrong from the first sample
    ('real_motor', 'upset +180 deg el at 0.25 s'),
    ('real_motor', 'upset -120 deg el at 0.15 s'),
])
def test_a_loss_beyond_90_deg_el_is_declared_within_20_ms(profile, label):
    r = lock_case(profile, label, CASES[label])
    assert r['truth'] == 'lost', r
    assert r['declared_at_s'] <= r['angle_lost_at_s'] + 0.020, r


@pytest.mark.parametrize('label', ['R x 0.1', 'R x 3', 'L x 0.1', 'L x 0.4', 'L x 4',
                                   'm x 1.5'])
def test_the_real_motor_moving_correctly_is_not_declared_lost(label):
    """
    Table 6.2 cases inside the thesis's intervals, on the real motor: no false alarm. A
    drive told L x 0.1 lost the angle, and x 4 was a false alarm, until the power-on
    identification measured L (estimation.bridge_fit.fit_inductance).
    """
    r = lock_case('real_motor', label, CASES[label])
    assert r['truth'] == 'correct', r
    assert r['verdict'] == 'ok', r
