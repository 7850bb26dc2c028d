"""LRHC of the low-cost magnetic sensor, Zhou 2018 (4.1) and §4.1.2 (issue 10 §2)."""

import math

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.estimation.lrhc import fit, LrhcModel, Unwrapper, wrap_pi
from motor_drive.core.sensors.mrps import Mrps, MrpsConfig

MOTOR = 'Zhou 2018 HSM (assumed data)'


def _slow_run(revolutions=2.0, n=40000, seed=1, cfg=MrpsConfig()):
    """The rotor turning slowly (the encoder is the truth): (true, MRPS) angles."""
    theta = np.linspace(0.0, 2 * math.pi * revolutions, n, endpoint=False)
    mrps = Mrps(cfg, np.random.default_rng(seed))
    return theta, np.array([mrps.read(t) for t in theta]), mrps


def _pp_deg(e):
    return math.degrees(np.ptp(e))


def _harmonic_deg(e, theta, n):
    """Amplitude (deg) of order n of e over uniformly spread angles (a DFT, not a fit)."""
    return math.degrees(2 * abs(np.mean(e * np.exp(-1j * n * theta))))


def test_raw_sensor_error_is_the_digests_1_24_deg():
    """digest §8.3's check of the same sensor model: raw p-p about 1.24 deg mech (62 el)."""
    theta, reading, _ = _slow_run()
    raw = wrap_pi(theta - reading) - math.radians(MrpsConfig().offset)
    assert 1.0 < _pp_deg(raw) < 1.5


def test_lrhc_residual_within_10_deg_el_on_the_validation_half():
    """
    Zhou §4.1.2: half the data to fit, half to validate; residual within +-10 deg el
    (+-0.2 deg mech, 50 pole pairs), orders 1, 2, 4 removed (digest §8.2).
    """
    theta, reading, _ = _slow_run()
    train, valid = slice(0, None, 2), slice(1, None, 2)
    model = fit(reading[train], theta[train], 'MRPS', MOTOR)
    assert len(model.coefficients) == 21
    raw = wrap_pi(theta[valid] - reading[valid])
    residual = wrap_pi(theta[valid] - model.compensate(reading[valid]))
    assert np.abs(np.degrees(residual) * 50).max() <= 10.0
    for n in (1, 2, 4):
        assert _harmonic_deg(residual, theta[valid], n) < 0.05 * _harmonic_deg(
            raw, theta[valid], n)


def test_fit_agrees_with_the_sensors_harmonics():
    """
    The fit recovers the sensor's own dominant harmonics (1, 2, 4) and its offset; the
    regressor is the sensor's angle, not the true one, which moves each by second-order
    terms (A_n A_m, about 0.003 deg).
    """
    theta, reading, mrps = _slow_run()
    model = fit(reading, theta, 'MRPS', MOTOR)
    X = np.asarray(model.coefficients)
    for n in (1, 2, 4):
        _n, a, _p = mrps.terms[n - 1]
        fitted = math.degrees(math.hypot(X[2 * n - 1], X[2 * n]))
        assert fitted == pytest.approx(math.degrees(a), abs=0.005)
    assert math.degrees(X[0]) == pytest.approx(-MrpsConfig().offset, abs=0.01)


def test_another_installations_fit_is_refused(tmp_path):
    theta, reading, _ = _slow_run(n=4000)
    fit(reading, theta, 'MRPS unit 7', MOTOR).save(tmp_path / 'lrhc.yaml', 0.2)
    assert LrhcModel.load(tmp_path / 'lrhc.yaml', 'MRPS unit 7', MOTOR).order == 10
    with pytest.raises(ConfigError, match="for sensor 'MRPS unit 7', not for 'MRPS unit 8'"):
        LrhcModel.load(tmp_path / 'lrhc.yaml', 'MRPS unit 8', MOTOR)


def test_a_fit_that_misses_zhous_bound_is_refused_by_the_drive(tmp_path):
    """A fit written with --force (validation residual > 10 deg el) is not used for Park."""
    theta, reading, _ = _slow_run(n=4000)
    fit(reading, theta, 'MRPS', MOTOR, k=1).save(tmp_path / 'poor.yaml', 0.6, 14.0)
    with pytest.raises(ConfigError, match='14.0 deg el on its validation half'):
        LrhcModel.load(tmp_path / 'poor.yaml', 'MRPS', MOTOR)


def test_unwrapper_follows_turns_both_ways():
    path = np.concatenate([np.linspace(0, 6 * math.pi, 300), np.linspace(6 * math.pi, -2, 300)])
    unwrap = Unwrapper()
    out = np.array([unwrap(t % (2 * math.pi)) for t in path])
    np.testing.assert_allclose(out, path, atol=1e-9)


def test_the_calibration_tool_writes_a_good_fit_and_refuses_a_poor_one(tmp_path, capsys):
    """motor_drive_lrhc calibrate as a user runs it; k = 1 leaves orders 2 and 4: refused."""
    from motor_drive.tools.lrhc import main
    assert main(['calibrate', '--simulate', '--out', str(tmp_path / 'good.yaml')]) == 0
    model = LrhcModel.load(tmp_path / 'good.yaml', 'MRPS (Zhou 2018)', MOTOR)
    assert model.order == 10 and (tmp_path / 'good.png').exists()
    assert main(['calibrate', '--csv', str(tmp_path / 'slow_run.csv'), '--order', '1',
                 '--out', str(tmp_path / 'poor.yaml')]) == 1
    assert not (tmp_path / 'poor.yaml').exists()
    assert 'not written' in capsys.readouterr().err


def test_lrhc_from_a_run_of_the_stepper():
    """
    The sensor on the simulated HSM's shaft (plant side), one revolution at 60 rpm on the
    encoder: the fit from that run is within Zhou's +-10 deg el, and fitting the sensor
    changes no other draw of the run (its noise has a stream of its own).
    """
    from motor_drive.core.scenario import load_scenario, run_in_process
    from motor_drive.tools.lrhc import calibrate
    from motor_drive.tools.scenarios import resolve_scenario
    cfg = load_scenario(resolve_scenario('z_lrhc_slow'), {
        'run': {'duration': 1.0}, 'reference': {'positions': [6.2832, 6.2832]}})
    trace = run_in_process(cfg)
    assert np.ptp(trace['encoder']) > 2 * math.pi * 0.95                 # one revolution
    _model, r = calibrate(trace['encoder'], trace['mrps'], 'MRPS', MOTOR, 50)
    assert r['raw_pp_deg_mech'] > 1.0 and r['residual_max_deg_el'] <= 10.0
    import dataclasses
    off = run_in_process(dataclasses.replace(cfg, mrps=dataclasses.replace(cfg.mrps,
                                                                           enabled=False)))
    np.testing.assert_array_equal(off['x_true'], trace['x_true'])
    assert np.isnan(off['mrps']).all()
