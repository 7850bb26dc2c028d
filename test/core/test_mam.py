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


def _flux_model_amplitudes(cfg: MamPhysicsConfig, L_aa: float, L_bb: float) -> np.ndarray:
    """
    The unexcited phase's voltage amplitude over one electrical period from Persson's flux
    model (5.14): Psi_A, Psi_B of the two excited windings, Psi_C their geometric projection
    (Psi_A + Psi_B)/2 (Fig. 5.18), u = dPsi_C/dt at the current's zero crossing (5.13),
    differentiated numerically, times the chain's response at F0.
    """
    w = 2 * math.pi * F0
    dt = 1e-3 / w

    def psi_c(theta, t):
        i = I_HAT * math.sin(w * t)
        psi_a = (L_aa + cfg.L_e * math.cos(2 * theta)) * i
        psi_b = -(L_bb + cfg.L_e * math.cos(2 * theta - 2 * math.pi / 3)) * i
        return 0.5 * (psi_a + psi_b)

    g = float(frequency_response(F0, cfg)) * cfg.f_resonance / F0   # w |H| = w_0 g
    return np.array([(psi_c(th, dt) - psi_c(th, -dt)) / (2 * dt) * g
                     for th in np.linspace(0, 2 * math.pi, 720, endpoint=False)])


def test_regular_magnets_give_the_signal_of_the_flux_model():
    """
    Regular magnets, no offset or noise: on every phase the signal over an electrical period
    spans what the flux model (5.14) gives (its peak, trough and mean: sqrt3 L_e, not the
    printed 3 L_e, digest §10 item 7; the winding imbalance as a mean), repeats every half
    period (2 theta), and the three phases are one curve shifted by a third of a period.
    """
    cfg = MamPhysicsConfig(irregularity=0.0, first_harmonic=0.0, polarity=0.0, offset=0.0,
                           noise_std=0.0)
    fe = MamFrontEnd(cfg, P, np.random.default_rng(0))
    x = np.linspace(0, P, 720, endpoint=False)
    signals = {ph: np.array([fe.measure(xi, ph, F0, I_HAT, 1) for xi in x]) for ph in 'abc'}
    for k, ph in enumerate('abc'):
        ref = _flux_model_amplitudes(cfg, 1e-3 + cfg.imbalance[k], 1e-3)
        u = signals[ph]
        np.testing.assert_allclose([u.max(), u.min(), u.mean()],
                                   [ref.max(), ref.min(), ref.mean()], rtol=1e-4, atol=1e-9)
        np.testing.assert_allclose(u, np.roll(u, 360), atol=1e-12)          # period P/2
    centred = {ph: signals[ph] - signals[ph].mean() for ph in 'abc'}
    np.testing.assert_allclose(centred['b'], np.roll(centred['a'], 240), atol=1e-12)
    np.testing.assert_allclose(centred['c'], np.roll(centred['a'], -240), atol=1e-12)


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


def test_the_table_on_another_motor_keeps_the_angle_but_not_the_pole_pair(table):
    """
    No circular calibration (issue 8): the table of magnets 7 on a motor with other magnets.
    The angle stays well inside what the EKF captures (Persson §6.6.3: +-75 deg el) and the
    polarity stays right, so start-up with homing works; the pole pair came from the own
    magnets' irregularity, and is found no better than by chance (~1 in 3 periods here).
    """
    _motor, _period, cfg = load_motor()
    r = smam1(table, dataclasses.replace(cfg, magnet_seed=8), runs=200, seed=7,
              frequency=F0, i_hat=I_HAT)
    assert r['max_deg_el'] < 20.0
    assert r['polarity_correct_percent'] >= 99.0
    assert r['absolute_correct_percent'] < 50.0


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
