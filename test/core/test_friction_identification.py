"""
The start-up's friction run (core.friction_identification): the dry friction apart from a
load that changes along the stroke.

References: the friction put into the synthetic load estimates and into the plant, and the
issue's 0.3 mm static error -- not our own output.
"""

import numpy as np
import pytest

from motor_drive.core.errors import ConfigError
from motor_drive.core.friction_identification import FrictionIdentification
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.core.startup import StartupConfig
from motor_drive.tools.scenarios import resolve_scenario

T_S = 1e-4
# the holding sweep's table, kinked at 40 and 50 mm (N at m)
TABLE = ([0.03, 0.04, 0.05, 0.06], [0.0, 25.0, 15.0, 30.0])
FORCE_LIMIT = 46.9      # N: 3/2 K_m at 4 A on the ETEL motor


def _model():
    return load_scenario(resolve_scenario('l_hold_load')).drive_model


def _run(friction: float, x0: float, follows: bool = True):
    """
    The run on an ideal loop, a first-order lag of 10 ms (1 mm behind at 0.1 m/s), and a
    load estimate that lags the true load, table + F_c sign(v), by 10 ms.
    """
    run = FrictionIdentification(StartupConfig(friction_identification=0.02), _model(), T_S,
                                 FORCE_LIMIT)
    x, v = x0, 0.0
    while run.active:
        load = np.interp(x - 0.01 * v, *TABLE) + friction * np.sign(v)
        r = run.step(x, v, load)
        v = (r - x) / 0.01 if follows else 0.0
        x += v * T_S
    return run


@pytest.mark.parametrize('friction', [0.0, 3.0, 10.0])
def test_the_run_sets_the_friction_apart_from_a_table_and_the_estimates_lag(friction):
    """
    Over 20 mm of the kinked table (0 -> 25 -> 15 N), with the estimate 10 ms behind: the
    lag changes sign with the motion as the friction does (fitted without the speed term it
    took 0.5 N off); with it, the friction put in comes back within 0.1 N.
    """
    run = _run(friction, 0.03)
    assert run.ok, run.reason
    assert run.friction == pytest.approx(friction, abs=0.1)


def test_the_run_goes_towards_the_longer_travel():
    """Started 10 mm below the upper end (200 mm), the run goes down and still finds it."""
    run = _run(3.0, 0.19)
    assert run.ok and run.start[1] == -1.0
    assert run.friction == pytest.approx(3.0, abs=0.1)


def test_a_loop_that_does_not_follow_fails_the_start_up_with_the_reason():
    run = _run(3.0, 0.03, follows=False)
    assert not run.ok and run.friction == 0.0
    assert 'friction identification: the run kept its speed in [0, 0, 0, 0] samples' in run.reason


def test_a_run_without_a_speed_is_refused():
    with pytest.raises(ConfigError, match='needs at least one speed'):
        StartupConfig(friction_identification=0.02, friction_identification_speeds=())


def test_a_load_estimate_beyond_the_force_limit_ends_the_run_at_once():
    """
    The real motor's 10 N runs lost the angle at a reversal, unseen by the lock monitor, and
    pushed 4 A the wrong way; the estimate's load then went past what 4 A can push. No load
    the run could move is that large, so the run ends there, on that sample.
    """
    run = FrictionIdentification(StartupConfig(friction_identification=0.02), _model(), T_S,
                                 FORCE_LIMIT)
    for _ in range(100):
        run.step(0.03, 0.0, 10.0)
    assert run.active
    run.step(0.03, 0.0, -47.0)
    assert not run.active and not run.ok and run.samples == 101
    assert 'load estimate -47.0 N is beyond the force limit 46.9 N' in run.reason


@pytest.mark.parametrize('identify', [False, True])
def test_with_the_friction_found_the_hold_pushes_only_the_load(identify):
    """
    The 30 -> 50 mm step against 10 N of dry friction that creeps (the plant's tanh law).
    The EKF has no dry friction, so the hold froze the push that carried the glider against
    it, and the glider creeps on past 0.3 mm. After the run out and back the drive knows
    the friction (the plant's 10 N within 1 N), leaves it out, and the glider stays within
    the issue's 0.3 mm.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'run': {'duration': 0.8}, 'load': {'spring_k': 0.0, 'coulomb': 10.0},
        'startup': {'friction_identification': 0.02 if identify else 0.0}})
    tr = run_in_process(cfg)
    assert not np.any(tr['status'] == 2)
    assert (abs(tr['x_true'][-1] - 0.05) <= 0.3e-3) == identify
    if identify:
        assert tr.friction == pytest.approx(10.0, abs=1.0)


@pytest.mark.parametrize('walk', [0.0, 100.0])
def test_on_the_real_motor_the_run_needs_a_load_walk_that_follows_its_reversals(walk):
    """
    The same step on the real motor. At each reversal of the run the dry friction steps by
    20 N; Persson's walk follows it too late, the estimate loses the glider and the
    start-up is refused (the control, walk 0). With the profile's fast walk during the run
    only (ekf.load_walk_friction_run) it finds the plant's 10 N within 1 N, and the held
    glider ends within the issue's 0.3 mm, on Persson's walk again.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'run': {'duration': 0.8}, 'load': {'spring_k': 0.0, 'coulomb': 10.0},
        'startup': {'friction_identification': 0.02},
        'ekf': {'load_walk_friction_run': walk}}, profile='real_motor')
    tr = run_in_process(cfg)
    if not walk:
        assert tr.friction is None and not tr['enabled'][-1]
        return
    assert tr.friction == pytest.approx(10.0, abs=1.0)
    assert not np.any(tr['status'] == 2)
    assert abs(tr['x_true'][-1] - 0.05) <= 0.3e-3
