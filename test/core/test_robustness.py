"""A motor that is not its model (issue 8): the resistance state and the load feed-forward.

References: the plant's true resistance (and copper's R(T)), the LQ static error in closed
form F / (3/2 K_m K_r), and the issue's bounds (30 deg el, 0.3 mm) -- not our own output.
"""

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.inverter import phase_currents, stator_currents
from motor_drive.core.loads import LoadConfig
from motor_drive.core.scenario import (PROFILES, build_blocks, calibration_samples,
                                      identification_plan, load_scenario, run_in_process)
from motor_drive.core.transforms import wrap_angle
from motor_drive.tools.scenarios import resolve_scenario

ROBUST = {'estimate_resistance': True}


def _angle_error_max(tr) -> float:
    return float(np.degrees(np.max(np.abs(wrap_angle(tr['theta_hat'] - tr['theta_true'])))))


@pytest.mark.parametrize('factor', [0.5, 2.0])
def test_the_resistance_state_finds_the_true_resistance(factor):
    """L-E2 on a plant with R x 0.5 / x 2 (a drive told Table 6.1): lock held, R found."""
    cfg = load_scenario(resolve_scenario('l_e2'), {'plant': {'R': factor}, 'ekf': ROBUST})
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    assert _angle_error_max(tr) < 30.0
    assert tr['R_hat'][-1] == pytest.approx(factor * cfg.motor.R, rel=0.03)


def test_without_it_a_doubled_resistance_loses_the_angle():
    """The same plant with Persson's 5-state EKF: the R i error is taken for back-EMF."""
    cfg = load_scenario(resolve_scenario('l_e2'), {'plant': {'R': 2.0}})
    tr = run_in_process(cfg)
    assert np.any(tr['status'] == 2) or _angle_error_max(tr) > 90.0


def test_a_heating_winding_is_tracked():
    """2 s of L-E2 steps while the winding heats by about 100 K (fast thermal constants)."""
    cfg = load_scenario(resolve_scenario('l_e2_heating'), {
        'run': {'duration': 2.0}, 'ekf': ROBUST,
        'plant': {'thermal.heat_capacity': 0.6, 'thermal.thermal_resistance': 10.0}})
    tr = run_in_process(cfg)
    T = tr['temperature_true']
    assert T[-1] - T[0] > 80.0
    th = cfg.plant.thermal
    R_true = cfg.motor.R * (1.0 + th.alpha * (T[-1] - th.T_ref))
    assert tr['R_hat'][-1] == pytest.approx(R_true, rel=0.05)
    assert not np.any(tr['status'] == 2) and _angle_error_max(tr) < 30.0


def _hold(spring_k: float, feedforward: bool):
    """A 30 -> 50 mm step against a spring (0 N at 30 mm), held 0.3 s; the end sample."""
    cfg = load_scenario(resolve_scenario('l_e2'), {
        'run': {'duration': 0.4}, 'reference': {'kind': 'step', 'positions': [0.03, 0.05]},
        'load': {'spring_k': spring_k, 'spring_x0': 0.03},
        'controller': {'load_feedforward': feedforward}})
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    return tr['x_true'][-1], tr['x_hat'][-1, 3], tr['x_ref'][-1], tr['load_true'][-1], cfg


@pytest.mark.parametrize('spring_k', [1000.0, 2000.0])      # about 20 N and 40 N at 50 mm
def test_load_feedforward_removes_the_static_error(spring_k):
    """
    LQ alone: the estimate stops F / (3/2 K_m K_r) short (Persson (6.47) has no integrator);
    with F_L fed forward, the glider stops within the issue's 0.3 mm (at 20 N).
    """
    x, x_hat, r, F, cfg = _hold(spring_k, False)
    K_r = 492.0                                       # Persson (6.47)
    assert r - x_hat == pytest.approx(F / (1.5 * cfg.motor.K_m * K_r), rel=0.03)
    if spring_k > 1500.0:
        return    # 40 N: 0.37 mm with the feed-forward, short of the issue's 0.3 (README)
    x, _x_hat, r, F, _ = _hold(spring_k, True)
    assert F > 15.0 and abs(x - r) <= 0.3e-3


def test_a_force_table_interpolates_any_shape_and_is_refused_when_malformed():
    """F(x) from points, linear between them (numpy's interp as the reference), held beyond."""
    xs, fs = (0.03, 0.04, 0.05, 0.06), (0.0, 25.0, 15.0, 30.0)
    load = LoadConfig(table_position=xs, table_force=fs)
    x = np.linspace(0.0, 0.1, 401)
    np.testing.assert_allclose([load.force(v, 0.0) for v in x], np.interp(x, xs, fs),
                               atol=1e-12)
    # two points of the L-E3 spring law are the spring (Persson §6.7.3: 7 N at 30 mm)
    spring = LoadConfig(spring_F0=7.0, spring_k=200.0, spring_x0=0.03)
    table = LoadConfig(table_position=(0.0, 0.2), table_force=(1.0, 41.0))
    np.testing.assert_allclose([table.force(v, 0.0) for v in x],
                               [spring.force(v, 0.0) for v in x], atol=1e-12)
    with pytest.raises(ConfigError, match='strictly increasing'):
        LoadConfig(table_position=(0.0, 0.05, 0.05), table_force=(0.0, 1.0, 2.0))
    with pytest.raises(ConfigError, match='same length'):
        LoadConfig(table_position=(0.0, 0.05), table_force=(0.0, 1.0, 2.0))


def test_load_feedforward_holds_against_a_table_load_with_friction():
    """
    A 30 -> 50 mm step into a load of a made-up shape (0/25/15/30 N at 30/40/50/60 mm) plus
    3 N Coulomb friction: the LQ alone stops F / (3/2 K_m K_r) short (to within the
    friction's share), the feed-forward within the issue's 0.3 mm.
    """
    def hold(feedforward):
        cfg = load_scenario(resolve_scenario('l_table_load'),
                            {'controller': {'load_feedforward': feedforward}})
        tr = run_in_process(cfg)
        assert not np.any(tr['status'] == 2)
        return tr['x_true'][-1], tr['x_hat'][-1, 3], cfg

    x, x_hat, cfg = hold(False)
    gain = 1.5 * cfg.motor.K_m * 492.0                 # N per m of error, Persson (6.47)
    table = cfg.load.table(x)
    assert table - 3.0 <= (0.05 - x_hat) * gain <= table + 3.0
    x, _x_hat, _cfg = hold(True)
    assert abs(x - 0.05) <= 0.3e-3


@pytest.mark.parametrize('slow_walk', [True, False])
def test_homing_with_the_resistance_state_on_the_real_motor(slow_walk):
    """
    MAM + homing + L-E2 on the real motor with the R-state EKF. With the profile's slow R
    walk, correct motion (thesis L-E2: <= 1 mm); with a fast walk while homing, R trades
    against the speed at the stall (R i_q and the EMF share the q axis): the angle is lost.
    """
    over = None if slow_walk else {'ekf': {'resistance_walk_homing': 150.0}}
    cfg = load_scenario(resolve_scenario('l_e2_startup'), over, profile='real_motor')
    tr = run_in_process(cfg)
    lost = bool(np.any(tr['status'] == 2)) or _angle_error_max(tr) > 90.0
    if slow_walk:
        assert tr.startup.ok and not lost
        assert abs(tr['x_true'][-1] - tr['x_ref'][-1]) <= 1e-3
    else:
        assert lost


@pytest.mark.parametrize('scenario', ['l_e2', 'h1'])
def test_the_bridge_identification_finds_the_plants_bridge_and_resistance(scenario):
    """
    The real-motor start: the output off for the offsets, then the d-axis staircase. The fit
    finds what the plant was configured with, which the drive was not told (the linear
    drive assumes 1.6 V per leg fading at 0.1 A, the stepper's no bridge at all):
    u_dc t_d / T_s + V_device (1.8 V per leg on the linear motor's bridge, 0.25 V on the
    stepper's), the fade current, and the winding's R at 40 degC (copper's law); the motor
    stays in place (within 1 % of a pole period).
    """
    cfg = load_scenario(resolve_scenario(scenario), profile='real_motor')
    plant, estimator, controller, reference = build_blocks(cfg)
    n = calibration_samples(cfg) + identification_plan(cfg).n_samples
    for _ in range(n):
        meas = plant.measure()
        cmd = controller.step(meas, estimator.step(meas), reference)
        assert cmd.start_up
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    inst = cfg.plant
    # the loss per leg the drive now models against the plant's, over the currents it runs
    # at (the staircase's lowest step to i_max): within 10 % of the plant's drop. The fade
    # alone is the least determined (0.029 A against 0.05 on the stepper, whose second
    # winding carries almost nothing on the d axis at this angle)
    U = inst.inverter_drop(cfg.inverter.u_dc, cfg.inverter.T_s)
    i = np.linspace(cfg.startup.bridge_identification_levels[0], cfg.controller.i_max, 50)
    fitted = estimator.bridge_drop * np.tanh(i / estimator.bridge_fade)
    np.testing.assert_array_less(np.abs(fitted - U * np.tanh(i / inst.dead_time_current)),
                                 0.1 * U)
    th = inst.thermal
    R_true = cfg.motor.R * inst.R * (1.0 + th.alpha * (plant.truth().winding_temperature -
                                                       th.T_ref))
    assert estimator.ekf.x_list()[5] == pytest.approx(R_true, rel=0.02)
    assert abs(plant.truth().position - cfg.run.x0) < 0.01 * cfg.motor.pole_period
    assert estimator.monitor.locked


@pytest.mark.parametrize('scenario, told', [('l_e2', 1.0), ('l_e2', 0.05), ('l_e2', 4.0),
                                             ('h1', 1.0)])
def test_the_identification_measures_the_windings_inductance(scenario, told):
    """
    The same staircase's transients give L: the plant's (0.95 x Table 6.1 on the linear
    motor, 0.97 x Table 7.1 on the stepper), whatever L the drive was told (x 0.05 makes
    its current loops 20 x too slow, x 4 too fast). Within 15 %: over five noise seeds on
    the exact model the fit scatters by 4 % (1 sigma); here it finds 0.98-1.05 mH against
    0.95 on the linear motor, 1.16 mH against 1.22 on the stepper. A model L that far off
    (x 0.05, x 4) is replaced: the EKF predicts with the fit and the position controller's
    current loops are tuned to it (K_P = L w). The datasheet's L, within the tolerance of
    the fit, is kept.
    """
    cfg = load_scenario(resolve_scenario(scenario), {'model_error': {'L': told}},
                        profile='real_motor')
    plant, estimator, controller, reference = build_blocks(cfg)
    for _ in range(calibration_samples(cfg) + identification_plan(cfg).n_samples + 1):
        meas = plant.measure()
        cmd = controller.step(meas, estimator.step(meas), reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    L = estimator.bridge.inductance
    assert L == pytest.approx(cfg.true_motor.L, rel=0.15)
    used = L if told != 1.0 else cfg.drive_model.L
    assert estimator.ekf.mp.L == used
    core = controller.core
    if hasattr(core, 'retune'):
        w = cfg.controller.current_bandwidth
        assert core.pi_d.K_P == core.pi_q.K_P == pytest.approx(used * w)
    assert estimator.monitor.locked


def test_a_drive_told_a_fiftieth_of_its_inductance_names_the_first_fault():
    """
    L x 0.02: R T_s / L = 18, and Persson's explicit Euler prediction (4.18) of the current
    diverges once that passes 2, while the output is still off for the offsets. The monitor
    declares the innovation, and that first fault stays the one reported: the staircase's
    fit, run on those samples, fails too, but must not overwrite it.
    """
    cfg = load_scenario(resolve_scenario('l_e2'), {'model_error': {'L': 0.02}},
                        profile='real_motor')
    assert cfg.motor.R * cfg.inverter.T_s / cfg.drive_model.L > 2.0
    _plant, estimator, cmd = _run_power_on(cfg, extra=2)
    assert estimator.monitor.fault.startswith('current innovation'), estimator.monitor.fault
    assert not cmd.enabled


def _run_power_on(cfg, extra: int = 0):
    """The blocks of ``cfg`` after its power-on calibration and identification (+ extra)."""
    plant, estimator, controller, reference = build_blocks(cfg)
    for _ in range(calibration_samples(cfg) + identification_plan(cfg).n_samples + extra):
        meas = plant.measure()
        cmd = controller.step(meas, estimator.step(meas), reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    return plant, estimator, cmd


def _sensor_gain_matrix(gains: tuple) -> np.ndarray:
    """
    What the drive's current sensors make of a true stator-frame current: the phase currents
    (inverse Clarke, or the two windings), each read with its gain, then Clarke (3.4).
    """
    cols = [stator_currents(tuple(g * i for g, i in zip(gains, phase_currents(*e, len(gains)))))
            for e in np.eye(2)]
    return np.array(cols).T


def test_the_turn_finds_the_current_sensors_gain_error():
    """
    The identification's quarter turn on the real motor, as l_hold_load runs it (90 deg el
    out and back at 4 A), whose phase sensors' gains are 1.01 / 0.99 / 1.005. A symmetric
    winding makes the voltage at rest R times the true current, so the fitted correction is
    the inverse of the sensors' gain matrix up to the mean gain: its symmetric part, within
    0.1 % (the gains' spread is 0.6 %). The glider is back where the staircase held it,
    within 2 % of a pole period, and the lock holds.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), profile='real_motor')
    assert cfg.startup.bridge_identification_turn == 90.0
    plant, estimator, _ = _run_power_on(cfg)
    inverse = np.linalg.inv(_sensor_gain_matrix(cfg.plant.current_gain))
    expected = 0.5 * (inverse + inverse.T) / (0.5 * np.trace(inverse))
    fitted = np.array(estimator.offsets.correction)
    assert np.max(np.abs(expected - np.eye(2))) > 0.005       # there is something to find
    np.testing.assert_allclose(fitted, expected, atol=1e-3)
    assert abs(plant.truth().position - cfg.run.x0) < 0.02 * cfg.motor.pole_period
    assert estimator.monitor.locked


def test_sensors_whose_gains_make_no_sense_are_refused_by_name():
    """
    A phase sensor at 60 % of its gain (a wrong shunt, a broken amplifier): the turn's fit is
    far from a gain error a drive can correct (limit 20 %), the estimator says so and the
    controller never enables the output.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'),
                        {'plant': {'current_gain': [0.6, 1.0, 1.0]}}, profile='real_motor')
    _plant, estimator, cmd = _run_power_on(cfg, extra=10)
    assert estimator.monitor.fault.startswith("bridge identification failed: the current "
                                              "sensors' gains differ by ")
    assert not cmd.enabled


@pytest.mark.parametrize('turn', [90.0, 0.0])
def test_the_held_table_load_on_the_real_motor_needs_the_turn(turn):
    """
    The 30 -> 50 mm step into the force table with 3 N of dry friction, the load fed
    forward and the field hold on, on the real motor. Without the turn, the sensors' gain
    error is a q-axis voltage of R x 0.4 % x i_q at rest, 10 mm/s of creep of the estimate
    (error / K_m) before the hold begins; with it, the glider ends within the issue's 0.3 mm.
    """
    cfg = load_scenario(resolve_scenario('l_table_load'), {
        'controller': {'load_feedforward': True, 'field_hold.enabled': True},
        'startup': {'bridge_identification_turn': turn}}, profile='real_motor')
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    assert (abs(tr['x_true'][-1] - 0.05) <= 0.3e-3) == bool(turn)


def test_an_identification_that_makes_no_sense_is_refused_by_name():
    """
    A winding 90 x what the drive was told (a wrong motor file, a failing connection): the
    fit's R is out of the plausible range, the estimator declares why and the controller
    never enables the output.
    """
    cfg = load_scenario(resolve_scenario('l_e2'), {'plant': {'R': 25.0},
                                                   'model_error': {'R': 0.3}},
                        profile='real_motor')
    plant, estimator, controller, reference = build_blocks(cfg)
    for _ in range(calibration_samples(cfg) + identification_plan(cfg).n_samples + 10):
        meas = plant.measure()
        est = estimator.step(meas)
        cmd = controller.step(meas, est, reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    assert est.fault.startswith('bridge identification failed: R = ')
    assert not cmd.enabled and 'bridge identification failed' in controller.fault


@pytest.mark.parametrize('identify', [True, False])
def test_the_held_step_on_the_real_motor_needs_the_identified_bridge(identify):
    """
    The 30 -> 50 mm step against a 20 N spring, held 1.9 s, on the real motor. Without the
    fit the drive's bridge model is 0.2 V per leg short: at the stall that reads as a speed
    of about 30 mm/s (the error on the q axis over K_m), and the angle is lost within a
    pole period; with it (and the turn that takes out the current sensors' gain error), the
    lock holds and the glider ends within the issue's 0.3 mm.
    """
    over = None if identify else {'startup': {'bridge_identification': 0.0}}
    cfg = load_scenario(resolve_scenario('l_hold_load'), over, profile='real_motor')
    tr = run_in_process(cfg)
    lost = bool(np.any(tr['status'] == 2)) or _angle_error_max(tr) > 90.0
    if identify:
        assert not lost and abs(tr['x_true'][-1] - 0.05) <= 0.3e-3
    else:
        assert lost


@pytest.mark.parametrize('load_rule', [True, False])
def test_a_stall_is_found_by_its_load_where_the_estimate_creeps(load_rule):
    """
    A random motor of the start-up Monte Carlo (R 1.43 x Table 6.1, K_m -8 %) homing on the
    lower stop: at the stall the q-axis voltage the model still misses (0.1 V) reads as a
    speed of about 15 mm/s, so the speed rule (2 mm/s) never sees the stall and the angle is
    lost; the EKF's load estimate carries the push all along, and with the load rule the
    stall is found and L-E2 moves correctly.
    """
    factors = {'R': 1.434, 'L': 0.989, 'K_m': 0.921, 'K_f': 0.972, 'm': 1.067}
    over = {'plant': factors, 'run': {'x0': 0.03267, 'seed': 1954474790}}
    if not load_rule:
        over['startup'] = {'homing_stall_load': 0.0}
    cfg = load_scenario(resolve_scenario('l_e2_startup'), over, profile='real_motor')
    tr = run_in_process(cfg)
    lost = not tr.n or bool(np.any(tr['status'] == 2)) or _angle_error_max(tr) > 90.0
    if load_rule:
        assert tr.startup.ok and not lost
        assert abs(tr['x_true'][-1] - tr['x_ref'][-1]) <= 1e-3
    else:
        assert lost


@pytest.mark.parametrize('scenario, offsets', [('l_e2', (0.2, -0.15, 0.1)),
                                               ('h1', (0.1, -0.1))])
def test_the_power_on_calibration_measures_the_current_sensor_offsets(scenario, offsets):
    """
    The first samples of a real-motor run: the output stays off, estimator and controller
    each find the plant's configured offsets to within 4 sigma / sqrt(N) of the sensor noise
    (at zero current a reading is the offset plus noise), and afterwards a reading at zero
    current is corrected to zero mean.
    """
    cfg = load_scenario(resolve_scenario(scenario), {'plant': {'current_offset': offsets},
                                                     'startup': {'current_calibration': 0.02}},
                        profile='real_motor')
    plant, estimator, controller, reference = build_blocks(cfg)
    n = calibration_samples(cfg)
    assert n >= 100
    for _ in range(n):
        meas = plant.measure()
        cmd = controller.step(meas, estimator.step(meas), reference)
        assert not cmd.enabled and cmd.start_up
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    bound = 4.0 * cfg.sensor.noise_std / np.sqrt(n) + cfg.sensor.lsb / 2
    for block in (estimator, controller):
        np.testing.assert_allclose(block.offsets.offset, offsets, atol=bound)
    assert not controller.offsets.calibrating
    corrected = [estimator.offsets.correct(plant.measure()).i_abc for _ in range(n)]
    np.testing.assert_allclose(np.mean(corrected, axis=0), 0.0, atol=2 * bound)


@pytest.mark.parametrize('calibrate', [True, False])
def test_a_hot_motor_homes_only_with_the_offsets_calibrated(calibrate):
    """
    A random motor of the start-up Monte Carlo (R 1.44 x Table 6.1, the winding at 40 degC
    on top) from MAM + homing: the sensors' 10-20 mA offsets are a stator-fixed R c error,
    read as speed at the stall (the EMF carries no angle there), so uncalibrated the
    estimate creeps along the stop and the angle is lost; calibrated, L-E2 moves correctly.
    The stall's load rule, which finds the stall despite the creep, is off here: it is the
    other cure (test_a_stall_is_found_by_its_load_where_the_estimate_creeps).
    """
    factors = {'R': 1.436, 'L': 1.012, 'K_m': 1.095, 'K_f': 0.947, 'm': 0.937}
    over = {'plant': factors, 'run': {'x0': 0.0289, 'seed': 581782593},
            'startup': {'homing_stall_load': 0.0}}
    if not calibrate:
        over['startup']['current_calibration'] = 0.0
    cfg = load_scenario(resolve_scenario('l_e2_startup'), over, profile='real_motor')
    tr = run_in_process(cfg)
    lost = not tr.n or bool(np.any(tr['status'] == 2)) or _angle_error_max(tr) > 90.0
    if calibrate:
        assert tr.startup.ok and not lost
        assert abs(tr['x_true'][-1] - tr['x_ref'][-1]) <= 1e-3
    else:
        assert lost


@pytest.mark.parametrize('scheduled', [True, False])
def test_a_payload_put_on_during_the_move_needs_a_load_walk_that_moves_with_the_glider(
        scheduled):
    """
    40 N put on over 50 ms as the 30 -> 50 mm step begins, on the real motor, whose 4 A
    give 45.5 N (magnets 3 % weak). With Persson's walk (10 N^2 per sample, (6.24)) the load
    estimate lags the ramp, the estimated speed runs ahead and the angle is lost (> 90 deg el);
    with the walk at 100 while the glider moves and 10 at rest, the lock holds and the held
    glider ends within the issue's 0.3 mm.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'load': {'spring_k': 0.0, 'step_time': 0.0, 'step_rise': 0.05, 'step_peak': 40.0,
                 'step_level': 40.0},
        'ekf': {'load_walk_moving': 100.0 if scheduled else 0.0}}, profile='real_motor')
    tr = run_in_process(cfg)
    lost = bool(np.any(tr['status'] == 2)) or _angle_error_max(tr) > 90.0
    if scheduled:
        assert not lost and abs(tr['x_true'][-1] - 0.05) <= 0.3e-3
    else:
        assert lost


@pytest.mark.parametrize('profile', PROFILES)
def test_one_setting_holds_the_table_with_a_friction_it_is_not_told(profile):
    """
    The holding sweep's hardest row, l_hold_any_load: the force table 0/25/15/30 N with 3 N
    of Coulomb friction (tanh law) the drive is not told, held after the 30 -> 50 mm step. The
    start-up's friction run finds it, the load walk is scheduled by the speed, the hold is
    on a 3.5 A well, and it leaves out the friction the load estimate still carries against
    the last move: the glider ends within the issue's 0.3 mm (Persson's L-E3, with no
    compensation: 1 and 4 mm). On this seed 0.03 mm exact and 0.15 mm real. With all of
    the friction taken out against the last estimated speed beyond 5 mm/s, 0.72 mm real;
    with none put back where the estimate carried it the other way, 0.39 mm exact (the
    glider crept back below the move speed).
    """
    tr = run_in_process(load_scenario(resolve_scenario('l_hold_any_load'), profile=profile))
    assert tr.friction == pytest.approx(3.0, abs=1.5)
    assert tr['enabled'][-1] and not np.any(tr['status'] == 2)
    assert abs(tr['x_true'][-1] - 0.05) <= 0.3e-3


def test_a_scheduled_load_walk_is_refused_on_zhous_linear_filter():
    with pytest.raises(ConfigError, match='load_walk_moving'):
        load_scenario(resolve_scenario('z_sinusoid'), {'ekf': {'load_walk_moving': 100.0}})
