"""HSM standstill angle by current pulses, Persson §5.3 (S-HSM1, S-HSM2), issue 9 §3."""

import dataclasses
import math

import numpy as np
import pytest

from motor_drive.core.config import from_dict, load_yaml
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import config_dir, load_scenario, run_in_process
from motor_drive.core.standstill.pulse_physics import PulseFrontEnd, PulsePhysicsConfig
from motor_drive.core.standstill.pulses import PulseTable, atan_angle, table_angle
from motor_drive.core.startup import pulses_result, StartupConfig
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.standstill import pulse_scan

HSM = load_yaml(config_dir() / 'motors' / 'sonceboz_6600_20.yaml')


@pytest.fixture
def physics():
    return from_dict(PulsePhysicsConfig, HSM['pulses'], 'pulses.')


def _errors(est, theta):
    return np.degrees(np.remainder(np.asarray(est) - theta + math.pi, 2 * math.pi) - math.pi)


def test_small_signal_inductance_does_not_depend_on_the_angle(hsm, physics):
    """Persson §7.3.1: a 1 V small signal sees L at every angle, so dL/dtheta = 0 there."""
    fe = PulseFrontEnd(physics, hsm, np.random.default_rng(0))
    u, T = 1e-3, 1e-6          # a tiny pulse: the linear RL circuit, u/R (1 - e^(-R T/L))
    for theta_m in np.linspace(0.0, hsm.pole_period, 7):
        i = fe.peak(fe.bias(theta_m, 'a'), u, T)
        assert i == pytest.approx(u / hsm.R * -math.expm1(-hsm.R * T / hsm.L), rel=1e-6)


def test_pulse_curves_resemble_figs_5_4_and_5_5(hsm, physics):
    """Peaks near 2.4-3.8 A, Delta i within about -0.5 ... 1 A, one period, polarity."""
    theta, d_a, d_b = pulse_scan(hsm, physics, 400, np.random.default_rng(1))
    assert -0.8 < min(d_a.min(), d_b.min()) < -0.3 and 0.7 < max(d_a.max(), d_b.max()) < 1.2
    # one electrical period, polarity included: atan2 is never off by more than 90 deg
    assert np.abs(_errors([atan_angle(a, b) for a, b in zip(d_a, d_b)], theta)).max() < 90.0
    fe = PulseFrontEnd(physics, hsm, np.random.default_rng(2))
    peaks = [abs(fe.measure(t, 'a', s, 40.0, 1e-4)) for t in np.linspace(0, 0.13, 50)
             for s in (1, -1)]
    # 40 V for 0.1 ms into 1.26 mH: 3.2 A unsaturated; saturation spreads the peaks
    assert 2.4 <= min(peaks) < 3.2 < max(peaks) <= 4.2


def test_table_transfers_to_other_motors(hsm, physics):
    """
    S-HSM2 (5.10) with the shipped table (calibrated on motor 1) on motors it never saw:
    sigma and max near the thesis's 6.47 / 29.7 deg el, about 3.5x better than S-HSM1's
    atan2 (22.4 / 54.6 deg el).
    """
    table = PulseTable.load(config_dir() / 'pulses' / 'sonceboz_6600_20.csv', hsm.name)
    rng = np.random.default_rng(3)
    for motor in (21, 22):
        cfg = dataclasses.replace(physics, spread_seed=motor)
        theta, d_a, d_b = pulse_scan(hsm, cfg, 500, rng)
        e_tab = _errors([table_angle(table, a, b) for a, b in zip(d_a, d_b)], theta)
        e_atan = _errors([atan_angle(a, b) for a, b in zip(d_a, d_b)], theta)
        assert e_tab.std() < 10.0 and np.abs(e_tab).max() < 35.0
        assert 15.0 < e_atan.std() < 30.0
        assert e_atan.std() > 2.5 * e_tab.std()


def test_a_table_of_another_motor_is_refused(tmp_path):
    table = PulseTable('Other Motor', np.zeros(2), np.zeros(2), np.zeros(2))
    table.save(tmp_path / 't.csv')
    with pytest.raises(ConfigError, match="pulse table of 'Other Motor'"):
        PulseTable.load(tmp_path / 't.csv', 'Sonceboz 6600-20')


@pytest.mark.parametrize('bad, text', [(math.nan, 'not finite'), (9.5, 'saturated')])
def test_a_bad_pulse_reading_refuses_the_start_up(hsm, bad, text):
    peaks = {('a', 1): 3.0, ('a', -1): -3.1, ('b', 1): bad, ('b', -1): -2.9}
    r = pulses_result(StartupConfig(method='pulses', pulse_estimate='atan'), peaks, None, hsm,
                      saturated=9.5)
    assert not r.ok and text in r.reason and "('b', 1)" in r.reason


def test_pulses_while_turning_are_refused():
    """A detection while the rotor turns is refused by the plant's front end."""
    cfg = load_scenario(resolve_scenario('h1'), {'startup': {'method': 'pulses'}})
    from motor_drive.core.scenario import build_blocks, Detection
    plant, *_ = build_blocks(cfg)
    plant.x[2] = 2.0                                   # rad/s
    with pytest.raises(ConfigError, match='rotor turning at 2.000 rad/s'):
        Detection(cfg)(plant)


@pytest.mark.parametrize('theta0', [0.01, 1.0, 2.5])
def test_start_up_from_pulses_reaches_1000_rpm(theta0):
    """Pulses -> EKF initialised -> 0 -> 1000 rpm (H1) from an unknown rotor angle."""
    cfg = load_scenario(resolve_scenario('h1'), {'startup': {'method': 'pulses'},
                                                 'run': {'x0': theta0}})
    trace = run_in_process(cfg)
    err = math.degrees(math.remainder(trace.startup.theta_e - cfg.motor.p * theta0, 2 * math.pi))
    assert trace.startup.ok and abs(err) < 30.0                 # S-HSM2's max: 29.7 deg el
    assert not (trace['status'] == 2).any()
    assert trace['v_true'][-1] * 60 / (2 * math.pi) == pytest.approx(1000.0, abs=20.0)
