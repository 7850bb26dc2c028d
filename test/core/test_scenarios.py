"""
The thesis experiments in-process, against Persson's figures (digest §6.1, §8.2).

Each bound cites the thesis number and the margin allowed; README lists the figures.
"""

import dataclasses

import numpy as np
import pytest

from motor_drive.core.metrics import summarise
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools.report import write_report
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.sweep import capture_run


def _summary(name, **overrides):
    cfg = load_scenario(resolve_scenario(name), overrides or None)
    trace = run_in_process(cfg)
    return summarise(trace, cfg.motor.pole_period), trace


def test_l_s1_sensored_step_is_near_bang_bang():
    """Persson §6.6.1: switch at ~0.045 s, speed peak ~2 m/s, |i| <= 3.5 A, +-30 V."""
    s, _ = _summary('l_s1')
    assert abs(s['accel_to_decel_switch_s'] - 0.045) < 0.005
    assert 1.8 < s['peak_speed_m_s'] < 2.3               # axis 0-2 m/s; digest 2.17 m/s
    assert s['peak_current_a'] < 3.5 * 1.05              # limit 3.5 A, 5 % for the PI ripple
    assert s['peak_phase_voltage_v'] < 33.0              # "within +-30 V", 10 %
    assert s['final_position_error_mm'] < 0.5            # settled well before 0.2 s


def test_l_e2_multiple_steps_meet_the_thesis():
    """Persson §6.7.2: final error <= 1 mm, peak speed 1.4 m/s, currents 4 A, no lost lock."""
    s, _ = _summary('l_e2')
    assert s['final_position_error_mm'] <= 1.0
    assert abs(s['peak_speed_m_s'] - 1.4) < 0.15
    assert abs(s['peak_current_a'] - 4.0) < 0.2
    assert not s['lock_lost']
    assert s['angle_error_max_deg_el'] < 5.0             # thesis: < 5 deg el moving (§6.4.2)


def test_l_e1_step_140_to_80():
    """Persson §6.7.1: target after 0.1 s, final error 0.3 mm, peak speed 1.6 m/s."""
    s, trace = _summary('l_e1')
    assert s['final_position_error_mm'] <= 0.3
    assert abs(s['peak_speed_m_s'] - 1.6) < 0.15
    assert s['peak_speed_negative_m_s'] < -1.4 and s['peak_speed_positive_m_s'] < 0.2
    settled = np.abs(trace['x_true'] - 0.08) < 1e-3
    assert settled[trace['t'] >= 0.1].all()              # within 1 mm from 0.1 s on


def test_l_e3_spring_load_is_estimated():
    """Persson §6.7.3: ~1 mm at 30 mm, ~4 mm at 80 mm; the EKF load tracks the spring."""
    s, trace = _summary('l_e3')
    err = s['final_position_error_by_reference_mm']
    assert err['30.0'] < 2.0 and err['80.0'] < 5.0
    assert not s['lock_lost']
    # static error of the integrator-free LQ: |F| / (1.5 K_m 492) = 1.2 mm @ 7 N, 2.9 mm @ 17 N
    at_rest = (np.abs(trace['v_true']) < 1e-3) & (trace['t'] > 0.05)
    np.testing.assert_allclose(trace['x_hat'][at_rest, 4], trace['load_true'][at_rest],
                               atol=2.5)                 # N, over every standstill sample


def test_holding_current_and_standstill_precision():
    """Persson §6.5.4/§6.8: 1.5 A of d current at rest, precision < 0.2 mm, no current jump."""
    s, _ = _summary('l_hold')
    assert abs(s['holding_i_d_a'] - 1.5) < 0.1
    assert s['standstill_error_mm'] < 0.2
    # the largest sample-to-sample step of a phase current stays at the acceleration level
    assert s['max_phase_current_step_a'] < 1.5


@pytest.mark.parametrize('offset_mm', [-4.0, 4.0, 10.0])
def test_l_s3_small_initial_errors_are_captured(offset_mm):
    """Persson §6.6.3: initial errors inside the capture range converge to the true position."""
    cfg = load_scenario(resolve_scenario('l_s3'))
    r = capture_run(cfg, offset_mm * 1e-3)
    assert r['converged_to_true'], r
    assert r['settle_time_ms'] < 40.0                    # thesis 10 ms; here 20-30 ms (README)


def test_l_s3_large_error_converges_to_another_pole_pair():
    """Persson (4.50): beyond the capture range the EKF settles one period off."""
    cfg = load_scenario(resolve_scenario('l_s3'))
    r = capture_run(cfg, -0.012)
    assert not r['converged_to_true']
    np.testing.assert_allclose(abs(r['final_offset_periods']), 1.0, atol=0.05)


def test_wrong_start_angle_is_declared_not_hidden():
    """A sensorless start 180 deg el off: the lock monitor trips and the output goes safe."""
    cfg = load_scenario(resolve_scenario('l_e2'))
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, estimate_offset=0.016,
                                                           duration=0.2))
    trace = run_in_process(cfg)
    s = summarise(trace, cfg.motor.pole_period)
    assert s['lock_lost_declared']
    lost = np.flatnonzero(trace['status'] == 2)
    assert (trace['enabled'][lost[0]:] == 0).all()       # latched off from the first loss
    assert (trace['u_cmd'][lost[0]:] == 0).all()


@pytest.mark.parametrize('name', ['l_e2', 'h1'])
def test_a_run_stopped_after_one_sample_reports_why(name, tmp_path):
    """
    A graph run stopped by a fault after its first sample (issue 7: the paused estimator)
    crashed the report on a zero-size reduction: the summary gives the reason instead.
    """
    cfg = load_scenario(resolve_scenario(name))
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run,
                                                           duration=cfg.inverter.T_s))
    trace = run_in_process(cfg)
    assert trace.n == 1
    s = write_report(trace, tmp_path, cfg, {'stop_reason': 'no estimator_state k=1'})
    assert (s['samples'], s['stop_reason']) == (1, 'no estimator_state k=1')
    assert (tmp_path / 'summary.json').exists() and not (tmp_path / 'plot.png').exists()
