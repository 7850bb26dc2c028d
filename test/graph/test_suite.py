"""
The four-process graph end to end: bag, summary, and equality with the in-process run.

One short L-E2 run (0.1 s, 1250 samples) is shared by the tests of this module.
"""

import dataclasses
import json
import os

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
import yaml

from motor_drive.core.scenario import load_scenario, merge, run_in_process
from motor_drive.tools.bag import read_trace
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.suite import run_suite

pytestmark = pytest.mark.graph

LOOP_TOPICS = ('/measurement', '/plant_truth', '/estimator_state', '/voltage_command',
               '/dq_currents')


@pytest.fixture(scope='module')
def graph_run(tmp_path_factory):
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': 0.1}})
    out = tmp_path_factory.mktemp('suite')
    domain = 50 + os.getpid() % 10
    niceness = os.nice(0)
    summary = run_suite(cfg, out, domain_id=domain, progress=False)
    summary['niceness_before_after'] = (niceness, os.nice(0))
    return cfg, out, summary


def test_a_recording_leaves_the_callers_priority_as_it_was(graph_run):
    """
    The recorder yields to the nodes in its own thread only: a niced caller would start the
    next run's nodes niced too, and on a machine with both cores busy a test session slowed
    down run after run (nice 19 after two runs, ~1.5 % of a core against the load).
    """
    before, after = graph_run[2]['niceness_before_after']
    assert after == before


def test_run_completes_with_summary(graph_run):
    cfg, out, summary = graph_run
    assert summary['completed'], summary['stop_reason']
    written = json.loads((out / 'summary.json').read_text())
    for key in ('final_position_error_mm', 'max_position_error_moving_mm',
                'angle_error_rms_deg_el', 'angle_error_max_deg_el', 'peak_speed_m_s',
                'peak_current_a', 'lock_lost'):
        assert key in written
    assert written['samples'] == cfg.n_samples
    assert not written['lock_lost']
    assert (out / 'plot.png').stat().st_size > 10_000


def test_bag_metadata_is_rosbag2_mcap(graph_run):
    _cfg, out, _summary = graph_run
    meta = yaml.safe_load((out / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(LOOP_TOPICS) <= set(topics)


def test_bag_decodes_with_an_independent_reader(graph_run):
    """The mcap library's own ROS 2 decoder (not rosbags) reads every loop sample back."""
    cfg, out, _summary = graph_run
    ks = {t: set() for t in LOOP_TOPICS}
    with open(out / 'bag' / 'bag.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, msg in reader.iter_decoded_messages(topics=LOOP_TOPICS):
            ks[channel.topic].add(msg.k)
            if channel.topic == '/estimator_state':
                assert len(msg.x) == 5 and len(msg.covariance) == 25
    for topic, got in ks.items():
        assert got == set(range(cfg.n_samples)), f'{topic}: {len(got)} samples'


def test_graph_and_in_process_give_the_same_trajectory(graph_run):
    """DESIGN.md §3: same scenario and seed -> the same trajectory through DDS and in-process."""
    cfg, out, _summary = graph_run
    graph = read_trace(out / 'bag')
    local = run_in_process(dataclasses.replace(cfg))
    for name in ('x_true', 'v_true', 'x_hat', 'u_ab', 'i_abc_meas', 'i_dq_ref'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)


def test_composed_nodes_give_the_same_trajectory(tmp_path):
    """
    The three drive nodes in one process (DESIGN.md §4 composition): the same numbers. On the
    real-motor plant with the resistance state, so every plant.* and ekf.* value the profile
    sets reaches the nodes as a parameter (a missed one would change the trajectory).
    """
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': 0.05}}, 'real_motor')
    assert not cfg.plant.exact and cfg.ekf.estimate_resistance
    domain = 40 + os.getpid() % 10
    summary = run_suite(cfg, tmp_path, domain_id=domain, progress=False, make_plot=False,
                        composed=True)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)
    np.testing.assert_allclose(graph['x_true'], local['x_true'], rtol=0, atol=1e-12)
    np.testing.assert_allclose(graph['R_hat'], local['R_hat'], rtol=0, atol=1e-12)
    np.testing.assert_allclose(graph['temperature_true'], local['temperature_true'], rtol=0,
                               atol=1e-12)


def test_the_hybrid_stepper_runs_through_the_same_nodes(tmp_path, domain_id):
    """
    Issue 9 §5: the HSM (two windings, the speed PI cascade, its own motor parameters) through
    the same four-node graph, on the real-motor plant: the in-process trajectory to 1e-12.
    """
    cfg = load_scenario(resolve_scenario('h1'), {'run': {'duration': 0.03}}, 'real_motor')
    assert cfg.motor.kind == 'hybrid_stepper' and cfg.controller.design == 'pi_speed'
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    assert np.isnan(graph['i_abc_meas'][:, 2]).all()          # two shunts, no phase c
    for name in ('x_hat', 'x_true', 'v_true', 'u_ab', 'i_abc_meas'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)


def test_microstepping_runs_through_the_same_nodes(tmp_path, domain_id):
    """
    The stepper microstepped below its sensorless range and back (control.microstep): the
    controller tells the estimator through ``ekf_estimator/follow_field`` before the sample,
    as in-process; the trajectory equals in-process to 1e-12 on the real-motor plant.
    """
    cfg = load_scenario(resolve_scenario('h_low_speed'), {
        'run': {'duration': 0.1}, 'reference': {'t_start': 0.01, 'period': 0.05}}, 'real_motor')
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    microstepped = local['i_dq_ref'][:, 0] == cfg.controller.microstep.current
    assert microstepped.any() and not microstepped[-1]       # entered, and left again
    for name in ('x_hat', 'x_true', 'u_ab', 'i_dq_ref'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)


@pytest.mark.long         # 1-3 min: 7400 samples through the graph
def test_the_field_hold_and_the_bridge_fit_run_through_the_same_nodes(tmp_path, domain_id):
    """
    Issue 8: the real-motor start (offset calibration, d-axis staircase and its turn, shortened
    here to 0.2 s, the bridge and the sensors' gains fitted in the estimator node) and a
    field hold that begins (0.2 s into the run) and ends (at 0.25 s, the next step), told to
    the estimator by ~/hold before the sample is answered, dithering against a friction it
    is told: the in-process trajectory to 1e-12.
    """
    cfg = load_scenario(resolve_scenario('l_hold_load'), {
        'run': {'duration': 0.27},
        'reference': {'kind': 'multi_step', 'positions': [0.03, 0.05], 'period': 0.25},
        'controller': {'field_hold.friction': 3.0},
        'startup': {'bridge_identification_turn_time': 0.2}},
        'real_motor')
    assert cfg.startup.bridge_identification > 0 and cfg.controller.field_hold.enabled
    assert cfg.startup.bridge_identification_turn > 0
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    hold = cfg.controller.field_hold
    held = local['i_dq_ref'][:, 0] == hold.dither_current        # the stiffer dithered well
    assert held.any() and not held[-1]          # the hold began and ended
    assert np.ptp(local['i_dq_ref'][held, 1]) > 1.0      # and dithered (2.5 x 3 N: +-0.64 A)
    assert graph.start_up_samples == local.start_up_samples
    for name in ('x_hat', 'R_hat', 'x_true', 'u_ab'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)


@pytest.mark.long         # 35 s here, more when busy: 13400 samples through the graph
def test_the_friction_run_tells_the_estimator_its_load_walk_through_the_nodes(tmp_path,
                                                                             domain_id):
    """
    The start-up's friction run on the real motor (shortened: 10 mm out and back at 0.1
    and 0.05 m/s), with the profile's fast load walk while it runs: the controller tells
    the estimator by ~/friction_run when it begins and ends, before the sample is answered.
    The in-process trajectory to 1e-12; without the walk it is another one (the control).
    """
    over = {'run': {'duration': 0.05}, 'load': {'spring_k': 0.0, 'coulomb': 10.0},
            'startup': {'bridge_identification_turn_time': 0.2,
                        'friction_identification': 0.01}}
    cfg = load_scenario(resolve_scenario('l_hold_load'), over, 'real_motor')
    assert cfg.ekf.load_walk_friction_run > 0
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    assert local.friction is not None
    slow = run_in_process(load_scenario(resolve_scenario('l_hold_load'),
                                        merge(over, {'ekf': {'load_walk_friction_run': 0.0}}),
                                        'real_motor'))
    assert np.max(np.abs(slow['x_hat'] - local['x_hat'])) > 1e-6
    assert graph.start_up_samples == local.start_up_samples
    for name in ('x_hat', 'R_hat', 'x_true', 'u_ab'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)


def test_zhous_drive_on_the_low_cost_sensor_runs_through_the_same_nodes(tmp_path, domain_id):
    """
    Issue 10 §5: Table 5.1 row 7 (design iii + friction compensation on the MRPS through
    LRHC, Zhou's dq filter) through the graph: the estimator compensates the sensor, the
    controller follows it; the in-process trajectory to 1e-12 and the p-p in summary.json.
    """
    cfg = load_scenario(resolve_scenario('z_sinusoid'), {'run': {'duration': 0.2}})
    assert cfg.position_sensor.source == 'mrps_lrhc' and cfg.ekf.model == 'dq_decoupled'
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(cfg)
    for name in ('x_sensor', 'x_hat', 'x_true', 'u_ab', 'x_ref'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12,
                                   err_msg=name)
    assert summary['pp_running_deg_mech'] > 0.0 and 'reversals_s' in summary


def test_realtime_mode_runs_on_the_wall_clock(tmp_path):
    """Real-time mode: the plant free-runs at the configured rate and counts misses."""
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': 0.04}})   # 500 samples
    domain = 30 + __import__('os').getpid() % 10
    summary = run_suite(cfg, tmp_path, domain_id=domain, mode='realtime', realtime_rate=400.0,
                        progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    assert summary['mode'] == 'realtime'
    assert 0 <= summary['missed_deadlines'] < cfg.n_samples
    # the loop closed: amperes flowed (the sensors' noise is milliamperes). How near the step
    # comes to its 4 A limit depends on which commands missed their deadline, so on the
    # machine's load (3.45 A with both cores busy), and is not asserted
    assert summary['peak_current_a'] > 1.0


def test_lrhc_calibrates_from_a_bag_the_suite_recorded(tmp_path, domain_id):
    """
    Issue 10 §2: the low-cost sensor's reading travels in the measurement topic; the LRHC
    tool fits it from the recorded bag (one revolution at 240 rpm on the encoder) within
    Zhou's +-10 deg el, as a user runs it.
    """
    from motor_drive.core.estimation.lrhc import LrhcModel
    from motor_drive.tools.lrhc import main
    cfg = load_scenario(resolve_scenario('z_lrhc_slow'), {
        'run': {'duration': 0.25}, 'reference': {'positions': [25.133, 25.133]}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    assert main(['calibrate', '--bag', str(tmp_path / 'bag'), '--out',
                 str(tmp_path / 'lrhc.yaml')]) == 0
    model = LrhcModel.load(tmp_path / 'lrhc.yaml', cfg.mrps.name, cfg.motor.name)
    assert model.order == 10
