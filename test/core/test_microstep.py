"""
Microstepping below the stepper's sensorless speed range (beyond the theses): the rotor
follows a field turned open loop, and the EKF, told so, keeps its angle (core.control.
microstep).
"""

import numpy as np
import pytest

from motor_drive.core.control.microstep import MicrostepConfig, Microstepper
from motor_drive.core.control.speed import RPM
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.core.transforms import wrap_angle
from motor_drive.tools.scenarios import resolve_scenario

SLOW = (0.1, 0.5)       # s: h_low_speed's 20 rpm


def _run(microstep: bool, duration: float = 0.75):
    cfg = load_scenario(resolve_scenario('h_low_speed'),
                        {'controller': {'microstep': {'enabled': microstep}},
                         'run': {'duration': duration}}, 'real_motor')
    tr = run_in_process(cfg)
    t = tr['t'] - tr['t'][0]
    err = np.abs(np.degrees(wrap_angle(tr['theta_hat'] - tr['theta_true'])))
    return tr, t, err


def test_below_the_sensorless_range_the_angle_is_lost_unseen_without_microstepping():
    """
    Persson §7.7: below 30-40 rpm the EMF no longer carries the angle. At 20 rpm on the
    real-motor profile the EKF's angle passes 90 deg el while the lock monitor, on the
    innovation, sees nothing: the hazard microstepping removes.
    """
    tr, t, err = _run(False, SLOW[1])
    slow = (t >= SLOW[0]) & (t < SLOW[1])
    assert err[slow].max() > 90.0
    assert (tr['status'] == 1).all()        # never declared


def test_microstepping_keeps_the_angle_and_the_speed_at_20_rpm():
    """
    The field turns at exactly the reference speed, so a rotor that slips no pole turns at
    it on average: 20 rpm to 2 % over the slow phase (against 8 rpm sensorless), the EKF's
    angle within 30 deg el throughout, and the loop closed on the EKF again at 300 rpm.
    """
    tr, t, err = _run(True)
    assert tr['enabled'].all() and (tr['status'] == 1).all()
    slow = (t >= SLOW[0] + 0.05) & (t < SLOW[1])
    # 0.35 s at 20 rpm is 0.73 rad: the mean speed is the distance over the time
    travelled = tr['x_true'][slow][-1] - tr['x_true'][slow][0]
    assert travelled / (t[slow][-1] - t[slow][0]) == pytest.approx(20 * RPM, rel=0.02)
    assert err.max() < 30.0
    # microstepped: the d-axis field current on the open-loop frame, then the speed loop
    i_d_ref = tr['i_dq_ref'][:, 0]
    assert np.all(i_d_ref[slow] == MicrostepConfig().current)
    fast_again = t >= SLOW[1] + 0.05
    assert np.all(i_d_ref[fast_again] == 0.0)
    assert np.mean(tr['v_true'][fast_again]) == pytest.approx(300 * RPM, rel=0.03)


def test_the_field_stops_only_under_a_slow_rotor():
    """A field stopped under a rotor at speed would slip poles: entry waits for the EKF."""
    ms = Microstepper(MicrostepConfig(), p=50, T_s=40e-6)
    assert ms.step(0.0, 300 * RPM, 1.0) == ''           # reference 0, rotor still at 300
    assert ms.step(0.0, 39 * RPM, 1.0) == 'enter' and ms.theta == 1.0
    ms.step(20 * RPM, 20 * RPM, 5.0)                     # open loop: the EKF's angle unused
    assert ms.theta == pytest.approx(1.0 + 50 * 20 * RPM * 40e-6)
    assert ms.step(45 * RPM, 45 * RPM, 0.0) == ''       # inside the hysteresis
    assert ms.step(51 * RPM, 51 * RPM, 0.0) == 'leave' and not ms.active


def test_microstepping_needs_the_stepper_design_and_a_current_within_the_limit():
    with pytest.raises(ConfigError, match='microstep needs design = pi_speed'):
        load_scenario(resolve_scenario('l_e2'), {'controller': {'microstep': {'enabled': True}}})
    with pytest.raises(ConfigError, match=r'microstep.current = 5.0 A must be <= i_max'):
        load_scenario(resolve_scenario('h_low_speed'),
                      {'controller': {'microstep': {'current': 5.0}}})
