"""Stator-frame EKF, Persson §4.6, (6.9), (6.21): Jacobian, implementations, convergence."""

import dataclasses

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter

from motor_drive.core.ekf import (EkfConfig, FastEkf, FilterpyEkf, initial_covariance,
                                  jacobian, predict_state, process_noise, transition)
from motor_drive.core.motors.stator_frame import StatorFrameMotor
from motor_drive.core.scenario import DriveConfig, run_in_process
from motor_drive.core.transforms import wrap_angle

T_S = 80e-6


def _g(x, mp):
    """Continuous g(x) recovered from the Euler step at zero input."""
    return (np.array(predict_state(x, (0.0, 0.0), mp, 1.0)) - np.asarray(x))


def _central_differences(f, x, rel: float = 1e-7) -> np.ndarray:
    """The Jacobian of f at x by central differences, steps relative to |x_j| (at least 1)."""
    columns = []
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = rel * max(1.0, abs(x[j]))
        columns.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * e[j]))
    return np.array(columns).T


def test_jacobian_equals_central_differences(etel, rng):
    """The analytic grad g of (6.15) (with sin(p x_p), erratum) matches numerics."""
    for _ in range(20):
        x = np.array([*rng.normal(size=2), rng.uniform(-2, 2), rng.uniform(0, 0.2),
                      rng.normal() * 5])
        np.testing.assert_allclose(jacobian(x, etel),
                                   _central_differences(lambda y: _g(y, etel), x),
                                   rtol=1e-5, atol=1e-3)


def _reference_ekf(mp, cfg):
    """
    A filterpy EKF built here from the plant's own motor (not the estimator's functions):
    x+ = x + T_s f(x, u) with f = StatorFrameMotor.derivatives and the load state held
    (Persson (4.18), (6.21)), F by central differences of that map.
    """
    motor = StatorFrameMotor(mp)

    def step(x, u):
        return np.append(x[:4] + T_S * np.array(motor.derivatives(x[:4], u, x[4])), x[4])

    def jacobian_of_step(x, u):
        return _central_differences(lambda y: step(y, u), x, 1e-6)

    kf = ExtendedKalmanFilter(dim_x=5, dim_z=2)
    kf.x = np.array([0.0, 0.0, 0.0, 0.05, 0.0])
    kf.P = initial_covariance(cfg, T_S)
    kf.Q = np.diag(process_noise(cfg, T_S))
    kf.R = np.diag(cfg.R2)
    return kf, step, jacobian_of_step


@pytest.mark.parametrize('convention, walk_moving', [('L', 0.0), ('D', 0.0), ('L', 100.0)])
def test_both_filters_equal_a_reference_built_on_the_plant_model(etel, convention,
                                                                 walk_moving, rng):
    """
    FastEkf and FilterpyEkf against the reference EKF above, step by step on random data;
    with the scheduled walk, the load's Q is 10 x R1[4] at 0.5 m/s and beyond, R1[4] at rest.
    """
    cfg = EkfConfig(convention=convention, load_walk_moving=walk_moving, load_walk_speed=0.5)
    filters = [FilterpyEkf(etel, cfg, T_S, 0.05), FastEkf(etel, cfg, T_S, 0.05)]
    ref, step, jacobian_of_step = _reference_ekf(etel, cfg)
    H = np.hstack([np.eye(2), np.zeros((2, 3))])
    for _ in range(3000):
        z = rng.normal(size=2)
        u = rng.normal(size=2) * 20
        ref.update(z, lambda _x: H, lambda x: x[:2])
        for f in filters:
            f.update(z)
            np.testing.assert_allclose(f.nis, ref.y @ ref.SI @ ref.y, rtol=1e-6)
        F = jacobian_of_step(ref.x, u)
        if walk_moving:
            ref.Q[4, 4] = cfg.R1[4] * (1.0 + 9.0 * min(1.0, abs(ref.x[2]) / 0.5))
        ref.x = step(ref.x, u)
        ref.P = F @ ref.P @ F.T + ref.Q
        for f in filters:
            f.predict(u)
    for f in filters:
        np.testing.assert_allclose(f.x_list(), ref.x, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(f.P_array(), ref.P, rtol=1e-5, atol=1e-15)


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


def _nis_run(noise_std: float, discretisation: str) -> np.ndarray:
    """L-E2 with the encoder closing the loop, the EKF's R2 matched to sigma = 0.05 A."""
    cfg = _l_e2('fast', duration=0.3)
    # Persson (3.4): alpha = a, beta = (b - c)/sqrt3: three independent phase sensors of
    # sigma give var(i_alpha) = sigma^2, var(i_beta) = 2/3 sigma^2, uncorrelated
    matched = (0.05 ** 2, 2.0 / 3.0 * 0.05 ** 2)
    cfg = dataclasses.replace(
        cfg, ekf=dataclasses.replace(cfg.ekf, R2=matched, discretisation=discretisation),
        sensor=dataclasses.replace(cfg.sensor, noise_std=noise_std, adc_bits=0),
        controller=dataclasses.replace(cfg.controller, feedback='encoder'))
    return np.asarray(run_in_process(cfg)['nis'])[100:]


@pytest.mark.parametrize('discretisation', ['euler', 'zoh'])
def test_nis_is_chi_square_when_r2_matches_the_sensor_noise(discretisation):
    """
    With R2 the covariance of the measured noise, the NIS is chi^2 with 2 degrees of
    freedom: mean 2, 95th percentile 5.99 (the mean of 3650 samples varies by ~0.03; the
    Euler model's 8 % decay error adds to it). Twice the noise: 4 times the NIS.
    """
    nis = _nis_run(0.05, discretisation)
    assert 1.8 < nis.mean() < 2.25
    assert 5.3 < np.percentile(nis, 95) < 6.7
    assert 7.0 < _nis_run(0.10, discretisation).mean() < 9.0


def test_covariance_stays_positive_definite(etel, rng):
    ekf = FastEkf(etel, EkfConfig(), T_S, 0.05)
    for _ in range(2000):
        ekf.predict(rng.normal(size=2) * 10)
        ekf.update(rng.normal(size=2))
        assert np.all(np.linalg.eigvalsh(ekf.P_array()) > 0)


def test_zoh_transition_is_the_jacobian_of_the_zoh_prediction(etel, rng):
    """A_k of the 'zoh' discretisation equals central differences of its state map."""
    for _ in range(10):
        x = np.array([*rng.normal(size=2), rng.uniform(-2, 2), rng.uniform(0, 0.2), 3.0])
        u = tuple(rng.normal(size=2) * 10)
        A = np.array(transition(x, etel, T_S, zoh=True))
        num = _central_differences(lambda y: predict_state(y, u, etel, T_S, True), x)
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
