"""LQ design (Persson (3.38)-(3.41), (6.47)), PI with conditional integration (3.28), holding."""

import math

import numpy as np
import scipy.signal

from motor_drive.core.control.lq import lq_gains, position_plant
from motor_drive.core.control.pi import PiController
from motor_drive.core.control.position import ControllerConfig, PositionController


def test_lq_reproduces_persson_gains(etel):
    """Q1 = diag(62.1, 2.42e5), Q2 = 1 give K_q = [11, 492], K_r = 492 (6.47)."""
    A, B, M = position_plant(etel)
    K_q, K_r = lq_gains(A, B, M, np.diag([62.1, 2.42e5]), [[1.0]])
    np.testing.assert_allclose(K_q, [11.0, 492.0], atol=0.5)     # thesis prints integers
    np.testing.assert_allclose(K_r, 492.0, atol=0.5)


def test_lq_gain_agrees_with_pole_placement(etel):
    """An independent design (scipy place_poles at the LQ poles) gives the same K_q."""
    A, B, M = position_plant(etel)
    Q1 = np.diag([62.1, 2.42e5])
    K_q, _ = lq_gains(A, B, M, Q1, [[1.0]])
    poles = np.linalg.eigvals(A - B @ K_q[None, :])
    placed = scipy.signal.place_poles(A, B, poles).gain_matrix.ravel()
    np.testing.assert_allclose(K_q, placed, rtol=1e-6)
    np.testing.assert_allclose(sorted(poles.real), [-85.9, -85.9], atol=0.1)   # digest §9
    np.testing.assert_allclose(sorted(abs(poles.imag)), [11.5, 11.5], atol=0.1)


def test_static_gain_is_one(etel):
    """K_r = (M (B K_q - A)^-1 B)^-1 gives x = r in steady state (3.41)."""
    A, B, M = position_plant(etel)
    K_q, K_r = lq_gains(A, B, M, np.diag([62.1, 2.42e5]), [[1.0]])
    x_ss = np.linalg.solve(A - B @ K_q[None, :], -B * K_r).ravel()
    np.testing.assert_allclose(x_ss[1], 1.0, rtol=1e-12)


def test_conditional_integration_freezes_on_large_error():
    """Persson (3.28): the integral holds while |e| > e_freeze or while saturated."""
    pi = PiController(K_P=2.0, K_I=100.0, T_s=1e-3, e_freeze=1.0)
    pi.output(0.5, saturated=False)
    np.testing.assert_allclose(pi.integral, 0.05)
    pi.output(5.0, saturated=False)
    pi.output(0.5, saturated=True)
    np.testing.assert_allclose(pi.integral, 0.05)


def test_current_pi_cancels_the_electrical_pole(etel):
    """K_P = L w_c, K_I = R w_c: the zero K_I/K_P sits on R/L (pole-zero cancellation)."""
    ctl = PositionController(etel, ControllerConfig(), 80e-6, 43.9)
    np.testing.assert_allclose(ctl.pi_q.K_I / ctl.pi_q.K_P, etel.R / etel.L)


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
