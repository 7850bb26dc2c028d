"""
The field hold (core.control.field_hold): at rest the drive freezes its current vector.

References: the field's restoring force in closed form, 3/2 K_m i_d sin(p dx) (the force
law of (6.21) on a stator-fixed current), and the issue's 0.3 mm static error -- not our
own output.
"""

import math

import numpy as np
import pytest

from motor_drive.core.control.field_hold import FieldHold, FieldHoldConfig
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import drive_estimator, load_scenario, run_in_process
from motor_drive.tools.scenarios import resolve_scenario

HOLD = {'field_hold.enabled': True}


def test_the_hold_begins_once_settled_and_ends_when_the_reference_moves():
    """The state machine alone: settle_time of settled samples, then frozen; a new r ends it."""
    T_s = 1e-4
    hold = FieldHold(FieldHoldConfig(enabled=True, settle_time=10 * T_s), T_s, 11.73)
    events = [hold.step(0.05, 0.05 + 0.5e-4, 1e-3, 0.3, 1.2) for _ in range(11)]
    assert events == [''] * 10 + ['enter']
    assert hold.active and (hold.position, hold.theta, hold.i_q_ref) == (0.05 + 0.5e-4, 0.3, 1.2)
    assert hold.step(0.05, 0.06, 1.0, 2.0, 0.0) == ''       # held: the estimate is not read
    assert hold.step(0.08, 0.05, 0.0, 0.3, 1.2) == 'leave' and not hold.active
    # an approach that is not settled never freezes
    assert {hold.step(0.08, 0.079, 0.0, 0.0, 0.0) for _ in range(50)} == {''}


@pytest.mark.parametrize('held', [(math.nan, 2e-5), (0.05, 0.0), (0.05, math.inf)])
def test_a_hold_request_that_makes_no_sense_is_refused(held):
    """~/hold is a service anyone may call: a NaN position or a zero 1-sigma is refused."""
    estimator = drive_estimator(load_scenario(resolve_scenario('l_hold_load')))
    with pytest.raises(ConfigError, match='field hold at'):
        estimator.hold(held)
    assert estimator.held == ()


def test_the_hold_needs_the_lq_design():
    with pytest.raises(ConfigError, match='field_hold needs design = lq_position'):
        load_scenario(resolve_scenario('h1'), {'controller': HOLD})


def test_a_hold_current_beyond_the_loops_limit_is_refused():
    with pytest.raises(ConfigError, match=r'field_hold.dither_current = 5.0 A must be <= i_max'):
        load_scenario(resolve_scenario('l_hold_friction'),
                      {'controller': {'field_hold.dither_current': 5.0}})


@pytest.mark.parametrize('step', [1.0, 2.0, 4.0])
def test_a_load_step_on_the_held_glider_moves_it_as_the_field_law_says(step):
    """
    Held at 50 mm (no spring), a load step of 1-4 N: the glider settles where the field's
    force balances it, 3/2 K_m i_d sin(p dx) = dF (0.29 mm per N at the 1.5 A lock).
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'run': {'duration': 1.2}, 'controller': HOLD,
        'load': {'spring_k': 0.0, 'step_time': 0.8, 'step_peak': step, 'step_level': step}})
    tr = run_in_process(cfg)
    t, x = tr['t'], tr['x_true']
    before, after = x[(t > 0.7) & (t < 0.8)].mean(), x[t > 1.1].mean()
    mp, i_d = cfg.drive_model, cfg.controller.field_hold.current
    expected = math.asin(step / (1.5 * mp.K_m * i_d)) / mp.p
    assert before - after == pytest.approx(expected, rel=0.03)


@pytest.mark.parametrize('hold', [False, True])
def test_the_hold_keeps_the_glider_where_the_estimate_would_creep(hold):
    """
    The 30 -> 50 mm step against a 20 N spring, held 1.9 s: following the estimate, which
    creeps at rest (Persson §4.10), the glider ends beyond the issue's 0.3 mm; on the frozen
    vector within it.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'),
                        {'controller': {'field_hold.enabled': hold}})
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    error = abs(tr['x_true'][-1] - 0.05)
    assert (error <= 0.3e-3) == hold


def held_force_current(speeds, load_at_rest: float = 10.0) -> float:
    """
    The hold's frozen force current (A) after an approach at these estimated speeds (m/s),
    the load estimate 10 N while they run and ``load_at_rest`` once the glider stops.
    """
    T_s = 1e-4
    hold = FieldHold(FieldHoldConfig(enabled=True, settle_time=10 * T_s, friction=5.865),
                     T_s, 11.73)
    for v in speeds:
        hold.step(0.05, 0.04, v, 0.3, 1.2, 10.0)
    while hold.step(0.05, 0.05, 1e-3, 0.3, 1.2, load_at_rest) != 'enter':
        pass
    return hold.i_q_ref


@pytest.mark.parametrize('sense', [1.0, -1.0])
def test_the_held_force_leaves_out_the_friction_against_the_last_move(sense):
    """
    The frozen force current is the loop's less friction / (3/2 K_m) = 0.5 A, against the
    last move: the approach, not a speed sample of the estimate's noise at rest beyond the
    hold's 5 mm/s (the real motor's +-5 mm/s), but a return after an overshoot, which
    the friction then opposes.
    """
    assert held_force_current([sense * 0.2, -sense * 6e-3]) == pytest.approx(
        1.2 - sense * 0.5, abs=1e-12)
    assert held_force_current([sense * 0.2, -sense * 0.02]) == pytest.approx(
        1.2 + sense * 0.5, abs=1e-12)


@pytest.mark.parametrize('sense', [1.0, -1.0])
def test_the_held_force_leaves_out_only_the_friction_the_load_estimate_still_carries(sense):
    """
    While the glider slides, the load estimate carries the friction against the motion;
    what it gives back once the glider stops is no longer in the loop's force. Given back
    60 % of the 5.865 N, 40 % of the 0.5 A is left out; all of it, nothing. Given back
    more, the glider creeps back and the estimate carries the friction the other way (8 N:
    2.135 N = 0.182 A put back), up to all of it; an estimate that grew since carries all
    of it, and no more is left out.
    """
    def held(given_back: float) -> float:
        return held_force_current([sense * 0.2], 10.0 - sense * given_back)

    assert held(0.6 * 5.865) == pytest.approx(1.2 - sense * 0.2, abs=1e-12)
    assert held(5.865) == pytest.approx(1.2, abs=1e-12)
    assert held(8.0) == pytest.approx(1.2 + sense * 2.135 / 11.73, abs=1e-12)
    assert held(20.0) == pytest.approx(1.2 + sense * 0.5, abs=1e-12)
    assert held(-3.0) == pytest.approx(1.2 - sense * 0.5, abs=1e-12)


def test_the_dither_fades_out_and_stays_within_the_current_limit():
    """
    2.5 x 10 N at 50 Hz on a 2 A limit: clipped at 2 A, gone after 0.5 s, and the d axis on
    the dither's 3 A until then, on the hold's 1.5 A after.
    """
    T_s, k_f = 1e-4, 11.73
    hold = FieldHold(FieldHoldConfig(enabled=True, settle_time=10 * T_s, friction=10.0,
                                     dither_current=3.0), T_s, k_f, i_max=2.0)
    hold.step(0.05, 0.04, 0.2, 0.3, 1.0)
    while hold.step(0.05, 0.05, 1e-3, 0.3, 1.0) != 'enter':
        pass
    held = hold.i_q_ref
    currents, i_d = [], []
    for _ in range(6000):
        hold.step(0.05, 0.05, 0.0, 0.3, 1.0)
        currents.append(hold.i_q_ref)
        i_d.append(hold.i_d_ref)
    currents, i_d = np.array(currents), np.array(i_d)
    assert np.all(i_d[:4998] == 3.0) and np.all(i_d[5000:] == 1.5)
    assert held == pytest.approx(1.0 - 10.0 / k_f)
    assert currents.max() == pytest.approx(2.0) and currents.min() < held - 1.5
    assert np.all(np.abs(currents) <= 2.0)
    assert np.all(currents[5000:] == held)


@pytest.mark.parametrize('told', [False, True])
def test_against_sticking_friction_the_hold_pushes_only_the_load(told):
    """
    The 30 -> 50 mm step against 10 N of dry friction that sticks (load.stiction). The EKF
    has no dry friction, so its load estimate carries the friction while the glider moves,
    and the hold froze that push: the glider slid on 0.4 mm before it stuck. Told the
    friction, the hold leaves it out, and the glider stops within the issue's 0.3 mm.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'run': {'duration': 0.8}, 'load': {'spring_k': 0.0, 'coulomb': 10.0, 'stiction': True},
        'controller': {'field_hold.friction': 10.0 if told else 0.0}})
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    assert (abs(tr['x_true'][-1] - 0.05) <= 0.3e-3) == told


@pytest.mark.parametrize('dither', [0.0, 2.5])
def test_a_dither_lets_a_sticking_glider_slide_into_the_fields_well(dither):
    """
    The step against 10 N of sticking friction, told, on the real motor (l_hold_friction):
    the glider sticks and slips on the approach while the estimate moves on, and the stick
    holds it 0.4 mm from the well's centre, within the 2.9 mm that 10 N of breakaway allows
    against the well's 3.5 kN/m. Dithered (2.5 x the friction at 50 Hz, fading over 0.5 s,
    on the scenario's 3.5 A well), it slides into the well and ends within the issue's
    0.3 mm.
    """
    cfg = load_scenario(resolve_scenario('l_hold_friction'), {
        'run': {'duration': 0.9}, 'controller': {'field_hold.dither': dither}},
        profile='real_motor')
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    assert (abs(tr['x_true'][-1] - 0.05) <= 0.3e-3) == bool(dither)
