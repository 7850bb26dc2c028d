"""
Simulated high-frequency front end of the Magnetic Anisotropy Method, Persson §5.4.

The signal model is Persson (5.13)-(5.18). Two phases are excited with î sin(w t) and the
unexcited phase is read against the (artificial) neutral. Its amplitude is

    u = (î w / 2) |H(f)| (dL + sqrt3 L_e cos(2 theta_e + phase) + irregular terms)

(5.18), with the printed "3 L_e" read as sqrt3 L_e (erratum, digest §10 item 7). dL is the
winding imbalance L_aa - L_bb of the excited pair. w |H(f)| is modelled as w_0 g(f), a
band-pass (resonance near 350 kHz, nothing below 20 kHz: the shape of Fig. 5.13); the
thesis attributes the shape to w, resonance and instrument bandwidth. The irregular terms
model the curves "non-symmetrical and irregular" of Fig. 5.15: each magnet of the magnetic
way has its own anisotropy amplitude, plus a one-period harmonic.

Polarity [I, not in the thesis]: the source carries a DC offset (0-12 V sinusoid, §5.4.3).
Here the DC bias field changes the magnet's incremental permeability in proportion to the
bias and to cos(theta_e + phase). Inverting the source terminals flips both the AC response
and the bias, so that term cancels in the difference u+ - u- of (5.12) and remains in the
sum u+ + u-. The detector uses the sum to resolve the 180 deg el ambiguity.
"""

import dataclasses
import math

import numpy as np

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['MamPhysicsConfig', 'MamFrontEnd', 'frequency_response', 'MEASURED_PHASE_SHIFT']

# The unexcited phase and its electrical position: excite B-C read A, C-A read B, A-B read C.
MEASURED_PHASE_SHIFT = {'a': 0.0, 'b': -2.0 * math.pi / 3.0, 'c': 2.0 * math.pi / 3.0}


@dataclasses.dataclass(frozen=True)
class MamPhysicsConfig:
    """Magnetic anisotropy signal of one motor, Persson (5.18); values per motor in YAML."""

    L_e: float = dataclasses.field(default=2.0e-6, metadata=spec(
        'H', gt=0.0, le=1e-2, doc='anisotropy inductance amplitude, Persson (5.14)'))
    imbalance: tuple[float, ...] = dataclasses.field(default=(1.2e-6, -0.8e-6, 0.5e-6),
                                                     metadata=spec('H', ge=-1e-2, le=1e-2,
                                                                   length=3))
    irregularity: float = dataclasses.field(default=0.15, metadata=spec(
        '', ge=0.0, le=1.0, doc='relative spread of the anisotropy from magnet to magnet'))
    first_harmonic: float = dataclasses.field(default=0.08, metadata=spec(
        '', ge=0.0, le=1.0, doc='one-period term relative to L_e (non-symmetric curves)'))
    polarity: float = dataclasses.field(default=0.25, metadata=spec(
        '', ge=0.0, le=10.0, doc='DC-bias polarity term relative to L_e [I]'))
    offset: float = dataclasses.field(default=0.02, metadata=spec(
        'V', ge=-10.0, le=10.0, doc='amplifier offset of the neutral-point measurement'))
    noise_std: float = dataclasses.field(default=2e-4, metadata=spec(
        'V', ge=0.0, le=1.0, doc='measurement noise, 1 sigma'))
    f_resonance: float = dataclasses.field(default=350e3, metadata=spec(
        'Hz', gt=0.0, le=1e8, source='Persson Fig. 5.13'))
    damping: float = dataclasses.field(default=0.35, metadata=spec('', gt=0.0, le=10.0))
    f_highpass: float = dataclasses.field(default=40e3, metadata=spec(
        'Hz', gt=0.0, le=1e8, doc='4th-order corner; Persson Fig. 5.13: nothing below 20 kHz'))
    magnet_seed: int = dataclasses.field(default=7, metadata=spec('', ge=0, le=2 ** 31))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.f_highpass >= self.f_resonance:
            raise ConfigError(f'f_highpass = {self.f_highpass} Hz must be below '
                              f'f_resonance = {self.f_resonance} Hz')


def frequency_response(f, cfg: MamPhysicsConfig):
    """
    Return g(f) = w |H(f)| / w_0: the chain's response including the w of (5.18).

    A 2nd-order band-pass at f_resonance times a 4th-order high-pass, about 1 at the peak:
    the shape of Persson Fig. 5.13 (peak near 350 kHz, ~0 below 20 kHz).
    """
    f = np.asarray(f, dtype=float)
    r = f / cfg.f_resonance
    z = cfg.damping
    bandpass = 2 * z * r / np.sqrt((1 - r ** 2) ** 2 + (2 * z * r) ** 2)
    h = (f / cfg.f_highpass) ** 4
    return bandpass * h / (1 + h)


class MamFrontEnd:
    """The simulated measurement: one amplitude per (measured phase, source polarity)."""

    def __init__(self, cfg: MamPhysicsConfig, pole_period: float, rng: np.random.Generator):
        self.cfg = cfg
        self.pole_period = pole_period
        self.rng = rng
        magnets = np.random.default_rng(cfg.magnet_seed)
        # one factor and one phase error per magnet (pole pitch = half a period), 64 magnets
        self._amp = 1.0 + cfg.irregularity * magnets.standard_normal(64)
        self._phase = 0.5 * cfg.irregularity * magnets.standard_normal(64)

    def _magnet(self, x_p: float) -> tuple:
        """Return anisotropy factor and phase at x_p, blended between neighbouring magnets."""
        s = x_p / (0.5 * self.pole_period)
        i = math.floor(s)
        w = s - i
        blend = 0.5 - 0.5 * math.cos(math.pi * w)
        n = len(self._amp)
        a = (1 - blend) * self._amp[i % n] + blend * self._amp[(i + 1) % n]
        p = (1 - blend) * self._phase[i % n] + blend * self._phase[(i + 1) % n]
        return a, p

    def measure(self, x_p: float, phase: str, f: float, i_hat: float, sign: int) -> float:
        """
        Return the amplitude (V) on the unexcited ``phase`` with the glider at x_p (m).

        ``sign`` is +1 or -1: the source terminals straight or inverted (Persson (5.12)).
        """
        cfg = self.cfg
        theta = 2.0 * math.pi * x_p / self.pole_period + MEASURED_PHASE_SHIFT[phase]
        amp, dphi = self._magnet(x_p)
        k = 'abc'.index(phase)
        # Persson (5.18): (î w / 2)(L_aa - L_bb + sqrt3 L_e cos(2 theta + pi/6)) [erratum sqrt3]
        anis = cfg.imbalance[k] + math.sqrt(3.0) * cfg.L_e * amp * (
            math.cos(2.0 * theta + math.pi / 6 + dphi)
            + cfg.first_harmonic * math.cos(theta + 0.7))
        bias = cfg.polarity * cfg.L_e * math.cos(theta + math.pi / 6 + dphi)
        gain = 0.5 * i_hat * 2.0 * math.pi * cfg.f_resonance * float(frequency_response(f, cfg))
        noise = cfg.noise_std * float(self.rng.standard_normal())
        # inverted terminals flip the AC response; the bias term flips twice and stays
        return sign * gain * anis + gain * bias + cfg.offset + noise
