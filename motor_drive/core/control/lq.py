"""
LQ state-feedback design, Persson (3.38)-(3.41), for the position loop of §6.5.2.

With force control the position plant is x = [v_p, x_p], u = i_q_ref, z = x_p:
dv/dt = (3 K_m / 2m) i_q - (K_f/m) v, dx/dt = v (Persson (6.43)); for any motor, the force
(or torque) constant k_F K_m over the inertia.
"""

import numpy as np
import scipy.linalg

__all__ = ['lq_gains', 'position_plant']


def position_plant(mp) -> tuple:
    """Return (A, B, M) of the force-controlled position loop of MotorParams, Persson (6.43)."""
    m = mp.inertia
    A = np.array([[-mp.K_f / m, 0.0], [1.0, 0.0]])
    B = np.array([[mp.force_constant / m], [0.0]])
    M = np.array([[0.0, 1.0]])
    return A, B, M


def lq_gains(A, B, M, Q1, Q2) -> tuple:
    """
    Return (K_q, K_r) minimising the integral of e^T Q1 e + u^T Q2 u.

    K_q = Q2^-1 B^T S with S from the Riccati equation (3.40); K_r = (M (B K_q - A)^-1 B)^-1
    for unit static gain (3.41). Q1 weights the states (Persson's M^T Q1 M, digest §3.3).
    """
    Q1 = np.atleast_2d(np.asarray(Q1, dtype=float))
    Q2 = np.atleast_2d(np.asarray(Q2, dtype=float))
    S = scipy.linalg.solve_continuous_are(A, B, Q1, Q2)
    K_q = np.linalg.solve(Q2, B.T @ S)
    K_r = np.linalg.inv(M @ np.linalg.solve(B @ K_q - A, B))
    return K_q.ravel(), float(K_r.ravel()[0])
