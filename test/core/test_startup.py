"""Sensorless start-up (issue 3): detection -> EKF init -> control; failures keep it off."""

import dataclasses
import math

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.metrics import summarise
from motor_drive.core.scenario import build_blocks, Detection, load_scenario, run_in_process
from motor_drive.tools.scenarios import resolve_scenario


@pytest.fixture
def cfg():
    c = load_scenario(resolve_scenario('l_e2_startup'))
    return dataclasses.replace(c, run=dataclasses.replace(c.run, duration=0.3))


def test_mam_start_up_then_multiple_steps(cfg):
    """Unknown start at 137.7 mm: MAM finds the angle, the EKF starts there, L-E2 runs."""
    trace = run_in_process(cfg)
    su = trace.startup
    assert su.ok and su.method == 'mam' and su.polarity_resolved
    err = (cfg.motor.p * (su.position - cfg.run.x0) + math.pi) % (2 * math.pi) - math.pi
    assert abs(math.degrees(err)) < 10.0                  # S-MAM1: max 10 deg el
    s = summarise(trace, cfg.motor.pole_period)
    assert not s['lock_lost']
    assert s['final_position_error_mm'] < 1.0


def test_refused_detection_keeps_the_drive_off(cfg):
    """Too little polarity margin: the drive does not enable, and says why."""
    strict = dataclasses.replace(cfg, startup=dataclasses.replace(
        cfg.startup, min_polarity_margin=1e6))
    trace = run_in_process(strict)
    assert not trace.startup.ok and 'polarity margin' in trace.startup.reason
    assert (trace['enabled'] == 0).all()
    np.testing.assert_array_equal(trace['u_cmd'], 0.0)


def test_detection_while_moving_is_refused(cfg):
    """The plant's front end refuses a moving glider: the drive never reads the true speed."""
    plant, *_ = build_blocks(cfg)
    plant.x[2] = 0.2
    with pytest.raises(ConfigError, match='glider moving at 0.200 m/s: MAM needs standstill'):
        Detection(cfg)(plant)


def test_missing_or_foreign_table_is_named(cfg, tmp_path):
    missing = dataclasses.replace(cfg, startup=dataclasses.replace(cfg.startup,
                                                                   table='nope.csv'))
    with pytest.raises(ConfigError, match='nope.csv: MAM reference table not found'):
        run_in_process(missing)


def test_homing_finds_the_pole_pair_that_mam_missed(cfg):
    """
    From 12.2 mm MAM picks a table position whole periods off (sweep failures); homing to
    the lower end stop corrects the estimate by whole periods and L-E2 reaches its targets.
    """
    start = dataclasses.replace(cfg.run, x0=0.0122, seed=1003)
    plain = run_in_process(dataclasses.replace(cfg, run=start, startup=dataclasses.replace(
        cfg.startup, homing=False)))
    off = plain.startup.position - start.x0
    assert abs(off) > cfg.motor.pole_period / 2           # MAM alone: wrong pole pair
    assert summarise(plain, cfg.motor.pole_period)['final_position_error_mm'] > 5.0
    homed = run_in_process(dataclasses.replace(cfg, run=start))
    assert cfg.startup.homing and homed.startup.ok
    assert homed.start_up_samples > 0 and homed.n == cfg.n_samples
    n = homed.startup.homing_shift / cfg.motor.pole_period
    assert abs(n - round(n)) < 1e-9 and round(n) != 0     # whole periods, here needed
    s = summarise(homed, cfg.motor.pole_period)
    assert not s['lock_lost'] and s['final_position_error_mm'] < 1.0
    np.testing.assert_allclose(homed['x_hat'][0, 3], homed['x_true'][0], atol=1e-3)


@pytest.mark.parametrize('x0', [0.005, 0.01, 0.05])
def test_homing_ends_soon_after_the_glider_reaches_the_stop(cfg, x0):
    """
    The stall is declared on the mean speed over the 20 ms window: homing takes the travel
    at homing_speed (x0 / 0.2 m/s, the closed form) plus about that window, never the up to
    0.9 s the speed estimate's noise held a per-sample rule off at the stop.
    """
    start = dataclasses.replace(cfg.run, x0=x0)
    trace = run_in_process(dataclasses.replace(cfg, run=start))
    travel = x0 / cfg.startup.homing_speed
    assert trace.startup.ok
    assert travel < trace.startup.homing_duration < 2.0 * (travel + 0.02) + 0.03


def test_homing_without_a_stall_keeps_the_drive_off(cfg):
    """A homing move that finds no end stop in time trips the drive, and says why."""
    short = dataclasses.replace(cfg, startup=dataclasses.replace(cfg.startup,
                                                                 homing_timeout=0.05))
    trace = run_in_process(short)
    assert not trace.startup.ok and 'no stall within 0.05 s' in trace.startup.reason
    assert trace.start_up_samples == round(0.05 / cfg.inverter.T_s)
    assert (trace['enabled'] == 0).all()


def test_a_shift_that_is_not_whole_periods_is_refused(cfg):
    _plant, estimator, *_ = build_blocks(cfg)
    x = estimator.ekf.x_list()[3]
    with pytest.raises(ConfigError, match='not a whole number of pole periods'):
        estimator.shift(0.25 * cfg.motor.pole_period)
    assert estimator.ekf.x_list()[3] == x
    estimator.shift(-2 * cfg.motor.pole_period)
    assert estimator.ekf.x_list()[3] == pytest.approx(x - 2 * cfg.motor.pole_period)


def test_travel_check_waits_for_the_homing_shift(cfg):
    """Before homing the estimate may lie whole periods outside the travel: not a fault."""
    _plant, estimator, *_ = build_blocks(cfg)
    assert not estimator.monitor.travel_check
    assert estimator.monitor.check((0.0, 0.0), 0.0, cfg.motor.x_max + 0.05) == ''
    estimator.shift(0.0)
    assert 'outside the travel' in estimator.monitor.check((0.0, 0.0), 0.0,
                                                           cfg.motor.x_max + 0.05)


@pytest.fixture
def upset():
    return load_scenario(resolve_scenario('l_redetect'))


def test_a_lost_lock_at_standstill_is_redetected_and_the_drive_resumes(upset):
    """180 deg el upset while holding: lost, output off, MAM again at rest, homing, moves."""
    trace = run_in_process(upset)
    lost = np.flatnonzero(trace['status'] == 2)
    t_lost = trace['t'][lost[0]]
    assert upset.run.upset_at <= t_lost < upset.run.upset_at + 0.05     # the monitor saw it
    attempts = trace.redetections
    assert attempts[-1][1].ok and all('moving' in r.reason for _k, r in attempts[:-1])
    k_ok = attempts[-1][0]
    assert (k_ok - attempts[0][0]) * upset.inverter.T_s >= upset.startup.redetect_delay * (
        len(attempts) - 1) - 1e-9
    # output off from the loss until the re-detection, on again at the end, target reached
    off = (trace['t'] > t_lost + 1e-3) & (trace['t'] < k_ok * upset.inverter.T_s)
    assert (trace['enabled'][off] == 0).all() and trace['enabled'][-1] == 1
    assert trace['status'][-1] == 1
    assert abs(trace['x_true'][-1] - trace['x_ref'][-1]) < 1e-3


def test_without_redetect_a_lost_lock_keeps_the_drive_off(upset):
    off = dataclasses.replace(upset, startup=dataclasses.replace(upset.startup, redetect=False))
    trace = run_in_process(off)
    lost = np.flatnonzero(trace['status'] == 2)
    assert len(lost) and not trace.redetections
    assert (trace['enabled'][lost[0] + 1:] == 0).all()


def test_redetection_waits_and_counts_its_attempts():
    from motor_drive.core.startup import Redetection, StartupConfig
    r = Redetection(StartupConfig(method='mam', redetect=True, redetect_attempts=2,
                                  redetect_delay=0.01),
                    T_s=1e-3)
    assert not r.due(0, lost=False)
    assert [k for k in range(1, 60) if r.due(k, lost=True)] == [11, 21]   # then none left
    assert r.attempts == 2 and not r.due(100, lost=True)


def test_redetect_needs_a_detection_it_can_repeat():
    from motor_drive.core.startup import StartupConfig
    for method in ('known', 'dc_alignment'):
        with pytest.raises(ConfigError, match='startup.redetect = true needs startup.method'):
            StartupConfig(method=method, redetect=True)


def test_clearing_a_fault_mid_homing_starts_the_homing_afresh(cfg):
    plant, estimator, controller, reference = build_blocks(cfg)
    for _ in range(50):
        meas = plant.measure()
        cmd = controller.step(meas, estimator.step(meas), reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    assert cmd.start_up and controller.homing.samples == 50
    controller.trip('operator stop')
    controller.clear()
    assert controller.homing_active and controller.homing.samples == 0
    assert len(controller.homings) == 2


def test_no_drive_decision_reads_the_truth(cfg, monkeypatch):
    """
    Start-up, homing and L-E2 with every truth field scrambled: the drive's estimates and
    commands stay the same to the bit (issue 8 §4: the drive sees only measurements).
    """
    from motor_drive.core import plant as plant_module
    run = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, duration=0.05))
    honest = run_in_process(run)
    true_truth = plant_module.SimulatedPlant.truth
    rng = np.random.default_rng(3)

    def scrambled(self):
        t = true_truth(self)
        return dataclasses.replace(t, **{f: float(rng.normal()) for f in (
            'velocity', 'position', 'theta_e', 'load_force', 'winding_temperature')},
            i_ab=tuple(rng.normal(size=2)))
    monkeypatch.setattr(plant_module.SimulatedPlant, 'truth', scrambled)
    lied = run_in_process(run)
    assert lied.start_up_samples == honest.start_up_samples > 0
    assert not np.array_equal(lied['x_true'], honest['x_true'])     # the truth was scrambled
    for field in ('x_hat', 'u_cmd', 'enabled', 'i_dq_ref'):
        np.testing.assert_array_equal(lied[field], honest[field])


def test_a_check_across_fields_names_its_section_once():
    """The scenario loader prefixes a field's own message; one that names its section is kept."""
    with pytest.raises(ConfigError) as exc:
        load_scenario(resolve_scenario('l_hold_load'), {'startup': {'redetect': True}})
    assert 'l_hold_load.yaml: startup.redetect = true needs' in str(exc.value)
