"""MAM signal model and detector, Persson §5.4: (5.12), (5.17)/(5.18), (5.10), Fig. 5.13."""

import dataclasses
import math

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.standstill.mam import calibrate, estimate, features, ReferenceTable, SEQUENCE
from motor_drive.core.standstill.mam_physics import (frequency_response, MamFrontEnd,
                                                     MamPhysicsConfig)
from motor_drive.tools.standstill import load_motor, smam1, smam2

P = 0.032
F0 = 350e3
I_HAT = 0.010


def test_frequency_response_has_the_shape_of_fig_5_13():
    """Delta u_i peaks near 350 kHz and vanishes below 20 kHz (Persson §5.4.2)."""
    _motor, period, cfg = load_motor()
    sweep = dict(smam2(cfg, period, np.arange(5e3, 605e3, 5e3), I_HAT))
    peak = max(sweep, key=sweep.get)
    assert 300e3 <= peak <= 400e3
    assert max(v for f, v in sweep.items() if f <= 20e3) < 0.01 * sweep[peak]
    assert frequency_response(0.0, cfg) == 0.0


def test_symmetric_winding_gives_persson_5_17():
    """No imbalance or irregularity: u_c = (î w / 2) sqrt3 L_e cos(2 theta + pi/6) (5.17)."""
    cfg = MamPhysicsConfig(imbalance=(0.0, 0.0, 0.0), irregularity=0.0, first_harmonic=0.0,
                           polarity=0.0, offset=0.0, noise_std=0.0)
    fe = MamFrontEnd(cfg, P, np.random.default_rng(0))
    g = float(frequency_response(F0, cfg))
    for x in np.linspace(0, P, 17):
        theta = 2 * math.pi * x / P + 2 * math.pi / 3          # phase c sits at +120 deg el
        expected = 0.5 * I_HAT * 2 * math.pi * F0 * g * math.sqrt(3) * cfg.L_e * \
            math.cos(2 * theta + math.pi / 6)
        np.testing.assert_allclose(fe.measure(x, 'c', F0, I_HAT, 1), expected, atol=1e-12)


def test_differential_measurement_removes_the_offset():
    """Persson (5.12): u+ - u- does not depend on the amplifier offset."""
    base = MamPhysicsConfig(noise_std=0.0)
    feats = []
    for offset in (0.0, 0.5):
        fe = MamFrontEnd(dataclasses.replace(base, offset=offset), P, np.random.default_rng(0))
        feats.append(features({k: fe.measure(0.041, k[0], F0, I_HAT, k[1]) for k in SEQUENCE}))
    np.testing.assert_allclose(dataclasses.astuple(feats[0]), dataclasses.astuple(feats[1]),
                               atol=1e-12)


@pytest.fixture(scope='module')
def table():
    """A calibration stroke 20-120 mm (Persson §5.4.3: ~100 mm), its own noise seed."""
    motor, period, cfg = load_motor()
    fe = MamFrontEnd(cfg, period, np.random.default_rng(101))
    return calibrate(lambda x, ph, s: fe.measure(x, ph, F0, I_HAT, s),
                     np.arange(0.02, 0.12 + 1e-12, 0.25e-3), motor, period, F0, I_HAT)


def test_s_mam1_accuracy_and_polarity(table):
    """
    Validation on other positions and noise than the table's (Persson §5.4.3).

    Thesis: sigma 1.4, max 5.1 deg el, absolute right in 68.5 %. Here (500 runs, README):
    sigma 2.4, max 10.1, 70.8 %; bounds leave room for the 200-run sample.
    """
    _motor, _period, cfg = load_motor()
    r = smam1(table, cfg, runs=200, seed=7, frequency=F0, i_hat=I_HAT)
    assert abs(r['mu_deg_el']) < 1.0
    assert r['sigma_deg_el'] < 3.0
    assert r['max_deg_el'] < 12.0
    assert r['absolute_correct_percent'] > 55.0
    assert r['polarity_correct_percent'] >= 99.0


def test_table_round_trip_and_bad_files(table, tmp_path):
    path = tmp_path / 't.csv'
    table.save(path)
    back = ReferenceTable.load(path, table.motor)
    np.testing.assert_allclose(back.values, table.values, rtol=1e-8)
    with pytest.raises(ConfigError, match='not found'):
        ReferenceTable.load(tmp_path / 'missing.csv')
    with pytest.raises(ConfigError, match="is for motor 'ETEL ILD 06-030', not 'Sonceboz'"):
        ReferenceTable.load(path, 'Sonceboz')


def test_nan_reading_is_refused(table):
    u = {k: 0.01 for k in SEQUENCE}
    u[('b', -1)] = float('nan')
    with pytest.raises(ConfigError, match=r"\('b', -1\) is missing or not finite"):
        features(u)


def test_estimate_recovers_a_table_position(table):
    """A reading equal to a table row returns that row's position."""
    f = features({k: 0.0 for k in SEQUENCE})
    f = type(f)(*table.values[150])
    e = estimate(table, f)
    assert e.position == table.positions[150] and e.polarity_resolved
