"""Plant physics, Persson (6.9): closed forms and an independent integrator."""

import math

import numpy as np
from scipy.integrate import solve_ivp

from motor_drive.core.inverter import CurrentSensorConfig, InverterConfig
from motor_drive.core.motors.linear_pmsm import LinearPmsm
from motor_drive.core.motors.stator_frame import derivatives
from motor_drive.core.loads import LoadConfig
from motor_drive.core.plant import SimulatedPlant

EXACT = CurrentSensorConfig(noise_std=0.0, adc_bits=0, encoder_resolution=0.0)


def _plant(mp, x0=0.05, load=LoadConfig(), rng=None):
    return SimulatedPlant(LinearPmsm(mp), InverterConfig(), EXACT, load, x0,
                          rng or np.random.default_rng(0))


def _run(plant, u_ab, n):
    plant.apply(u_ab, True)
    plant.advance()            # the first command applies one sample later (DSP delay)
    for _ in range(n):
        plant.apply(u_ab, True)
        plant.advance()


def test_locked_rotor_current_rises_with_L_over_R(etel):
    """At theta_e = 0 a d-axis voltage makes no force: i = u/R (1 - exp(-t R/L))."""
    plant = _plant(etel, x0=0.0)
    u = 4.0
    n = 5
    _run(plant, (u, 0.0), n - 1)
    t = n * InverterConfig().T_s - InverterConfig().T_s
    expected = u / etel.R * (1 - math.exp(-t * etel.R / etel.L))
    np.testing.assert_allclose(plant.x[0], expected, rtol=1e-6)
    assert abs(plant.x[2]) < 1e-12           # no force: d axis on the magnet (Persson §2.3)


def test_coast_down_is_exponential(etel):
    """With no current, m dv/dt = -K_f v: v = v0 exp(-K_f t / m)."""
    plant = _plant(etel)
    plant.x = [0.0, 0.0, 0.5, 0.05]
    # the EMF drives current into the short-circuited windings; open them: disabled = 0 V,
    # so compare against solve_ivp of the full model instead of the closed form
    n = 250
    for _ in range(n):
        plant.apply((0.0, 0.0), True)
        plant.advance()
    t_end = n * InverterConfig().T_s

    def f(_t, y):
        return derivatives(y, (0.0, 0.0), 0.0, etel)
    ref = solve_ivp(f, (0, t_end), [0.0, 0.0, 0.5, 0.05], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(plant.x, ref.y[:, -1], atol=1e-7)


def test_pure_viscous_coast_down(etel):
    """Zero EMF constant (no coupling): the speed decays exactly as exp(-K_f t/m)."""
    mp = etel.scaled(K_m=1e-9)
    plant = _plant(mp)
    plant.x = [0.0, 0.0, 0.5, 0.05]
    for _ in range(1000):
        plant.apply((0.0, 0.0), True)
        plant.advance()
    t = 1000 * InverterConfig().T_s
    np.testing.assert_allclose(plant.x[2], 0.5 * math.exp(-mp.K_f * t / mp.m), rtol=1e-7)


def test_rk4_matches_solve_ivp_under_voltage_and_load(etel):
    """RK4 at T_s/4 against scipy's adaptive solver: the same state within 1e-6."""
    load = LoadConfig(spring_F0=7.0, spring_k=200.0, spring_x0=0.03)
    plant = _plant(etel, x0=0.05, load=load)
    u = (10.0, -6.0)
    plant.apply(u, True)
    plant.advance()
    x_start = list(plant.x)
    n = 400
    for _ in range(n):
        plant.apply(u, True)
        plant.advance()

    def f(_t, y):
        return derivatives(y, u, load.force(y[3], y[2]), etel)
    ref = solve_ivp(f, (0, n * InverterConfig().T_s), x_start, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(plant.x, ref.y[:, -1], atol=1e-6)


def test_force_is_three_halves_K_m_i_q(etel):
    """Persson (6.9)/(6.10): dv/dt = (3/2 K_m i_q - K_f v)/m for any rotor angle."""
    for x_p in (0.0, 0.007, 0.019):
        theta = etel.p * x_p
        i_q = 2.0
        i_a, i_b = -i_q * math.sin(theta), i_q * math.cos(theta)
        dv = derivatives((i_a, i_b, 0.0, x_p), (0.0, 0.0), 0.0, etel)[2]
        np.testing.assert_allclose(dv, 1.5 * etel.K_m * i_q / etel.m, rtol=1e-12)


def test_end_stop_holds_the_glider(etel):
    """Pushing against x_min leaves the glider at the stop with no negative speed."""
    plant = _plant(etel, x0=0.001)
    theta = 0.0
    for _ in range(2000):
        theta = etel.p * plant.x[3]
        u_q = -20.0
        plant.apply((-u_q * math.sin(theta), u_q * math.cos(theta)), True)
        plant.advance()
    assert plant.x[3] == etel.x_min
    assert plant.x[2] >= 0.0


def test_disabled_command_cuts_the_voltage_at_once(etel):
    """A disabled or NaN command turns the gates off at once, not one sample later."""
    plant = _plant(etel)
    plant.apply((10.0, 0.0), True)
    plant.advance()
    assert plant.measure().u_ab == (10.0, 0.0)
    plant.apply((float('nan'), 0.0), True)
    assert plant.measure().u_ab == (0.0, 0.0)
    plant.advance()
    assert plant.measure().u_ab == (0.0, 0.0)
    assert not plant.measure().output_enabled


def test_voltage_is_limited_by_the_bus(etel):
    """|u_alpha_beta| <= 0.95 u_dc / sqrt 3 (Persson §6.2.3)."""
    plant = _plant(etel)
    plant.apply((500.0, 500.0), True)
    plant.advance()
    np.testing.assert_allclose(math.hypot(*plant.measure().u_ab), 0.95 * 80 / math.sqrt(3))


def test_measurement_noise_and_quantisation(etel, rng):
    """Current noise has the configured sigma; readings sit on the ADC grid."""
    sensor = CurrentSensorConfig(noise_std=0.05, adc_bits=12, adc_full_scale=10.0)
    plant = SimulatedPlant(LinearPmsm(etel), InverterConfig(), sensor, LoadConfig(), 0.05, rng)
    samples = np.array([plant.measure().i_abc for _ in range(4000)])
    np.testing.assert_allclose(samples.std(axis=0), 0.05, rtol=0.06)   # 5 sigma, N=4000
    lsb = sensor.lsb
    np.testing.assert_allclose(samples / lsb, np.round(samples / lsb), atol=1e-9)
