"""
Zhou 2018 on the hybrid stepper: references with their derivatives, dry friction, the
designs (i)-(iv) against closed forms, Zhou's dq Kalman filter, the position sensor's
faults, and the thesis's key claim (the MRPS through LRHC positions as the encoder does).
"""

import math

import numpy as np
import pytest
import scipy.linalg

from motor_drive.core.control.pid_position import friction_feedforward, PidPositionConfig
from motor_drive.core.errors import ConfigError
from motor_drive.core.estimation.dq_kalman import transition
from motor_drive.core.loads import LoadConfig
from motor_drive.core.profiles import make_profile, ReferenceConfig
from motor_drive.core.scenario import build_blocks, load_scenario, run_in_process
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.zhou import ROWS, run_cell

ENCODER = {'position_sensor': {'source': 'encoder'}}


def _numeric_derivatives(profile, t, h=1e-5):
    x = [profile(t + d * h) for d in (-1, 0, 1)]
    return (x[2] - x[0]) / (2 * h), (x[2] - 2 * x[1] + x[0]) / h ** 2


@pytest.mark.parametrize('cfg', [
    ReferenceConfig(kind='sinusoid', amplitude=1.3, omega=10.0),
    ReferenceConfig(kind='cubic', positions=(0.04, 6.3, 3.2), period=0.75),
    ReferenceConfig(kind='speed_steps', positions=(5.0, 10.0, 15.0), period=1.0),
])
def test_motions_give_the_derivatives_of_their_position(cfg):
    """The feed-forward's speed and acceleration are those of the position (finite differences)."""
    profile = make_profile(cfg)
    for t in np.linspace(0.013, 2.2, 37):
        if cfg.kind != 'sinusoid' and abs(t / cfg.period - round(t / cfg.period)) < 1e-3:
            continue            # at a knot the derivative jumps (speed steps, cubics' a)
        x, v, a = profile.motion(t)
        dv, da = _numeric_derivatives(profile, t)
        assert x == profile(t)
        assert v == pytest.approx(dv, rel=1e-5, abs=1e-6)
        if cfg.kind != 'speed_steps':
            assert a == pytest.approx(da, rel=1e-3, abs=1e-3)


def test_cubics_are_rest_to_rest_through_their_waypoints():
    profile = make_profile(ReferenceConfig(kind='cubic', positions=(0.0, 2.0, -1.0),
                                           period=0.5))
    for i, x in enumerate((0.0, 2.0, -1.0)):
        pos, v, _ = profile.motion(0.5 * i)
        assert pos == pytest.approx(x) and v == pytest.approx(0.0, abs=1e-12)


def test_waypoints_csv_is_a_clamped_spline_through_its_rows(tmp_path):
    path = tmp_path / 'w.csv'
    path.write_text('# t, position\n0, 0\n0.5, 1\n1.0, 0.5\n1.5, 0.5\n')
    profile = make_profile(ReferenceConfig(kind='waypoints', file=str(path)))
    for t, x in ((0.0, 0.0), (0.5, 1.0), (1.0, 0.5), (1.5, 0.5)):
        assert profile(t) == pytest.approx(x, abs=1e-12)
    assert profile.motion(0.0)[1] == pytest.approx(0.0, abs=1e-12)    # at rest at both ends
    assert profile.motion(1.5)[1] == pytest.approx(0.0, abs=1e-12)
    path.write_text('0, 0\n0, 1\n')
    with pytest.raises(ConfigError, match='t increasing'):
        make_profile(ReferenceConfig(kind='waypoints', file=str(path)))


def test_dry_friction_falls_from_static_to_coulomb_and_may_differ_by_direction():
    load = LoadConfig(coulomb=0.015, static=0.02, stribeck_v=0.1, coulomb_v_eps=0.001,
                      negative_factor=1.2)
    assert load.force(0.0, 0.01) == pytest.approx(0.02, rel=0.02)      # breakaway
    assert load.force(0.0, 5.0) == pytest.approx(0.015, rel=1e-6)      # sliding
    assert load.force(0.0, -5.0) == pytest.approx(-0.018, rel=1e-6)    # 20 % more one way
    assert load.force(0.0, 0.0) == 0.0
    with pytest.raises(ConfigError, match='load.static'):
        LoadConfig(coulomb=0.02, static=0.01)


def test_the_triple_pole_gains_place_the_closed_loop_poles_at_the_bandwidth():
    """Digest §2.4: J s^3 + (K_D + K_v) s^2 + K_P s + K_I = J (s + w)^3."""
    J, K_v = 5e-5, 1e-4
    cfg = PidPositionConfig(design='iii', bandwidth=100.0)
    K_P, K_I, K_D = cfg.gains(J, K_v)
    np.testing.assert_allclose(np.roots([J, K_D + K_v, K_P, K_I]), [-100.0] * 3, rtol=1e-3)
    assert PidPositionConfig(design='ii').gains(J, K_v)[1] == 0.0   # Zhou §5.2.3: no integral


def test_friction_compensation_is_zhou_2_8():
    cfg = PidPositionConfig(friction_compensation=True, fc_magnitude=0.015, fc_speed=1.0,
                            fc_threshold=2.0)
    assert friction_feedforward(cfg, 1e-4, 0.5) == pytest.approx(0.015 * math.tanh(0.5))
    assert friction_feedforward(cfg, 1e-4, -3.0) == pytest.approx(-3e-4)   # above w_th: K_v w
    off = PidPositionConfig(friction_compensation=False)
    assert friction_feedforward(off, 1e-4, 0.5) == pytest.approx(5e-5)


def test_zhou_transition_is_the_first_order_discretisation_of_the_dq_model():
    """Phi, Gamma of (3.2) against the matrix exponential of the continuous model, O(T_s^2)."""
    cfg = load_scenario(resolve_scenario('z_sinusoid'))
    mp, T_s = cfg.drive_model, cfg.inverter.T_s
    R, L, K, J = mp.R, mp.L, mp.K_m, mp.J
    A = np.array([[-R / L, 0, 0, 0, 0], [0, -R / L, -K / L, 0, 0],
                  [0, K / J, -mp.K_f / J, 0, -1 / J], [0, 0, 1, 0, 0], [0, 0, 0, 0, 0]])
    Phi, Gamma = transition(mp, T_s)
    exact = scipy.linalg.expm(A * T_s)
    assert np.abs(Phi - exact).max() < np.abs(A * T_s).max() ** 2
    np.testing.assert_allclose(Gamma[:2], np.eye(2) * T_s / L)


def _hold(design: str, load: float, duration: float = 0.6):
    """Hold position 0 against a constant load torque on the encoder; final error (rad)."""
    cfg = load_scenario(resolve_scenario('z_sinusoid'), {
        **ENCODER, 'run': {'duration': duration},
        'reference': {'kind': 'step', 'positions': [0.0, 0.0]},
        'load': {'constant': load, 'coulomb': 0.0, 'static': 0.0},
        'plant': {'ripple_amplitude': 0.0}, 'motor': {'K_C': 0.0},
        'controller': {'pid': {'design': design}}})
    trace = run_in_process(cfg)
    return float(np.mean(trace['x_ref'][-200:] - trace['x_true'][-200:])), cfg


def test_design_ii_has_the_static_error_of_a_pd_loop_and_design_i_none():
    """
    Against a constant load tau_L at rest, (ii) (no integral, Zhou §5.2.3) settles at
    e = tau_L / K_P; (i) integrates it away.
    """
    e_ii, cfg = _hold('ii', 0.02)
    K_P = cfg.controller.pid.gains(cfg.drive_model.J, cfg.drive_model.K_f)[0]
    assert e_ii == pytest.approx(0.02 / K_P, rel=0.02)
    e_i, _ = _hold('i', 0.02)
    assert abs(e_i) < 0.02 * e_ii


def test_the_sensor_kf_estimates_the_speed_of_the_running_stepper():
    """Zhou's dq filter on the encoder: speed within 10 % of its peak (truth from the plant)."""
    cfg = load_scenario(resolve_scenario('z_sinusoid'), {**ENCODER, 'run': {'duration': 0.7}})
    trace = run_in_process(cfg)
    err = trace['x_hat'][:, 2] - trace['v_true']
    assert np.abs(err[2000:]).max() < 0.1 * np.abs(trace['v_true']).max()


@pytest.mark.parametrize('failure, text', [('nan', 'not finite'), ('stuck', 'stuck')])
def test_a_failed_mrps_stops_the_drive_and_names_the_sensor(failure, text):
    cfg = load_scenario(resolve_scenario('z_sinusoid'), {
        'run': {'duration': 0.4}, 'mrps': {'failure': failure, 'failure_time': 0.2}})
    trace = run_in_process(cfg)
    t, enabled = trace['t'], trace['enabled'].astype(bool)
    assert enabled[t < 0.2].all()
    off = t[~enabled]
    assert len(off) and off[0] < 0.2 + 0.03        # within the stuck time (20 ms) and a sample
    assert not enabled[t > off[0]].any()            # latched: the output stays off
    fault = _fault_text(cfg)
    assert fault.startswith('position sensor: MRPS') and text in fault


def _fault_text(cfg) -> str:
    """The estimator's first fault of the run (the loop of run_in_process)."""
    plant, est, controller, reference = build_blocks(cfg)
    for _ in range(cfg.n_samples):
        meas = plant.measure()
        e = est.step(meas)
        if e.fault:
            return e.fault
        cmd = controller.step(meas, e, reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
    return ''


def test_encoder_and_mrps_disagreement_is_a_fault():
    cfg = load_scenario(resolve_scenario('z_sinusoid'), {
        'run': {'duration': 0.05}, 'position_sensor': {'cross_check': 0.5},
        'mrps': {'offset': 8.0}})        # the fit was made at 5 deg: now 3 deg off
    assert 'disagree' in _fault_text(cfg)


def test_inconsistent_sensor_settings_are_refused():
    with pytest.raises(ConfigError, match='feedback'):
        load_scenario(resolve_scenario('z_sinusoid'), {'controller': {'feedback': 'encoder'}})
    with pytest.raises(ConfigError, match='mrps.enabled'):
        load_scenario(resolve_scenario('z_sinusoid'), {'mrps': {'enabled': False}})
    with pytest.raises(ConfigError, match='lrhc_file'):
        load_scenario(resolve_scenario('z_sinusoid'), {'position_sensor': {'lrhc_file': ''}})


@pytest.mark.long
def test_mrps_through_lrhc_positions_within_a_tenth_of_a_degree_of_the_encoder():
    """
    Zhou Table 5.1 on the sinusoid (p-p deg mech, running): the key claim, row 7 (MRPS +
    LRHC) within 0.1 deg of row 4 (the same design on the encoder); and two of the thesis's
    orderings: friction compensation helps (iii) (1.64 < 1.67), and design (iv)'s speed
    feedback beats (iii) on this smooth reference (1.29 < 1.67).
    """
    pp = {}
    for n in (3, 4, 5, 7):
        r = run_cell('z_sinusoid', ROWS[n - 1], 'sinusoid')
        assert r['completed']
        pp[n] = r['pp_running_deg_mech']
    assert abs(pp[7] - pp[4]) <= 0.1
    assert pp[4] < pp[3] and pp[5] < pp[3]
    encoder = {'pp_running_deg_mech': pp[4]}
    raw = run_cell('z_sinusoid', ROWS[6], 'sinusoid',
                   extra={'position_sensor': {'source': 'mrps'}, 'run': {'duration': 0.3}})
    # the raw sensor: its 5 deg offset is 250 deg el in the Park transform
    assert not raw['completed'] or raw['pp_deg_mech'] > 10 * encoder['pp_running_deg_mech']


@pytest.mark.long
def test_every_angle_source_closes_the_loop_as_its_sensor_error_predicts():
    """
    Row 7's design on the sinusoid with each angle source: the back-EMF angle (the MRPS +
    LRHC below its cut-off) and its fusion with the MRPS keep the encoder's figure (within
    0.1 deg); the MRPS aligned but uncompensated (LRHC bias only) adds the sensor's harmonic
    error (orders 1, 2, 4: 0.35, 0.25, 0.15 deg mech, digest §8.3), and each harmonic the
    fit removes brings it closer (orders 0 > 2 > 10).
    """
    def pp(**sensor):
        r = run_cell('z_sinusoid', ROWS[6], 'sinusoid', extra={'position_sensor': sensor})
        assert r['completed']
        return r['pp_running_deg_mech']

    encoder = pp(source='encoder')
    for source in ('back_emf', 'mrps_lrhc+back_emf'):
        assert abs(pp(source=source) - encoder) <= 0.1
    by_order = [pp(source='mrps_lrhc', lrhc_order=n) for n in (0, 2, 10)]
    assert by_order[0] > encoder + 0.5
    assert by_order[0] > by_order[1] > by_order[2]
    assert abs(by_order[2] - encoder) <= 0.1


@pytest.mark.long
def test_beyond_the_thesis_the_low_cost_sensor_runs_the_cubic_below_its_encoder_figure():
    """
    Rows 8/9 (design (iii), friction compensation at every speed, the loop at 25 Hz): on the
    cubic's running part, the MRPS through LRHC below the thesis's encoder figure (rows 3/4:
    1.11 / 1.10 deg) and within 0.1 deg of the encoder at the same tuning.
    """
    pp = {}
    for n in (8, 9):
        r = run_cell('z_sinusoid', ROWS[n - 1], 'cubic')
        assert r['completed']
        pp[n] = r['pp_running_deg_mech']
    assert pp[8] < 1.10
    assert abs(pp[8] - pp[9]) <= 0.1
