"""
Amplitude-invariant Clarke and Park transforms, Persson (3.4)/(3.5) and (3.7)/(3.8).

The alpha axis is on phase A; the d axis is on the magnet North pole, so theta_e = 0 when
N is aligned with phase A (Persson §2.3). Scalar float versions: they sit in the per-sample
loop, where numpy's per-call overhead would dominate.
"""

import math

__all__ = ['clarke', 'inverse_clarke', 'park', 'inverse_park', 'wrap_angle']

_SQRT3 = math.sqrt(3.0)


def clarke(i_a: float, i_b: float, i_c: float) -> tuple:
    """Return (alpha, beta) of a phase set, Persson (3.4): alpha = a, beta = (b - c)/sqrt 3."""
    return i_a, (i_b - i_c) / _SQRT3


def inverse_clarke(alpha: float, beta: float) -> tuple:
    """Return (a, b, c) of an alpha/beta pair with a + b + c = 0, Persson (3.5)."""
    return (alpha,
            -0.5 * alpha + 0.5 * _SQRT3 * beta,
            -0.5 * alpha - 0.5 * _SQRT3 * beta)


def park(alpha: float, beta: float, theta_e: float) -> tuple:
    """Return (d, q) of a stator-frame pair, Persson (3.7)."""
    c = math.cos(theta_e)
    s = math.sin(theta_e)
    return alpha * c + beta * s, -alpha * s + beta * c


def inverse_park(d: float, q: float, theta_e: float) -> tuple:
    """Return (alpha, beta) of a rotor-frame pair, Persson (3.8)."""
    c = math.cos(theta_e)
    s = math.sin(theta_e)
    return d * c - q * s, d * s + q * c


def wrap_angle(angle):
    """Wrap an angle (rad, float or numpy array) to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
