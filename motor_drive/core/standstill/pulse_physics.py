"""
The saturating HSM winding under large current pulses: the plant side of Persson §5.3.

The thesis measures the pulses (Figs 5.4-5.5) but gives no model; this one is an assumption,
fitted to those figures. The magnets bias each winding's teeth with a flux m that follows
the rotor, m_a = lambda_m cos(theta_e), m_b = lambda_m sin(theta_e). The winding's flux
saturates as lambda_s tanh((L_0 i + m) / lambda_s), so its incremental inductance is

    L(i) = L_0 cosh^2(m / lambda_s) / cosh^2((L_0 i + m) / lambda_s)

which is L_0 at i = 0 for every rotor angle (Persson §7.3.1 measured no dL/dtheta with a
1 V small signal) but falls when a pulse adds to the magnets' flux and rises when it opposes
it: the peak current of a fixed voltage pulse depends on the angle, polarity included. The
reset pulse leaves a remanent flux lambda_r (sign of the last pulse) that shifts the next
pulse's bias, which makes the curves asymmetric (Fig. 5.5: about -0.5 ... 1 A). Each
electrical period (tooth and magnet) has its own spread of lambda_m and of the bias angle,
drawn from ``spread_seed``: one seed is one manufactured motor.

Fitted (defaults; ``motor_drive_standstill pulses`` prints them): Delta i = |i+| - |i-| of
-0.53 ... 0.99 A over one electrical period (thesis about -0.5 ... 1 A), peaks 3.0-4.0 A
(thesis 2.4-3.8 A: the model does not lower the opposed peaks below the linear 3.1 A as
much as the real motor does), atan2 error sigma about 24 deg el (thesis 22.4 deg).
The rotor does not move during a pulse (the thesis's observation; 0.1 ms pulses).
"""

import dataclasses
import math

import numpy as np

from motor_drive.core.config import check_fields, spec

__all__ = ['PulsePhysicsConfig', 'PulseFrontEnd']


@dataclasses.dataclass(frozen=True)
class PulsePhysicsConfig:
    """The winding's large-signal saturation and this motor instance's spread (assumed)."""

    magnet_flux: float = dataclasses.field(default=1.2e-3, metadata=spec(
        'V s', gt=0.0, le=1.0, source='fitted to Persson Fig. 5.5', doc='lambda_m'))
    saturation_flux: float = dataclasses.field(default=8e-3, metadata=spec(
        'V s', gt=0.0, le=1.0, source='fitted to Persson Fig. 5.4', doc='lambda_s'))
    remanence: float = dataclasses.field(default=0.45e-3, metadata=spec(
        'V s', ge=0.0, le=1.0, source='fitted to Fig. 5.5 (asymmetric range)',
        doc='lambda_r, left by the last pulse (its sign)'))
    spread: float = dataclasses.field(default=0.1, metadata=spec(
        '', ge=0.0, le=1.0, doc='1 sigma of lambda_m per electrical period and phase'))
    angle_spread: float = dataclasses.field(default=5.5, metadata=spec(
        'deg el', ge=0.0, le=90.0, doc='1 sigma of the bias angle per period and phase'))
    noise_std: float = dataclasses.field(default=0.01, metadata=spec(
        'A', ge=0.0, le=10.0, doc='noise of one peak reading'))
    saturation_current: float = dataclasses.field(default=9.5, metadata=spec(
        'A', gt=0.0, le=1e3, doc='ADC range: a larger reading is saturated'))
    spread_seed: int = dataclasses.field(default=11, metadata=spec(
        '', ge=0, le=2 ** 63 - 1, doc='the manufactured motor: its per-period spread'))

    def __post_init__(self) -> None:
        check_fields(self)


class PulseFrontEnd:
    """
    Peak currents of voltage pulses on one motor instance (``measure``); it remembers the
    sign of the last pulse per phase (the remanence the reset pulse sets).
    """

    def __init__(self, cfg: PulsePhysicsConfig, motor, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.R, self.L_0, self.pole_pairs = motor.R, motor.L, motor.pole_pairs
        spread = np.random.default_rng([cfg.spread_seed, 5])
        n = motor.pole_pairs
        self.gain = 1.0 + cfg.spread * spread.standard_normal((n, 2))
        self.shift = np.radians(cfg.angle_spread) * spread.standard_normal((n, 2))
        self.rng = rng
        self.last_sign = {'a': 0, 'b': 0}

    def bias(self, theta_m: float, phase: str) -> float:
        """The magnets' flux in the phase's teeth (V s) at rotor angle theta_m (rad)."""
        j = 0 if phase == 'a' else 1
        k = int(math.floor(theta_m * self.pole_pairs / (2 * math.pi))) % self.pole_pairs
        th = self.pole_pairs * theta_m + self.shift[k, j]
        m = self.cfg.magnet_flux * self.gain[k, j]
        return m * (math.cos(th) if phase == 'a' else math.sin(th))

    def peak(self, bias: float, u: float, duration: float) -> float:
        """Peak current (A) of a +u pulse from zero current with flux bias ``bias`` (RK4)."""
        ls, L_0, R = self.cfg.saturation_flux, self.L_0, self.R
        c0 = math.cosh(bias / ls) ** 2

        def di(i):
            return (u - R * i) * math.cosh((L_0 * i + bias) / ls) ** 2 / (L_0 * c0)
        n = 40
        h = duration / n
        i = 0.0
        for _ in range(n):
            k1 = di(i)
            k2 = di(i + 0.5 * h * k1)
            k3 = di(i + 0.5 * h * k2)
            k4 = di(i + h * k3)
            i += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return i

    def measure(self, theta_m: float, phase: str, sign: int, u: float,
                duration: float) -> float:
        """The signed peak current of one pulse of sign ``sign`` on ``phase`` (A)."""
        # mirror symmetry: a negative pulse on bias m is a positive one on -m
        b = self.bias(theta_m, phase) + self.cfg.remanence * self.last_sign[phase]
        self.last_sign[phase] = sign
        i = sign * self.peak(sign * b, u, duration)
        i += self.cfg.noise_std * float(self.rng.standard_normal())
        return max(-self.cfg.saturation_current, min(self.cfg.saturation_current, i))
