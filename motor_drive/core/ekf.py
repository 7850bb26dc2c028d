"""
Stator-frame Extended Kalman filter with load-force state, Persson §4.6, (6.9), (6.21).

State x = [i_alpha, i_beta, v_p, x_p, F_L] (and R with ``estimate_resistance``, beyond the
thesis: issue 8); measurement y = [i_alpha, i_beta]; input u =
the voltage applied over the coming sample. Discretisation is Persson's (4.18): explicit
Euler prediction x+ = x + T_s (g(x) + B u) and A_k = I + T_s grad g. Persson's R1 (process)
and R2 (measurement) are filterpy's Q and R.

Two implementations give the same numbers (test_ekf.py checks it over a whole run):
``FilterpyEkf`` on filterpy's ExtendedKalmanFilter (the reference) and ``FastEkf``,
written out in plain Python floats for the in-process simulator, about 2x faster.
"""

import dataclasses
import math

from filterpy.kalman import ExtendedKalmanFilter
import numpy as np

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.transforms import wrap_angle

__all__ = ['EkfConfig', 'process_noise', 'initial_covariance', 'jacobian', 'predict_state',
           'transition',
           'FilterpyEkf', 'FastEkf', 'make_ekf']

# Persson (6.24) optimised covariances over (i_alpha, i_beta, v_p, x_p, F_L) and (6.23) R2;
# (6.24)'s printed "102" is read as 10^2 (digest §4.6).
PERSSON_R1 = (10.0, 10.0, 1e-7, 1e-6, 10.0)
PERSSON_R2 = (100.0, 100.0)


@dataclasses.dataclass(frozen=True)
class EkfConfig:
    """
    EKF design: covariances, their convention (digest §4.6) and the implementation.

    Conventions: 'L' (literal, default) Q = diag(T_s^2 R1[0:4], R1[4]) with the load in N;
    'D' Q = R1 on Persson's augmented state whose load is T_s F_L; 'A' Q = T_s^2 R1 on all.
    """

    R1: tuple[float, ...] = dataclasses.field(default=PERSSON_R1, metadata=spec(
        'mixed', gt=0.0, length=5, source='Persson (6.24)', doc='process covariance diagonal'))
    R2: tuple[float, ...] = dataclasses.field(default=PERSSON_R2, metadata=spec(
        'A^2', gt=0.0, length=2, source='Persson (6.24)', doc='measurement covariance'))
    convention: str = dataclasses.field(default='L', metadata=spec(
        choices=('L', 'D', 'A'), source='digest §4.6', doc='how R1 enters Q'))
    implementation: str = dataclasses.field(default='fast', metadata=spec(
        choices=('fast', 'filterpy'), doc='FastEkf or FilterpyEkf (same numbers)'))
    model: str = dataclasses.field(default='stator_frame', metadata=spec(
        choices=('stator_frame', 'dq_decoupled'), source='Persson §4.6 / Zhou §3.2',
        doc='Persson\'s stator-frame EKF (sensorless; position rows optional), or Zhou\'s '
            'linear dq filter with the decoupled input (needs a position sensor; R1, R2 are '
            'then its Q and R as given, Table 3.1)'))
    discretisation: str = dataclasses.field(default='euler', metadata=spec(
        choices=('euler', 'zoh'), source='Persson (4.18) = euler',
        doc='current prediction: explicit Euler, or exact decay + mid-sample EMF angle'))
    estimate_resistance: bool = dataclasses.field(default=False, metadata=spec(
        doc='beyond the thesis: the phase resistance as a sixth, random-walk state'))
    resistance_std: float = dataclasses.field(default=3.0, metadata=spec(
        '', gt=0.0, le=10.0, doc='initial 1-sigma of R relative to the nominal: wide, a drive '
        'model at 10 % of the true R (Table 6.2) must still converge'))
    resistance_walk: float = dataclasses.field(default=150.0, metadata=spec(
        'ohm/sqrt(s)', ge=0.0, le=1e3, doc='random walk of R: far faster than heating, since '
        'R also takes up the part of the bridge loss the drive\'s model misses, which turns '
        'with every current sign (at 30 or 60, L-E2 on the real motor with a drive model of '
        'R x 0.1 loses the lock)'))
    resistance_walk_homing: float = dataclasses.field(default=150.0, metadata=spec(
        'ohm/sqrt(s)', ge=0.0, le=1e3, doc='random walk of R while homing (until the homing '
        'shift), the default as resistance_walk\'s: at the stall R i_q and the EMF lie on one '
        'axis, and a fast walk lets R trade against the speed there'))
    inverter_drop: float = dataclasses.field(default=0.0, metadata=spec(
        'V', ge=0.0, le=100.0, doc='beyond the thesis: the per-leg voltage the drive expects '
        'to lose to its own dead time and device drop (u_dc t_d / T_s + V_device); the EKF '
        'subtracts it from the commanded voltage'))
    inverter_fade: float = dataclasses.field(default=0.1, metadata=spec(
        'A', gt=0.0, le=10.0, doc='the expected loss fades as tanh(i / this)'))
    load_walk_moving: float = dataclasses.field(default=0.0, metadata=spec(
        'as R1[4]', ge=0.0, le=1e6, doc='beyond the thesis: the load\'s R1 while the motor '
        'moves (0 = R1[4] always); a payload put on during a move needs a fast walk, a held '
        'axis a slow one'))
    load_walk_friction_run: float = dataclasses.field(default=0.0, metadata=spec(
        'as R1[4]', ge=0.0, le=1e6, doc='beyond the thesis: load_walk_moving while the '
        'start-up\'s friction run goes (0 = load_walk_moving then too): at its reversals '
        'the dry friction steps by twice its value, which a slow walk follows too late'))
    load_walk_speed: float = dataclasses.field(default=0.05, metadata=spec(
        'm/s or rad/s', gt=0.0, le=1e4, doc='the walk is load_walk_moving from this estimated '
        'speed on, falling linearly to R1[4] at rest'))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.model == 'dq_decoupled' and (self.estimate_resistance or self.load_walk_moving
                                             or self.load_walk_friction_run):
            raise ConfigError('ekf.estimate_resistance, ekf.load_walk_moving and '
                              'ekf.load_walk_friction_run need ekf.model = stator_frame')
        if self.estimate_resistance and self.discretisation != 'euler':
            raise ConfigError('ekf.estimate_resistance = true needs ekf.discretisation = '
                              f'euler, not {self.discretisation!r}')

    @property
    def n_states(self) -> int:
        """5 (Persson's state) or 6 with the resistance state."""
        return 6 if self.estimate_resistance else 5


def process_noise(cfg: EkfConfig, T_s: float) -> list:
    """Return the diagonal of the discrete process noise Q for the chosen convention."""
    r = cfg.R1
    if cfg.convention == 'L':
        q = [T_s ** 2 * v for v in r[:4]] + [r[4]]
    elif cfg.convention == 'D':
        # Persson's load state is T_s F_L (phi in (6.21) has no T_s): var(F_L) = R1[4]/T_s^2.
        q = list(r[:4]) + [r[4] / T_s ** 2]
    else:
        q = [T_s ** 2 * v for v in r]
    if cfg.estimate_resistance:
        q.append(cfg.resistance_walk ** 2 * T_s)
    return q


def initial_covariance(cfg: EkfConfig, T_s: float, position_std: float = 0.0,
                       R_nominal: float = 0.0) -> np.ndarray:
    """Return P0 = B R1 B^T = T_s^2 R1, Persson (6.25); a known position spread overrides."""
    p0 = [T_s ** 2 * v for v in cfg.R1]
    if position_std > 0.0:
        p0[3] = position_std ** 2
    if cfg.estimate_resistance:
        p0.append((cfg.resistance_std * R_nominal) ** 2)
    return np.diag(p0)


def _torque(mp, i_a: float, i_b: float, v: float, theta: float, s: float, c: float,
            F: float) -> float:
    """J d speed/dt of the shared model (motors.stator_frame): (6.9)/(6.21), (7.3)."""
    torque = mp.force_constant * (i_b * c - i_a * s) - mp.K_f * v - F
    K_C, h, phi = mp.detent
    if K_C:
        torque -= K_C * math.sin(h * theta + phi)        # Persson (7.3): cogging
    return torque


def predict_state(x, u_ab, mp: MotorParams, T_s: float, zoh: bool = False) -> list:
    """
    Return x + T_s (g(x) + B u), Persson (4.18) with (6.9) and (6.21), or (7.1)-(7.5).

    With ``zoh`` the two current states use the exact solution over the sample instead:
    i+ = a i + (1 - a)/R (u + e), a = exp(-T_s R/L), with the EMF e at the mid-sample
    angle p (x + v T_s/2). Deviation from (4.18), optional: at T_s R/L = 0.35 Euler is
    8 % off the true decay, and the start-of-sample EMF angle lags by p v T_s/2 (0.9 deg el
    at 2 m/s); together they are most of the L-S2 error (README).
    """
    i_a, i_b, v, xp, F = x[0], x[1], x[2], x[3], x[4]
    theta = mp.p * xp
    s = math.sin(theta)
    c = math.cos(theta)
    L = mp.L
    dv = T_s * _torque(mp, i_a, i_b, v, theta, s, c, F) / mp.inertia
    if len(x) == 6:            # resistance state, a random walk: R+ = R
        R = x[5]
        return [i_a + T_s * (u_ab[0] - R * i_a + mp.K_m * v * s) / L,
                i_b + T_s * (u_ab[1] - R * i_b - mp.K_m * v * c) / L,
                v + dv, xp + T_s * v, F, R]
    if zoh:
        a = math.exp(-T_s * mp.R / L)
        b = (1.0 - a) / mp.R
        th = mp.p * (xp + 0.5 * T_s * v)
        return [a * i_a + b * (u_ab[0] + mp.K_m * v * math.sin(th)),
                a * i_b + b * (u_ab[1] - mp.K_m * v * math.cos(th)),
                v + dv, xp + T_s * v, F]
    return [i_a + T_s * (u_ab[0] - mp.R * i_a + mp.K_m * v * s) / L,
            i_b + T_s * (u_ab[1] - mp.R * i_b - mp.K_m * v * c) / L,
            v + dv,
            xp + T_s * v,
            F]


def transition(x, mp: MotorParams, T_s: float, zoh: bool = False) -> list:
    """Return A_k = I + T_s grad g (4.18); with ``zoh`` the current rows of that map."""
    G = jacobian(x, mp)
    n = len(G)
    A = [[(1.0 if i == j else 0.0) + T_s * G[i][j] for j in range(n)] for i in range(n)]
    if zoh:
        v, xp = x[2], x[3]
        a = math.exp(-T_s * mp.R / mp.L)
        b = (1.0 - a) / mp.R
        th = mp.p * (xp + 0.5 * T_s * v)
        s, c = math.sin(th), math.cos(th)
        k = mp.K_m * b
        h = 0.5 * T_s * mp.p
        A[0] = [a, 0.0, k * (s + v * c * h), k * v * mp.p * c, 0.0]
        A[1] = [0.0, a, -k * (c - v * s * h), k * v * mp.p * s, 0.0]
    return A


def jacobian(x, mp: MotorParams) -> list:
    """
    Return grad g of (6.9) + (6.21), Persson (6.15) with sin(p x_p) [erratum], or of
    (7.1)-(7.5) + load, (7.9) as corrected in digest §10.3 (the cogging derivative
    -h p K_C cos(h theta_e + phi)/J); 5 rows, or 6 with the resistance state x[5]
    (d(di/dt)/dR = -i/L).
    """
    i_a, i_b, v, xp = x[0], x[1], x[2], x[3]
    theta = mp.p * xp
    s = math.sin(theta)
    c = math.cos(theta)
    L, p, K_m, m = mp.L, mp.p, mp.K_m, mp.inertia
    a = mp.force_constant / m
    R = x[5] if len(x) == 6 else mp.R
    g23 = a * p * (-i_b * s - i_a * c)
    K_C, h, phi = mp.detent
    if K_C:
        g23 -= h * p * K_C * math.cos(h * theta + phi) / m
    G = [[-R / L, 0.0, K_m * s / L, p * K_m * v * c / L, 0.0],
         [0.0, -R / L, -K_m * c / L, p * K_m * v * s / L, 0.0],
         [-a * s, a * c, -mp.K_f / m, g23, -1.0 / m],
         [0.0, 0.0, 1.0, 0.0, 0.0],
         [0.0, 0.0, 0.0, 0.0, 0.0]]
    if len(x) == 6:
        for row, d in zip(G, (-i_a / L, -i_b / L, 0.0, 0.0, 0.0)):
            row.append(d)
        G.append([0.0] * 6)
    return G


class _EkfBase:
    """State and read-outs common to both implementations."""

    def __init__(self, mp: MotorParams, cfg: EkfConfig, T_s: float) -> None:
        self.mp = mp
        self.cfg = cfg
        self.T_s = T_s
        self.zoh = cfg.discretisation == 'zoh'
        self.q_diag = process_noise(cfg, T_s)
        self.set_moving_walk(cfg.load_walk_moving)
        self.nis = 0.0
        self.innovation = (0.0, 0.0)

    @property
    def theta_e(self) -> float:
        """Estimated electrical angle (rad), wrapped."""
        return wrap_angle(self.mp.p * self.x_list()[3])

    def set_moving_walk(self, walk: float) -> None:
        """Set the load's R1 while moving (as load_walk_moving; 0: Persson's R1[4] always)."""
        self.q_load_moving = self.q_diag[4] * walk / self.cfg.R1[4]

    def load_walk(self, v: float) -> float:
        """Q of the load for the estimated speed v: Persson (6.21)'s walk, scheduled."""
        q = self.q_diag[4]
        if self.q_load_moving == 0.0:
            return q
        return q + (self.q_load_moving - q) * min(1.0, abs(v) / self.cfg.load_walk_speed)

    def set_inductance(self, L: float) -> None:
        """Predict with inductance L (H) from the next sample: a measured, not a datasheet L."""
        self.mp = dataclasses.replace(self.mp, L=L)


class FilterpyEkf(_EkfBase):
    """Persson's EKF on filterpy.kalman.ExtendedKalmanFilter (the reference implementation)."""

    def __init__(self, mp, cfg, T_s, position: float, position_std: float = 0.0) -> None:
        super().__init__(mp, cfg, T_s)
        self.kf = ExtendedKalmanFilter(dim_x=cfg.n_states, dim_z=2)
        self.kf.Q = np.diag(self.q_diag)
        self.kf.R = np.diag(cfg.R2)
        self.reset(position, position_std)

    def reset(self, position: float, position_std: float = 0.0) -> None:
        """Initialise at rest at ``position`` (m), Persson §4.9: x0 = [0, 0, 0, x, 0(, R)]."""
        x0 = [0.0, 0.0, 0.0, float(position), 0.0]
        if self.cfg.estimate_resistance:
            x0.append(self.mp.R)
        self.kf.x = np.array(x0)
        self.kf.P = initial_covariance(self.cfg, self.T_s, position_std, self.mp.R)

    def shift_position(self, dx: float) -> None:
        """Move the position estimate by dx (m); P unchanged (a whole-period correction)."""
        self.kf.x[3] += dx

    def set_currents(self, i_ab) -> None:
        """Set the current states to measured currents (A): a restart with current flowing."""
        self.kf.x[:2] = i_ab

    def x_list(self) -> list:
        return self.kf.x.tolist()

    def P_array(self) -> np.ndarray:
        return self.kf.P

    def P_flat(self) -> tuple:
        """Persson's 5 x 5 block of P, row-major (the message's covariance)."""
        return tuple(self.kf.P[:5, :5].ravel().tolist())

    def update(self, i_ab, positions=()) -> None:
        """
        Measurement update with the measured currents (A), then symmetrise P (4.23); then
        one row per position sensor, (reading, variance) in ``positions``.
        """
        z = np.asarray(i_ab, dtype=float)
        H = np.hstack([np.eye(2), np.zeros((2, self.cfg.n_states - 2))])
        self.kf.update(z, lambda _x: H, lambda x: x[:2])
        self.kf.P = 0.5 * (self.kf.P + self.kf.P.T)
        self.innovation = (float(self.kf.y[0]), float(self.kf.y[1]))
        self.nis = float(self.kf.y @ self.kf.SI @ self.kf.y)
        for z_p, variance in positions:
            self._update_position(z_p, variance)

    def _update_position(self, z: float, variance: float) -> None:
        """A position row, Zhou (3.9): H = e_4, processed after the currents (R diagonal)."""
        P = self.kf.P
        K = P[:, 3] / (P[3, 3] + variance)
        self.kf.x = self.kf.x + K * (z - self.kf.x[3])
        self.kf.P = P - np.outer(K, P[3, :])

    def set_resistance(self, R: float, std: float) -> None:
        """Set the resistance state (ohm) and its 1-sigma, uncorrelated with the rest."""
        self.kf.x[5] = R
        self.kf.P[5, :] = 0.0
        self.kf.P[:, 5] = 0.0
        self.kf.P[5, 5] = std ** 2

    def set_resistance_walk(self, walk: float) -> None:
        """Set the random walk of the resistance state (ohm/sqrt(s)) from the next sample."""
        self.kf.Q[5, 5] = walk ** 2 * self.T_s

    def predict(self, u_ab) -> None:
        """Time update to the next sample with the voltage applied over it (V)."""
        self.kf.F = np.array(transition(self.kf.x, self.mp, self.T_s, self.zoh))
        self.kf.Q[4, 4] = self.load_walk(self.kf.x[2])
        self.kf.x = np.array(predict_state(self.kf.x, u_ab, self.mp, self.T_s, self.zoh))
        self.kf.P = self.kf.F @ self.kf.P @ self.kf.F.T + self.kf.Q


class FastEkf(_EkfBase):
    """The same filter in plain Python floats, exploiting H = [I 0] and the sparse Jacobian."""

    def __init__(self, mp, cfg, T_s, position: float, position_std: float = 0.0) -> None:
        super().__init__(mp, cfg, T_s)
        self.R2 = cfg.R2
        self.reset(position, position_std)

    def reset(self, position: float, position_std: float = 0.0) -> None:
        """Initialise at rest at ``position`` (m), Persson §4.9: x0 = [0, 0, 0, x, 0]."""
        self.x = [0.0, 0.0, 0.0, float(position), 0.0]
        self.P = initial_covariance(self.cfg, self.T_s, position_std).tolist()

    def shift_position(self, dx: float) -> None:
        """Move the position estimate by dx (m); P unchanged (a whole-period correction)."""
        self.x[3] += dx

    def set_currents(self, i_ab) -> None:
        """Set the current states to measured currents (A): a restart with current flowing."""
        self.x[0], self.x[1] = i_ab

    def x_list(self) -> list:
        return list(self.x)

    def P_array(self) -> np.ndarray:
        return np.array(self.P)

    def P_flat(self) -> tuple:
        return tuple(v for row in self.P for v in row)

    def update(self, i_ab, positions=()) -> None:
        """
        Measurement update P = P - K S K^T, Persson (4.9), then symmetrise (4.23); then one
        row per position sensor, (reading, variance) in ``positions``.
        """
        P, x = self.P, self.x
        y0 = i_ab[0] - x[0]
        y1 = i_ab[1] - x[1]
        s00 = P[0][0] + self.R2[0]
        s01 = 0.5 * (P[0][1] + P[1][0])
        s11 = P[1][1] + self.R2[1]
        det = s00 * s11 - s01 * s01
        i00, i01, i11 = s11 / det, -s01 / det, s00 / det
        # H = [I 0]: P H^T is columns 0, 1 of P; K = P H^T S^-1; K S K^T = K (P H^T)^T
        ph = [(r[0], r[1]) for r in P]
        K = [(a * i00 + b * i01, a * i01 + b * i11) for a, b in ph]
        self.x = [xi + k0 * y0 + k1 * y1 for xi, (k0, k1) in zip(x, K)]
        newP = [[pij - k0 * a - k1 * b for pij, (a, b) in zip(row, ph)]
                for row, (k0, k1) in zip(P, K)]
        self.P = [[0.5 * (newP[i][j] + newP[j][i]) for j in range(5)] for i in range(5)]
        self.innovation = (y0, y1)
        self.nis = y0 * (i00 * y0 + i01 * y1) + y1 * (i01 * y0 + i11 * y1)
        for z_p, variance in positions:
            self._update_position(z_p, variance)

    def _update_position(self, z: float, variance: float) -> None:
        """A position row, Zhou (3.9): H = e_4, processed after the currents (R diagonal)."""
        P = self.P
        p3 = P[3]
        s = p3[3] + variance
        K = [v / s for v in p3]           # P symmetric: P H^T = row 3
        y = z - self.x[3]
        self.x = [xi + k * y for xi, k in zip(self.x, K)]
        self.P = [[pij - k * b for pij, b in zip(row, p3)] for row, k in zip(P, K)]

    def predict(self, u_ab) -> None:
        """Time update P = F P F^T + Q, written out for the zeros of F."""
        A = transition(self.x, self.mp, self.T_s, self.zoh)
        T = self.T_s
        (f00, _, f02, f03, _), (_, f11, f12, f13, _), (f20, f21, f22, f23, f24) = A[:3]
        P0, P1, P2, P3, P4 = self.P
        M = ([f00 * a + f02 * c + f03 * d for a, c, d in zip(P0, P2, P3)],
             [f11 * b + f12 * c + f13 * d for b, c, d in zip(P1, P2, P3)],
             [f20 * a + f21 * b + f22 * c + f23 * d + f24 * e
              for a, b, c, d, e in zip(P0, P1, P2, P3, P4)],
             [T * c + d for c, d in zip(P2, P3)],
             list(P4))
        q = self.q_diag
        newP = [[f00 * m0 + f02 * m2 + f03 * m3,
                 f11 * m1 + f12 * m2 + f13 * m3,
                 f20 * m0 + f21 * m1 + f22 * m2 + f23 * m3 + f24 * m4,
                 T * m2 + m3,
                 m4] for m0, m1, m2, m3, m4 in M]
        for i in range(4):
            newP[i][i] += q[i]
        newP[4][4] += self.load_walk(self.x[2])
        self.P = newP
        self.x = predict_state(self.x, u_ab, self.mp, self.T_s, self.zoh)


def make_ekf(mp, cfg: EkfConfig, T_s: float, position: float, position_std: float = 0.0):
    """
    Return the configured implementation initialised at ``position`` (m); FastEkf is
    written out for Persson's 5 states, so the resistance state runs on filterpy.
    """
    if cfg.model == 'dq_decoupled':
        from motor_drive.core.estimation.dq_kalman import DqKalman
        return DqKalman(mp, cfg, T_s, position, position_std)
    cls = FastEkf if cfg.implementation == 'fast' and cfg.n_states == 5 else FilterpyEkf
    return cls(mp, cfg, T_s, position, position_std)
