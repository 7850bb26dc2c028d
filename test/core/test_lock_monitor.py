"""
The lock monitor judged against the truth (issue 8): each case runs with the monitor's
bounds lifted, so the run shows whether the angle was really lost; the drive's monitor is
then replayed on the run's estimates (motor_drive_sweep lock-monitor runs all the cases).
"""

import math

import pytest

from motor_drive.core.ekf import predict_state
from motor_drive.core.lock_monitor import LockMonitor, LockMonitorConfig
from motor_drive.core.scenario import merge
from motor_drive.tools.sweep import LOCK_CASES, lock_case

CASES = dict(LOCK_CASES)


@pytest.mark.parametrize('error_deg, declared', [(60.0, False), (70.0, False), (80.0, True),
                                                 (120.0, True), (180.0, True)])
def test_at_speed_an_innovation_counts_as_the_angle_error_it_could_come_from(
        etel, error_deg, declared):
    """
    The innovation an angle error makes, from the model's own one-step prediction (6.9):
    the EKF predicts from the wrong angle, the currents follow the true one. At 1.5 m/s,
    where 60 deg el already put it far beyond innovation_max, only errors beyond
    angle_bound (74 deg el) are declared.
    """
    cfg = LockMonitorConfig(angle_bound_speed=0.2)
    monitor = LockMonitor(cfg, etel.x_min, etel.x_max)
    T_s, v, u = 80e-6, 1.5, (3.0, -2.0)
    per_speed = T_s * etel.K_m / etel.L
    shift = math.radians(error_deg) / etel.p
    for k in range(1000):                           # 0.08 s, 4 innovation time constants
        x = 0.02 + v * T_s * k
        true = predict_state([1.0, 0.5, v, x, 0.0], u, etel, T_s)
        wrong = predict_state([1.0, 0.5, v, x + shift, 0.0], u, etel, T_s)
        innovation = (true[0] - wrong[0], true[1] - wrong[1])
        monitor.check(innovation, v, x + shift, per_speed)
    assert monitor.innovation_rms > cfg.innovation_max      # the fixed bound alone: lost
    assert bool(monitor.fault) == declared, monitor.fault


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


def test_an_upset_the_ekf_recovers_from_is_weighed_against_the_speed():
    """
    +60 deg el of the estimate while moving, on the real motor: the EKF recovers and the run
    ends in correct motion. The innovation's 20 ms rms passes innovation_max, so the fixed
    bound alone declared it (the control run); weighed against the speed it is less than a
    74 deg el error makes.
    """
    label = 'upset +60 deg el at 0.25 s'
    fixed = lock_case('real_motor', label,
                      merge(CASES[label], {'monitor': {'angle_bound_speed': 0.0}}))
    assert fixed['truth'] == 'correct' and fixed['verdict'] == 'false alarm', fixed
    r = lock_case('real_motor', label, CASES[label])
    assert r['verdict'] == 'ok', r
