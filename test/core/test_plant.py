"""Plant physics, Persson (6.9), (7.1)-(7.5): closed forms and energy balances."""

import dataclasses
import math

import numpy as np

from motor_drive.core.inverter import CurrentSensorConfig, InverterConfig, phase_currents
from motor_drive.core.motors.linear_pmsm import LinearPmsm
from motor_drive.core.motors.hybrid_stepper import HybridStepper
from motor_drive.core.loads import LoadConfig
from motor_drive.core.motor_instance import PlantConfig
from motor_drive.core.plant import SimulatedPlant

from conftest import EXACT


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


def _energy_balance(mp, model, load, x0, u_q, potential=lambda x_p: 0.0, v0=0.0, R_c=0.0):
    """
    Run 50 ms at T_s = 5 us with u_q commutated on the true angle (sign flipped every 5 ms)
    and return (residual, converted): the electrical energy in, minus copper, iron and
    friction losses and the rise of stored energy (magnetic, kinetic, and the ``potential``
    of the conservative load and detent), summed over the windings themselves; and the
    mechanical energy moved (both ways, plus friction). With iron losses R_c the iron takes
    (u - R i) . i_c: by Kirchhoff u - R i is d lambda/dt, and i_c = i - i_o is what the
    winding carries beyond the torque-making current (the state).
    """
    T_s = 5e-6
    plant = SimulatedPlant(model(mp), InverterConfig(T_s=T_s), EXACT, load, x0,
                           np.random.default_rng(0), PlantConfig(core_loss_resistance=R_c))
    plant.x[2] = v0
    ph = mp.phases

    def magnetic(x):
        return 0.5 * mp.L * sum(v * v for v in phase_currents(x[0], x[1], ph))

    def mechanical(x):
        return 0.5 * mp.inertia * x[2] ** 2 + potential(x[3])

    def rates(x, u):       # power in, copper + iron loss, friction loss
        i_ab = plant.model.terminal_currents(x)
        i = phase_currents(*i_ab, ph)
        iron = sum((a - mp.R * b) * (b - c) for a, b, c in
                   zip(u, i, phase_currents(x[0], x[1], ph)))
        return (sum(a * b for a, b in zip(u, i)), mp.R * sum(v * v for v in i) + iron,
                mp.K_f * x[2] ** 2)

    x_start = list(plant.x)
    total = np.zeros(3)
    throughput = 0.0       # the mechanical energy moved, both ways
    for k in range(10000):
        theta = mp.p * plant.x[3]
        sign = 1.0 if (k // 1000) % 2 == 0 else -1.0
        plant.apply((-sign * u_q * math.sin(theta), sign * u_q * math.cos(theta)), True)
        u = phase_currents(*plant.measure().u_ab, ph)     # held over [k, k+1]
        before = plant.x
        plant.advance()
        assert mp.x_min < plant.x[3] < mp.x_max        # an end stop would absorb energy
        total += 0.5 * T_s * (np.array(rates(before, u)) + np.array(rates(plant.x, u)))
        throughput += abs(mechanical(plant.x) - mechanical(before))
    e_in, e_cu, e_f = total
    d_mechanical = mechanical(plant.x) - mechanical(x_start)
    d_magnetic = magnetic(plant.x) - magnetic(x_start)
    return e_in - e_cu - e_f - d_magnetic - d_mechanical, e_f + throughput


def test_energy_balance_of_the_linear_motor_on_a_spring(etel):
    """
    Power in at the three phase terminals = copper loss + friction + d/dt of magnetic,
    kinetic and spring energy (Persson (6.9) with the amplitude-invariant Clarke:
    the force must be 3/2 K_m i_q for the books to balance). Independent of the plant's code:
    the sums are over phase quantities. The trapezoid rule at 5 us leaves ~(T_s R/L)^2/12 =
    4e-5 of the mechanical energy moved (the bound is 1e-3); a force K_m i_q (no 3/2) leaves
    9e-3 here and 0.35 in the coast-down below.
    """
    load = LoadConfig(spring_F0=7.0, spring_k=200.0, spring_x0=0.03)
    spring = lambda x: 7.0 * x + 100.0 * (x - 0.03) ** 2                    # noqa: E731
    residual, converted = _energy_balance(etel, LinearPmsm, load, 0.06, 20.0, spring)
    assert converted > 0.1                                                   # J: it moved
    assert abs(residual) < 1e-3 * converted


def test_energy_balance_of_the_stepper_with_cogging(hsm):
    """The HSM: two windings, torque K_m i_q (no 3/2), the cogging (7.3) a detent potential."""
    K_C, h, phi = hsm.detent
    potential = lambda th: 0.02 * th - K_C * math.cos(h * hsm.p * th + phi) / (h * hsm.p)  # noqa
    residual, converted = _energy_balance(hsm, HybridStepper, LoadConfig(constant=0.02), 0.0,
                                          6.0, potential)
    assert converted > 0.01
    assert abs(residual) < 1e-3 * converted


def test_energy_balance_of_the_stepper_with_iron_losses(hsm):
    """
    The same with a 10 ohm iron-loss resistance: what the terminals take in is copper + iron
    + friction + stored energy. The books close only if the winding's R carries the iron's
    current too and the torque-making current alone makes the torque and the stored flux.
    """
    K_C, h, phi = hsm.detent
    potential = lambda th: 0.02 * th - K_C * math.cos(h * hsm.p * th + phi) / (h * hsm.p)  # noqa
    residual, converted = _energy_balance(hsm, HybridStepper, LoadConfig(constant=0.02), 0.0,
                                          6.0, potential, R_c=10.0)
    assert converted > 0.01
    assert abs(residual) < 1e-3 * converted


def test_a_stepper_spun_into_shorted_windings_brakes_on_copper_and_iron(hsm):
    """
    The rotor held at 50 rad/s (a huge inertia), the windings shorted: in steady state the
    rotor-frame phasors solve 0 = R (i_o + i_c) + j w_e L i_o + j w_e lambda_m with
    i_c = j w_e (L i_o + lambda_m) / R_c (closed form); the winding current's amplitude is
    |i_o + i_c| and the drag power R |i|^2 + w_e^2 |lambda|^2 / R_c is what the rotor loses.
    """
    R_c, w0 = 10.0, 50.0
    mp = hsm.scaled(inertia=1.0 / hsm.J, K_f=0.0)      # J = 1 kg m^2
    mp = dataclasses.replace(mp, K_C=0.0)
    plant = SimulatedPlant(HybridStepper(mp), InverterConfig(), EXACT, LoadConfig(), 0.0,
                           np.random.default_rng(0), PlantConfig(core_loss_resistance=R_c))
    plant.x[2] = w0
    for _ in range(500):                     # 40 ms: 16 electrical time constants L / R
        plant.apply((0.0, 0.0), True)
        plant.advance()
    w_e, lam_m = mp.p * w0, mp.K_m / mp.p
    k = 1.0 + mp.R / R_c
    i_o = -1j * w_e * lam_m * k / (mp.R + 1j * w_e * mp.L * k)
    lam = mp.L * i_o + lam_m
    i = i_o + 1j * w_e * lam / R_c
    np.testing.assert_allclose(math.hypot(*plant.truth().i_ab), abs(i), rtol=1e-4)
    drag = mp.R * abs(i) ** 2 + w_e ** 2 * abs(lam) ** 2 / R_c
    torque = mp.K_m * abs(i_o) * math.cos(math.atan2(i_o.imag, i_o.real) - math.pi / 2)
    np.testing.assert_allclose(-torque * w0, drag, rtol=1e-9)     # the phasors' own books
    # the rotor's deceleration over 25 more samples is that drag
    w_before = plant.x[2]
    for _ in range(25):
        plant.apply((0.0, 0.0), True)
        plant.advance()
    dt = 25 * InverterConfig().T_s
    np.testing.assert_allclose((w_before - plant.x[2]) / dt * mp.J * w0, drag, rtol=1e-3)


def test_a_coasting_glider_brakes_into_its_shorted_windings(etel):
    """At 0 V the kinetic energy goes into copper (EMF-driven current) and friction."""
    residual, converted = _energy_balance(etel, LinearPmsm, LoadConfig(), 0.06, 0.0, v0=0.5)
    assert converted > 0.05
    assert abs(residual) < 1e-3 * converted


def test_the_encoder_speed_comes_from_its_counts(etel):
    """
    A viscous coast-down, v = v0 exp(-t/tau), x = x0 + v0 tau (1 - exp(-t/tau)): the encoder
    speed is the count difference over its window, (x(t) - x(t - W)) / W to within one
    10 um count per window, not the true speed; at rest it is exactly zero.
    """
    mp = etel.scaled(K_m=1e-9)
    sensor = CurrentSensorConfig(noise_std=0.0, adc_bits=0)       # the 10 um encoder
    plant = SimulatedPlant(LinearPmsm(mp), InverterConfig(), sensor, LoadConfig(), 0.05,
                           np.random.default_rng(0))
    assert plant.measure().encoder_velocity == 0.0
    plant.x = [0.0, 0.0, 0.5, 0.05]
    T_s, tau, W = InverterConfig().T_s, mp.m / mp.K_f, sensor.encoder_speed_window
    x = lambda t: 0.05 + 0.5 * tau * (1.0 - math.exp(-t / tau))            # noqa: E731
    count = sensor.encoder_resolution
    for k in range(1, 1001):
        plant.apply((0.0, 0.0), True)
        plant.advance()
        if k > W:
            t = k * T_s
            m = plant.measure()
            mean_speed = (x(t) - x(t - W * T_s)) / (W * T_s)
            assert abs(m.encoder_velocity - mean_speed) <= count / (W * T_s)
            assert abs(m.encoder_position - x(t)) <= count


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


def _coast(mp, load, v0, seconds):
    """A glider with no EMF coupling coasting from v0 under ``load``; x after each sample."""
    plant = _plant(mp, load=load)
    plant.x = [0.0, 0.0, v0, 0.05]
    xs = []
    for _ in range(round(seconds / InverterConfig().T_s)):
        plant.apply((0.0, 0.0), True)
        plant.advance()
        xs.append(plant.x[3])
    return np.array(xs)


def test_a_sticking_glider_stops_where_the_friction_work_says_and_stays(etel):
    """
    Karnopp's stick (load.stiction): pushed with 5 N against 10 N of dry friction, a glider
    launched at 0.2 m/s stops after m v0^2 / (2 (F_c - F)), the distance in which the net
    friction takes its kinetic energy, and stays; the tanh law alone creeps on under the push
    at the speed where its friction balances it (10 tanh(v / 1 mm/s) = 5 N: 0.55 mm/s).
    """
    mp = etel.scaled(K_m=1e-9, K_f=1e-9)
    v0, push, coulomb = 0.2, 5.0, 10.0
    stop = mp.m * v0 ** 2 / (2 * (coulomb - push))
    sticking = LoadConfig(constant=-push, coulomb=coulomb, stiction=True)
    x = _coast(mp, sticking, v0, 1.0) - 0.05
    assert abs(x[-1] - stop) < 1e-3 * stop
    assert x[round(0.1 / InverterConfig().T_s)] == x[-1]   # at rest from 0.1 s on, to the bit
    creeping = _coast(mp, dataclasses.replace(sticking, stiction=False), v0, 1.0) - 0.05
    creep = math.atanh(push / coulomb) * sticking.coulomb_v_eps           # m/s
    t_stop = mp.m * v0 / (coulomb - push)
    np.testing.assert_allclose(creeping[-1] - stop, creep * (1.0 - t_stop), rtol=0.05)


def test_a_glider_at_rest_breaks_away_only_above_the_static_friction(etel):
    """Static friction 12 N, sliding 10 N: a push of 11.9 N leaves it at rest, 12.1 N starts it."""
    mp = etel.scaled(K_m=1e-9)
    load = LoadConfig(coulomb=10.0, static=12.0, stiction=True)
    held = _coast(mp, dataclasses.replace(load, constant=-11.9), 0.0, 0.1)
    assert np.all(held == 0.05)
    moved = _coast(mp, dataclasses.replace(load, constant=-12.1), 0.0, 0.1)
    assert moved[-1] - moved[-2] > load.coulomb_v_eps * InverterConfig().T_s   # sliding on
