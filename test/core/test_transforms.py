"""Clarke/Park, Persson (3.4)/(3.5), (3.7)/(3.8): round trips and the 3/2 power factor."""

import math

import numpy as np

from motor_drive.core.transforms import clarke, inverse_clarke, inverse_park, park, wrap_angle


def test_clarke_round_trip_and_balanced_magnitude(rng):
    """A balanced set of amplitude I has |i_alpha_beta| = I (amplitude-invariant)."""
    for theta in rng.uniform(-10, 10, 50):
        I = 2.5
        abc = [I * math.cos(theta - k * 2 * math.pi / 3) for k in range(3)]
        a, b = clarke(*abc)
        np.testing.assert_allclose(math.hypot(a, b), I, rtol=1e-12)
        np.testing.assert_allclose(inverse_clarke(a, b), abc, atol=1e-12)


def test_power_is_three_halves_of_alpha_beta_power(rng):
    """Sum u_x i_x = 3/2 (u_alpha i_alpha + u_beta i_beta), the factor of Persson (3.21)."""
    for _ in range(50):
        ua, ub, ia, ib = rng.normal(size=4)
        u = inverse_clarke(ua, ub)
        i = inverse_clarke(ia, ib)
        np.testing.assert_allclose(sum(x * y for x, y in zip(u, i)), 1.5 * (ua * ia + ub * ib),
                                   rtol=1e-12)


def test_park_puts_d_on_the_rotor_angle():
    """A vector along theta_e has only a d component; inverse Park undoes Park."""
    for theta in np.linspace(-7, 7, 29):
        d, q = park(math.cos(theta), math.sin(theta), theta)
        np.testing.assert_allclose((d, q), (1.0, 0.0), atol=1e-12)
        np.testing.assert_allclose(inverse_park(*park(0.3, -1.2, theta), theta), (0.3, -1.2),
                                   atol=1e-12)


def test_wrap_angle_range():
    for a in np.linspace(-20, 20, 101):
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi
        np.testing.assert_allclose(math.cos(w), math.cos(a), atol=1e-12)
