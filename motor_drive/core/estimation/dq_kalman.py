"""
Zhou 2018's Kalman filter (§3.2, Table 3.1) on filterpy's KalmanFilter: the hybrid stepper in
the rotor frame with the bilinear coupling moved into the input (3.3), so the model is linear.

    x = [i_d, i_q, w, theta, tau]    (tau the load torque, a random walk)
    u* = [u_d + L N w i_q, u_q - L N w i_d]                      (3.3)
    x+ = Phi x + Gamma u*,   z = [i_d, i_q, theta_1 ... theta_S]  (3.2), (3.9)

Phi and Gamma are forward Euler of the dq model (digest §4.2, with the signs the extraction
lost restored). The measured currents are turned into d/q through the first position
sensor's angle (the filter needs one: Zhou §3.2.2). The read-outs have the layout of the
stator-frame EKF's, x = [i_alpha, i_beta, w, theta, tau], so the drive, the lock monitor and
the messages take either filter; ``P`` stays in the filter's own (dq) coordinates.
"""

from filterpy.kalman import KalmanFilter
import numpy as np

from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import inverse_park, park, wrap_angle

__all__ = ['DqKalman', 'transition']


def transition(mp: MotorParams, T_s: float) -> tuple:
    """(Phi, Gamma) of Zhou (3.2), digest §4.2: constant, the coupling is in the input."""
    R, L, K, J = mp.R, mp.L, mp.force_constant, mp.inertia
    # the extraction lost the sign of Phi(2,3) and the T_s of Phi(3,3) (digest §8.5)
    Phi = np.array([[1 - T_s * R / L, 0, 0, 0, 0],
                    [0, 1 - T_s * R / L, -T_s * K / L, 0, 0],
                    [0, T_s * K / J, 1 - T_s * mp.K_f / J, 0, -T_s / J],
                    [0, 0, T_s, 1, 0],
                    [0, 0, 0, 0, 1]])
    Gamma = np.array([[T_s / L, 0], [0, T_s / L], [0, 0], [0, 0], [0, 0]])
    return Phi, Gamma


class DqKalman:
    """
    The filter with the stator-frame EKF's interface (ekf.FastEkf): ``update(i_ab,
    positions)`` with (z, variance) per position sensor, ``predict(u_ab)``.
    Q = diag(R1) and R = diag(R2) as given (Zhou tunes them directly, §3.2.3).
    """

    def __init__(self, mp: MotorParams, cfg, T_s: float, position: float,
                 position_std: float = 0.0) -> None:
        self.mp, self.cfg, self.T_s = mp, cfg, T_s
        self.kf = KalmanFilter(dim_x=5, dim_z=2, dim_u=2)
        self.kf.F, self.kf.B = transition(mp, T_s)
        self.kf.Q = np.diag(cfg.R1)
        self.R_currents = list(cfg.R2)
        self.nis = 0.0
        self.innovation = (0.0, 0.0)
        self.reset(position, position_std)

    def reset(self, position: float, position_std: float = 0.0) -> None:
        """At rest at ``position`` (rad), P0 = Q (Zhou gives none)."""
        self.kf.x = np.array([0.0, 0.0, 0.0, float(position), 0.0])
        self.kf.P = np.diag(self.cfg.R1).astype(float)
        if position_std > 0.0:
            self.kf.P[3, 3] = position_std ** 2

    def shift_position(self, dx: float) -> None:
        self.kf.x[3] += dx

    @property
    def theta_e(self) -> float:
        return wrap_angle(self.mp.p * float(self.kf.x[3]))

    def x_list(self) -> list:
        """[i_alpha, i_beta, w, theta, tau]: the currents back in the stator frame."""
        x = self.kf.x
        i_a, i_b = inverse_park(float(x[0]), float(x[1]), self.mp.p * float(x[3]))
        return [i_a, i_b, float(x[2]), float(x[3]), float(x[4])]

    def P_array(self) -> np.ndarray:
        return self.kf.P

    def P_flat(self) -> tuple:
        return tuple(self.kf.P.ravel().tolist())

    def update(self, i_ab, positions=()) -> None:
        """
        Measurement update with z = [i_d, i_q, theta_1 ... theta_S] (3.9); the currents are
        parked through the first sensor's angle (the estimate's when there is none).
        """
        theta = positions[0][0] if positions else float(self.kf.x[3])
        i_d, i_q = park(i_ab[0], i_ab[1], self.mp.p * theta)
        S = len(positions)
        z = np.array([i_d, i_q] + [p[0] for p in positions])
        H = np.zeros((2 + S, 5))
        H[0, 0] = H[1, 1] = 1.0
        H[2:, 3] = 1.0
        R = np.diag(self.R_currents + [p[1] for p in positions])
        self.kf.update(z, R=R, H=H)
        y = self.kf.y
        self.innovation = (float(y[0]), float(y[1]))
        self.nis = float(y @ self.kf.SI @ y)

    def predict(self, u_ab) -> None:
        """Time update with the voltage over the coming sample, decoupled as (3.3)."""
        x = self.kf.x
        u_d, u_q = park(u_ab[0], u_ab[1], self.mp.p * float(x[3]))
        w_L = self.mp.L * self.mp.p * float(x[2])
        self.kf.predict(u=np.array([u_d + w_L * float(x[1]), u_q - w_L * float(x[0])]))
