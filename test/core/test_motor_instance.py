"""The plant as a motor instance (issue 8): heating, inverter errors, sensor errors, ripple.

References are closed forms of each effect, not the plant's code: the first-order thermal
ODE solved exactly, the classic 4/3 dead-time voltage of a phase-aligned current, Ohm's law.
"""

import math

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.inverter import InverterConfig
from motor_drive.core.motors.linear_pmsm import LinearPmsm
from motor_drive.core.loads import LoadConfig
from motor_drive.core.motor_instance import PlantConfig, ThermalConfig, WindingThermal
from motor_drive.core.plant import SimulatedPlant
from motor_drive.core.scenario import load_scenario
from motor_drive.tools.scenarios import resolve_scenario

from conftest import EXACT


def _plant(mp, instance, x0=0.0):
    return SimulatedPlant(LinearPmsm(mp), InverterConfig(), EXACT, LoadConfig(), x0,
                          np.random.default_rng(0), instance)


def _hold(plant, u_ab, seconds):
    for _ in range(int(round(seconds / plant.inverter.T_s))):
        plant.apply(u_ab, True)
        plant.advance()


def test_winding_temperature_follows_the_first_order_closed_form():
    """C dT/dt = 3/2 R0 (1 + a dT) I^2 - dT / R_th, linear in dT: solved exactly."""
    cfg = ThermalConfig(enabled=True, heat_capacity=5.0, thermal_resistance=4.0)
    R0, current, dt, t_end = 4.43, (3.0, 0.0), 1e-3, 20.0
    th = WindingThermal(cfg, R0)
    for _ in range(int(t_end / dt)):
        th.advance(current, dt)
    a = 1.5 * R0 * current[0] ** 2 / cfg.heat_capacity
    b = (1.5 * R0 * cfg.alpha * current[0] ** 2 - 1.0 / cfg.thermal_resistance) / cfg.heat_capacity
    expected = a / b * (math.exp(b * t_end) - 1.0)
    assert th.T - cfg.T_initial == pytest.approx(expected, rel=2e-3)
    assert th.R == pytest.approx(R0 * (1.0 + cfg.alpha * expected), rel=2e-3)


def test_a_heated_winding_draws_less_current_at_the_same_voltage(etel):
    """Locked at theta_e = 0 (d axis: no force), I = U / R(T), with R(T) of copper."""
    inst = PlantConfig(thermal=ThermalConfig(enabled=True, heat_capacity=0.2,
                                             thermal_resistance=5.0))
    plant = _plant(etel, inst)
    _hold(plant, (10.0, 0.0), 0.5)
    T = plant.truth().winding_temperature
    assert T > 60.0                     # it heated: 34 W into 0.2 J/K
    R_T = etel.R * (1.0 + inst.thermal.alpha * (T - inst.thermal.T_ref))
    assert plant.x[0] == pytest.approx(10.0 / R_T, rel=1e-3)
    assert plant.x[0] < 0.85 * 10.0 / etel.R


def test_dead_time_costs_four_thirds_of_the_leg_drop_on_a_phase_aligned_current(etel):
    """i = (I, -I/2, -I/2): leg errors (-e, +e, +e) give u_alpha - 4/3 e, so I = (U - 4e/3)/R."""
    inst = PlantConfig(dead_time=1e-6, device_drop=0.8)
    plant = _plant(etel, inst)
    u = 10.0
    _hold(plant, (u, 0.0), 0.02)          # 90 L/R: steady state
    e = 80.0 * 1e-6 / 80e-6 + 0.8          # u_dc t_d / T_s + V_drop = 1.8 V
    assert plant.x[0] == pytest.approx((u - 4.0 / 3.0 * e) / etel.R, rel=1e-4)
    assert abs(plant.x[1]) < 1e-9
    # the drive is told the commanded voltage, as a DSP is
    assert plant.measure().u_ab == (u, 0.0)


def test_current_sensor_offset_and_gain_are_per_phase(etel):
    inst = PlantConfig(current_offset=(0.02, -0.015, 0.01), current_gain=(1.01, 0.99, 1.0))
    plant = _plant(etel, inst)
    assert plant.measure().i_abc == pytest.approx((0.02, -0.015, 0.01))
    _hold(plant, (10.0, 0.0), 0.02)
    i = 10.0 / etel.R
    assert plant.measure().i_abc == pytest.approx((1.01 * i + 0.02, -0.99 * i / 2 - 0.015,
                                                   -i / 2 + 0.01), rel=1e-6)


def test_force_ripple_accelerates_a_glider_at_rest(etel):
    """No current: m dv/dt = -F_ripple(x) at the start, with a sixth of the pole period."""
    inst = PlantConfig(ripple_amplitude=2.0)
    x0 = etel.pole_period / 6.0 / 4.0       # a quarter ripple period: sin = 1
    plant = _plant(etel, inst, x0)
    _hold(plant, (0.0, 0.0), 80e-6)
    assert plant.truth().load_force == pytest.approx(2.0, rel=1e-3)
    assert plant.x[2] == pytest.approx(-2.0 / etel.m * 80e-6, rel=1e-2)


def test_the_real_motor_profile_differs_and_the_exact_one_does_not():
    path = resolve_scenario('l_e2')
    assert load_scenario(path).plant.exact
    real = load_scenario(path, profile='real_motor')
    assert not real.plant.exact and real.plant.thermal.enabled
    assert real.true_motor.R != real.drive_model.R
    # the scenario file and --set win over the profile
    assert load_scenario(path, {'plant': {'thermal.T_initial': 80.0}},
                         'real_motor').plant.thermal.T_initial == 80.0
    with pytest.raises(ConfigError, match='profile'):
        load_scenario(path, profile='warm')
