"""LQ design (Persson (3.38)-(3.41), (6.47)), PI with conditional integration (3.28), holding."""

import math

import numpy as np
import scipy.linalg
import scipy.signal

from motor_drive.core.control.lq import lq_gains, position_plant
from motor_drive.core.control.pi import PiController
from motor_drive.core.control.position import ControllerConfig, PositionController
from motor_drive.core.inverter import InverterConfig
from motor_drive.core.loads import LoadConfig
from motor_drive.core.motors.linear_pmsm import LinearPmsm
from motor_drive.core.plant import SimulatedPlant

from conftest import EXACT


def test_lq_reproduces_persson_gains(etel):
    """Q1 = diag(62.1, 2.42e5), Q2 = 1 give K_q = [11, 492], K_r = 492 (6.47)."""
    A, B, M = position_plant(etel)
    K_q, K_r = lq_gains(A, B, M, np.diag([62.1, 2.42e5]), [[1.0]])
    np.testing.assert_allclose(K_q, [11.0, 492.0], atol=0.5)     # thesis prints integers
    np.testing.assert_allclose(K_r, 492.0, atol=0.5)


def _cost_matrix(A, B, K, Q1, Q2):
    """P with x0^T P x0 = the LQ cost of state feedback u = -K x from x0 (a Lyapunov solve)."""
    A_cl = A - B @ K
    return scipy.linalg.solve_continuous_lyapunov(A_cl.T, -(Q1 + K.T @ Q2 @ K))


def test_lq_gain_is_optimal(etel, rng):
    """
    Checked without the Riccati solver: the cost matrix of K_q (a Lyapunov equation) solves
    the Riccati equation (3.40) and gives K_q = Q2^-1 B^T P back, and every perturbed gain
    costs more. The closed-loop poles are the digest's (§9).
    """
    A, B, M = position_plant(etel)
    Q1, Q2 = np.diag([62.1, 2.42e5]), np.array([[1.0]])
    K = lq_gains(A, B, M, Q1, Q2)[0][None, :]
    P = _cost_matrix(A, B, K, Q1, Q2)
    riccati = A.T @ P + P @ A - P @ B @ np.linalg.solve(Q2, B.T) @ P + Q1
    assert np.abs(riccati).max() < 1e-9 * np.abs(Q1).max()
    np.testing.assert_allclose(K, np.linalg.solve(Q2, B.T @ P), rtol=1e-9)
    for _ in range(20):
        worse = K * (1.0 + 0.05 * rng.standard_normal(K.shape))
        assert np.trace(_cost_matrix(A, B, worse, Q1, Q2)) > np.trace(P)
    poles = np.linalg.eigvals(A - B @ K)
    np.testing.assert_allclose(sorted(poles.real), [-85.9, -85.9], atol=0.1)   # digest §9
    np.testing.assert_allclose(sorted(abs(poles.imag)), [11.5, 11.5], atol=0.1)


def _exact_plant(etel, x0):
    return SimulatedPlant(LinearPmsm(etel), InverterConfig(), EXACT, LoadConfig(), x0,
                          np.random.default_rng(0))


def test_a_step_on_the_motor_follows_the_lq_design_to_the_target(etel):
    """
    The cascade on the simulated motor (true angle and speed): a 2 mm step ends on the target
    (K_r gives unit static gain, (3.41)) and follows the linear 2-state design of (6.43)
    within 3 % of the step, the ratio of the position poles to the current bandwidth
    (86 / 3000 rad/s): the current loops and the sample delay are all the design leaves out.
    """
    plant = _exact_plant(etel, 0.05)
    ctl = PositionController(etel, ControllerConfig(), plant.inverter.T_s, plant.u_max)
    n = int(0.15 / plant.inverter.T_s)
    x = np.empty(n)
    for k in range(n):
        i_v_x = plant.measure().i_ab, etel.p * plant.x[3], plant.x[2], plant.x[3]
        plant.apply(ctl.step(*i_v_x, 0.052).u_ab, True)
        plant.advance()
        x[k] = plant.x[3]
    A, B, M = position_plant(etel)
    K_q, K_r = ctl.K_q, ctl.K_r
    design = scipy.signal.StateSpace(A - B @ np.array([K_q]), B * K_r, M, 0.0)
    t = np.arange(1, n + 1) * plant.inverter.T_s
    _, y, _ = scipy.signal.lsim(design, np.full(n, 0.002), t)
    assert abs(x[-1] - 0.052) < 1e-6
    assert np.abs(x - 0.05 - y).max() < 0.03 * 0.002


def test_the_current_loop_is_first_order_at_its_bandwidth(etel):
    """
    K_P = L w_c, K_I = R w_c cancel the winding's pole: a d-axis step (no force at
    theta_e = 0) rises as 1 - exp(-w_c t): 63 % at 1/w_c (within a sample), no overshoot,
    within 1 % from 5/w_c (e^-5 = 0.7 %). K_I half as large misses by 10 %; twice
    as large overshoots by 25 %.
    """
    plant = _exact_plant(etel, 2 * etel.pole_period)
    cfg = ControllerConfig()
    ctl = PositionController(etel, cfg, plant.inverter.T_s, plant.u_max)
    T_s, w_c = plant.inverter.T_s, cfg.current_bandwidth
    i_d = []
    for _ in range(int(3e-3 / T_s)):
        u_d = ctl.pi_d.output(2.0 - plant.measure().i_ab[0], False)
        plant.apply((u_d, 0.0), True)
        plant.advance()
        i_d.append(plant.x[0])
    i_d = np.array(i_d) / 2.0
    t = np.arange(1, len(i_d) + 1) * T_s
    assert abs(t[np.argmax(i_d >= 1 - math.exp(-1))] - 1 / w_c) <= T_s
    assert i_d.max() < 1.01
    assert np.abs(i_d[t >= 5 / w_c] - 1.0).max() < 0.01


def test_conditional_integration_freezes_on_large_error():
    """Persson (3.28): the integral holds while |e| > e_freeze or while saturated."""
    pi = PiController(K_P=2.0, K_I=100.0, T_s=1e-3, e_freeze=1.0)
    pi.output(0.5, saturated=False)
    np.testing.assert_allclose(pi.integral, 0.05)
    pi.output(5.0, saturated=False)
    pi.output(0.5, saturated=True)
    np.testing.assert_allclose(pi.integral, 0.05)


def test_current_reference_saturates_and_holding_rule(etel):
    """i_q_ref is limited to i_max; near the target i_d_ref = max(0, 1.5 - |i_q|) (6.46)."""
    cfg = ControllerConfig(i_max=4.0)
    ctl = PositionController(etel, cfg, 80e-6, 43.9)
    out = ctl.step((0.0, 0.0), 0.0, 0.0, 0.03, 0.13)
    assert out.i_q_ref == 4.0 and out.i_d_ref == 0.0
    theta = 0.5
    i_q = 0.4
    i_ab = (-i_q * math.sin(theta), i_q * math.cos(theta))
    out = ctl.step(i_ab, theta, 0.0, 0.0800, 0.0805)
    np.testing.assert_allclose(out.i_d_ref, 1.5 - i_q, atol=1e-12)
    out = ctl.step(i_ab, theta, 0.0, 0.05, 0.08)           # far from the target: no lock
    assert out.i_d_ref == 0.0


def test_decoupling_feed_forward_terms(etel):
    """At zero current error the voltages are the feed-forward of (6.41)/(6.42)."""
    cfg = ControllerConfig(current_bandwidth=1e-6)          # PI contributes ~nothing
    ctl = PositionController(etel, cfg, 80e-6, 1e3)
    v, theta = 1.0, 0.0
    i_q = 2.0
    out = ctl.step((0.0, i_q), theta, v, 0.05, 0.05 + (i_q + 11.0 * v) / 492.0)
    np.testing.assert_allclose(out.u_d, -etel.L * etel.p * v * i_q, rtol=1e-3)
    np.testing.assert_allclose(out.u_q, etel.K_m * v, rtol=1e-3)
