"""Stator-frame EKF, Persson §4.6, (6.9), (6.21): Jacobian, implementations, convergence."""

import dataclasses

import numpy as np
import pytest

from motor_drive.core.ekf import (EkfConfig, FastEkf, FilterpyEkf, initial_covariance,
                                  jacobian, predict_state, process_noise, transition)
from motor_drive.core.scenario import DriveConfig, run_in_process
from motor_drive.core.transforms import wrap_angle

T_S = 80e-6


def _g(x, mp):
    """Continuous g(x) recovered from the Euler step at zero input."""
    return (np.array(predict_state(x, (0.0, 0.0), mp, 1.0)) - np.asarray(x))


def test_jacobian_equals_central_differences(etel, rng):
    """The analytic grad g of (6.15) (with sin(p x_p), erratum) matches numerics."""
    for _ in range(20):
        x = np.array([*rng.normal(size=2), rng.uniform(-2, 2), rng.uniform(0, 0.2),
                      rng.normal() * 5])
        J = np.array(jacobian(x, etel))
        num = np.zeros((5, 5))
        for j in range(5):
            h = 1e-7 * max(1.0, abs(x[j]))
            e = np.zeros(5)
            e[j] = h
            num[:, j] = (_g(x + e, etel) - _g(x - e, etel)) / (2 * h)
        np.testing.assert_allclose(J, num, rtol=1e-5, atol=1e-3)


def test_process_noise_conventions():
    """Digest §4.6: L = (Ts^2 R1[:4], R1[4]); D = (R1[:4], R1[4]/Ts^2); A = Ts^2 R1."""
    R1 = (10.0, 10.0, 1e-7, 1e-6, 10.0)
    L = process_noise(EkfConfig(R1=R1, convention='L'), T_S)
    D = process_noise(EkfConfig(R1=R1, convention='D'), T_S)
    A = process_noise(EkfConfig(R1=R1, convention='A'), T_S)
    np.testing.assert_allclose(L, [6.4e-8, 6.4e-8, 6.4e-16, 6.4e-15, 10.0])
    np.testing.assert_allclose(D, [10.0, 10.0, 1e-7, 1e-6, 10.0 / 6.4e-9])
    np.testing.assert_allclose(A, [6.4e-8, 6.4e-8, 6.4e-16, 6.4e-15, 6.4e-8])
    # P0 = B R1 B^T = Ts^2 R1 (6.25); a known position spread replaces the x_p entry
    np.testing.assert_allclose(np.diag(initial_covariance(EkfConfig(), T_S, 1e-3))[3], 1e-6)


@pytest.mark.parametrize('convention,discretisation', [('L', 'euler'), ('D', 'euler'),
                                                        ('L', 'zoh')])
def test_fast_path_gives_the_filterpy_numbers(etel, convention, discretisation, rng):
    """FastEkf and the filterpy ExtendedKalmanFilter agree step by step on random data."""
    cfg = EkfConfig(convention=convention, discretisation=discretisation)
    a = FilterpyEkf(etel, cfg, T_S, 0.05)
    b = FastEkf(etel, cfg, T_S, 0.05)
    for _ in range(3000):
        z = rng.normal(size=2)
        u = rng.normal(size=2) * 20
        a.update(z)
        b.update(z)
        np.testing.assert_allclose(a.nis, b.nis, rtol=1e-9)
        a.predict(u)
        b.predict(u)
    np.testing.assert_allclose(a.x_list(), b.x_list(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.P_array(), b.P_array(), rtol=1e-8, atol=1e-18)


def _l_e2(implementation, duration=0.25):
    cfg = DriveConfig()
    return dataclasses.replace(
        cfg, ekf=dataclasses.replace(cfg.ekf, implementation=implementation),
        run=dataclasses.replace(cfg.run, duration=duration, seed=5),
        reference=dataclasses.replace(cfg.reference, kind='multi_step',
                                      positions=(0.03, 0.08)))


def _unquantised(cfg):
    # ADC rounding is discontinuous: a 1e-15 A difference can flip one LSB and the two
    # closed loops then drift apart by noise-sized amounts; without it they must agree.
    return dataclasses.replace(cfg, sensor=dataclasses.replace(cfg.sensor, adc_bits=0))


def test_fast_and_filterpy_give_the_same_closed_loop_run():
    """A whole closed-loop sensorless run (noise on): the same trajectory with either EKF."""
    a = run_in_process(_unquantised(_l_e2('filterpy')))
    b = run_in_process(_unquantised(_l_e2('fast')))
    np.testing.assert_allclose(a['x_hat'], b['x_hat'], rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(a['x_true'], b['x_true'], rtol=0, atol=1e-9)


def test_covariance_stays_symmetric_positive_definite(etel, rng):
    ekf = FastEkf(etel, EkfConfig(), T_S, 0.05)
    for _ in range(2000):
        ekf.predict(rng.normal(size=2) * 10)
        ekf.update(rng.normal(size=2))
        P = ekf.P_array()
        np.testing.assert_array_equal(P, P.T)      # symmetrised after each update (4.23)
    assert np.all(np.linalg.eigvalsh(P) > 0)


def test_zoh_transition_is_the_jacobian_of_the_zoh_prediction(etel, rng):
    """A_k of the 'zoh' discretisation equals central differences of its state map."""
    for _ in range(10):
        x = np.array([*rng.normal(size=2), rng.uniform(-2, 2), rng.uniform(0, 0.2), 3.0])
        u = tuple(rng.normal(size=2) * 10)
        A = np.array(transition(x, etel, T_S, zoh=True))
        num = np.zeros((5, 5))
        for j in range(5):
            h = 1e-7 * max(1.0, abs(x[j]))
            e = np.zeros(5)
            e[j] = h
            num[:, j] = (np.array(predict_state(x + e, u, etel, T_S, True))
                         - np.array(predict_state(x - e, u, etel, T_S, True))) / (2 * h)
        np.testing.assert_allclose(A, num, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize('discretisation,bound_deg', [('euler', 2.5), ('zoh', 0.6)])
def test_noise_free_estimate_tracks_the_true_position(discretisation, bound_deg):
    """
    Exact model, no noise, true start, sensorless L-E2: the angle error stays small.

    Bounds: Persson L-S2 reports < 0.6 deg el (§6.6.2); the literal Euler prediction (4.18)
    lags the EMF angle by half a sample, which costs up to 2 deg el here (README).
    """
    cfg = _l_e2('fast', duration=0.3)
    cfg = dataclasses.replace(cfg, sensor=dataclasses.replace(
        cfg.sensor, noise_std=0.0, adc_bits=0, encoder_resolution=0.0),
        ekf=dataclasses.replace(cfg.ekf, discretisation=discretisation))
    tr = run_in_process(cfg)
    err = np.degrees(np.abs(wrap_angle(tr['theta_hat'] - tr['theta_true'])))
    assert err.max() < bound_deg, f'max angle error {err.max():.2f} deg el'
