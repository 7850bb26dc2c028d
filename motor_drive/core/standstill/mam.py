"""
Magnetic Anisotropy Method detector, Persson §5.4.3: differential measurements (5.12),
Clarke transform (3.4), reference-table estimate (5.10), 360/180 deg el unwrapping.

The reference table comes from a calibration stroke (``calibrate``), never from the signal
model. Beyond the thesis, the polarity features (sums of the +/- measurements, see
mam_physics) choose between the two 180 deg el candidates.
"""

import dataclasses
import math
import pathlib

import numpy as np

from motor_drive.core.errors import ConfigError
from motor_drive.core.transforms import clarke

__all__ = ['SEQUENCE', 'MamFeatures', 'features', 'ReferenceTable', 'calibrate',
           'MamEstimate', 'estimate']

# Six measurements: each phase with the source straight and inverted (Persson §5.4.3)
SEQUENCE = tuple((phase, sign) for phase in 'abc' for sign in (1, -1))


@dataclasses.dataclass(frozen=True)
class MamFeatures:
    """The two Clarke components of the differences (5.12) and of the polarity sums."""

    alpha: float
    beta: float
    p_alpha: float
    p_beta: float


def _clarke_zero_free(a: float, b: float, c: float) -> tuple:
    m = (a + b + c) / 3.0        # the neutral-point offset is common to the three phases
    return clarke(a - m, b - m, c - m)


def features(u: dict) -> MamFeatures:
    """Return the features of the six amplitudes ``u[(phase, sign)]`` (V)."""
    for key in SEQUENCE:
        if key not in u or not math.isfinite(u[key]):
            raise ConfigError(f'MAM measurement {key} is missing or not finite: {u.get(key)}')
    d = [u[(p, 1)] - u[(p, -1)] for p in 'abc']            # Persson (5.12)
    s = [u[(p, 1)] + u[(p, -1)] for p in 'abc']            # polarity information [I]
    alpha, beta = _clarke_zero_free(*d)
    p_alpha, p_beta = _clarke_zero_free(*s)
    return MamFeatures(alpha, beta, p_alpha, p_beta)


@dataclasses.dataclass(frozen=True)
class ReferenceTable:
    """Features recorded at equidistant positions of a calibration stroke."""

    motor: str
    pole_period: float
    frequency: float
    i_hat: float
    positions: np.ndarray     # (N,) m
    values: np.ndarray        # (N, 4): alpha, beta, p_alpha, p_beta

    def save(self, path) -> None:
        """Write a CSV file with a commented header naming motor and excitation."""
        header = (f'motor: {self.motor}\npole_period_m: {self.pole_period}\n'
                  f'frequency_hz: {self.frequency}\ni_hat_a: {self.i_hat}\n'
                  'position_m,alpha_v,beta_v,p_alpha_v,p_beta_v')
        np.savetxt(path, np.column_stack([self.positions, self.values]), delimiter=',',
                   header=header, fmt='%.9g')

    @classmethod
    def load(cls, path, motor: str = None) -> 'ReferenceTable':
        """Read a table; a missing file or one for another motor raises ConfigError."""
        path = pathlib.Path(path)
        if not path.is_file():
            raise ConfigError(f'{path}: MAM reference table not found (run the calibration)')
        meta = {}
        for line in path.read_text().splitlines():
            if line.startswith('# ') and ': ' in line:
                k, v = line[2:].split(': ', 1)
                meta[k] = v
        if motor is not None and meta.get('motor') != motor:
            raise ConfigError(f'{path}: reference table is for motor {meta.get("motor")!r}, '
                              f'not {motor!r}')
        data = np.loadtxt(path, delimiter=',', ndmin=2)
        return cls(meta.get('motor', ''), float(meta['pole_period_m']),
                   float(meta['frequency_hz']), float(meta['i_hat_a']), data[:, 0], data[:, 1:])


def calibrate(measure, positions, motor: str, pole_period: float, frequency: float,
              i_hat: float, repeats: int = 4) -> ReferenceTable:
    """
    Record a reference table over ``positions`` (m), as the thesis's slow stroke does.

    ``measure(x_p, phase, sign)`` returns one amplitude at position x_p (known from the
    calibration encoder); each position averages ``repeats`` sets of six measurements.
    """
    rows = []
    for x in positions:
        sets = [features({k: measure(x, *k) for k in SEQUENCE}) for _ in range(repeats)]
        rows.append(np.mean([dataclasses.astuple(f) for f in sets], axis=0))
    return ReferenceTable(motor, pole_period, frequency, i_hat, np.asarray(positions, float),
                          np.array(rows))


@dataclasses.dataclass(frozen=True)
class MamEstimate:
    """Result of one detection."""

    position_table: float       # Persson (5.10): best table position (m), absolute guess
    position: float             # after the polarity choice (m), absolute guess
    theta_e: float              # electrical angle of ``position`` in [0, 2 pi) (rad)
    polarity_resolved: bool     # the 180 deg el choice is clear
    polarity_margin: float      # distance ratio of the rejected to the chosen candidate
    residual: float             # L1 distance of the best match (V)
    spread: float               # 1-sigma angle uncertainty estimate (rad)


def estimate(table: ReferenceTable, f: MamFeatures, polarity_weight: float = 1.0,
             margin_min: float = 1.5) -> MamEstimate:
    """
    Estimate the position from features with the table, Persson (5.10), then polarity.

    The (5.10) minimum over |alpha - alpha_k| + |beta - beta_k| gives a position whose
    electrical angle is sure modulo 180 deg el. Among the table positions half a period
    apart (the 2 theta signal repeats there), the polarity features choose.
    """
    v = table.values
    d = np.abs(v[:, 0] - f.alpha) + np.abs(v[:, 1] - f.beta)
    k = int(np.argmin(d))
    x_k = float(table.positions[k])
    half = 0.5 * table.pole_period
    pol = np.abs(v[:, 2] - f.p_alpha) + np.abs(v[:, 3] - f.p_beta)
    total = d + polarity_weight * pol
    # candidates: the best match near every x_k + n * half inside the table
    cands = []
    for n in range(-len(table.positions), len(table.positions)):
        x = x_k + n * half
        if table.positions[0] - 1e-9 <= x <= table.positions[-1] + 1e-9:
            j = int(np.argmin(np.abs(table.positions - x)))
            lo, hi = max(j - 2, 0), min(j + 3, len(total))
            jj = lo + int(np.argmin(total[lo:hi]))
            cands.append((float(total[jj]), n % 2, jj))
    cands.sort()
    best = cands[0]
    other = next((c for c in cands if c[1] != best[1]), None)
    margin = other[0] / max(best[0], 1e-15) if other else float('inf')
    x_best = float(table.positions[best[2]])
    slope = np.median(np.hypot(np.diff(v[:, 0]), np.diff(v[:, 1])) /
                      np.diff(table.positions)) / (2 * math.pi / table.pole_period)
    spread = float(d[k] / max(slope, 1e-15))
    theta = (2 * math.pi * x_best / table.pole_period) % (2 * math.pi)
    return MamEstimate(position_table=x_k, position=x_best, theta_e=theta,
                       polarity_resolved=margin >= margin_min, polarity_margin=margin,
                       residual=float(d[k]), spread=spread)
