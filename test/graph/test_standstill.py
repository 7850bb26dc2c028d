"""The start-up sequence in the graph: MAM detection -> EKF init -> control (issue 3)."""

import contextlib

import numpy as np
import pytest
from motor_drive_msgs.msg import StandstillResult
from motor_drive_msgs.srv import CommandAuthority, Detect, MamMeasure
from std_msgs.msg import String

from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools.bag import read_diagnostics, read_trace
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.suite import run_suite

from graph_helpers import Probe, start_node, stop

pytestmark = pytest.mark.graph

NEAR_STOP = 0.0069   # m: a start 6.9 mm above the lower end stop


@pytest.mark.parametrize('profile', ['exact', 'real_motor'])
def test_start_up_through_the_graph_equals_in_process(tmp_path, domain_id, profile):
    # x0 near the stop keeps the homing short: the graph runs ~30 samples/s on a busy machine;
    # the real motor adds the offset calibration and the d-axis staircase (bridge fit)
    cfg = load_scenario(resolve_scenario('l_e2_startup'), {'run': {'duration': 0.05,
                                                                   'x0': NEAR_STOP}}, profile)
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    local = run_in_process(cfg)
    assert summary['startup']['ok']
    assert summary['startup']['position_m'] == local.startup.position
    graph = read_trace(tmp_path / 'bag')
    # homing (the default start-up) ran through the graph: same samples, same shift
    assert cfg.startup.homing and graph.start_up_samples == local.start_up_samples > 0
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)


@pytest.mark.long
def test_redetection_through_the_graph_equals_in_process(tmp_path, domain_id):
    """L-redetect: the estimator holds the lost sample, the detector claims the inverter."""
    # shortened as above (8.6k samples instead of 20k): hold at the start, upset, re-detect
    cfg = load_scenario(resolve_scenario('l_redetect'), {
        'run': {'x0': NEAR_STOP, 'upset_at': 0.12, 'duration': 0.4},
        'reference': {'positions': [NEAR_STOP, NEAR_STOP]}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    local = run_in_process(cfg)
    assert [d.ok for _, d in local.redetections] == [False, False, True]
    graph = read_trace(tmp_path / 'bag')
    assert graph.start_up_samples == local.start_up_samples
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)
    # start-up, then one claim per re-detection attempt, each given back
    handovers = ['standstill_detector', 'position_controller'] * (1 + len(local.redetections))
    assert _owners(tmp_path / 'bag') == ['position_controller'] + handovers
    # driving again, and its diagnostics say so (they stayed at the lost lock's ERROR once)
    level, message, _ = read_diagnostics(tmp_path / 'bag')['/position_controller']
    assert level == 0, message


def test_hsm_pulse_start_up_through_the_graph_equals_in_process(tmp_path, domain_id):
    """
    Issue 9 §3: the HSM's current pulses through inverter_sim's ~/pulse_measure, served by
    the same standstill_detector, the EKF initialised from its result, then H1: the
    detected angle and the trajectory equal in-process to 1e-12.
    """
    cfg = load_scenario(resolve_scenario('h1'), {'run': {'duration': 0.02, 'x0': 1.234},
                                                 'startup': {'method': 'pulses'}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    local = run_in_process(cfg)
    assert summary['startup']['ok'] and summary['startup']['method'] == 'pulses'
    assert summary['startup']['theta_e_rad'] == local.startup.theta_e
    graph = read_trace(tmp_path / 'bag')
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)


@pytest.mark.long
def test_hsm_redetection_through_the_graph_equals_in_process(tmp_path, domain_id):
    """h_redetect: the estimator asks the detector for pulses again after the lost lock."""
    # shortened (6.5k samples instead of 15k): the upset at 0.04 s instead of 0.15 s; the
    # rotor is still turning at the first attempt (0.14 s, refused), at rest at the second
    cfg = load_scenario(resolve_scenario('h_redetect'),
                        {'run': {'duration': 0.26, 'upset_at': 0.04}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    local = run_in_process(cfg)
    assert [d.ok for _, d in local.redetections] == [False, True]
    graph = read_trace(tmp_path / 'bag')
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)


def test_dc_alignment_through_the_graph_equals_in_process(tmp_path, domain_id):
    """The detector commands the loop (start_up samples); estimator and controller wait."""
    cfg = load_scenario(resolve_scenario('l_e2_startup'), {
        'run': {'duration': 0.05}, 'startup': {'method': 'dc_alignment', 'homing': False},
        'dc_alignment': {'step_time': 0.1, 'ramp_time': 0.02}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    assert summary['completed'], summary['stop_reason']
    assert summary['startup']['ok'] and summary['startup']['method'] == 'dc_alignment'
    local = run_in_process(cfg)
    graph = read_trace(tmp_path / 'bag')
    assert (graph.start_up_samples, local.start_up_samples) == (round(0.2 / cfg.inverter.T_s),) * 2
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)
    # the detector's loop node holds the authority: the inverter checks the publishing node
    assert _owners(tmp_path / 'bag') == ['position_controller',
                                         'standstill_detector_dc_alignment',
                                         'position_controller']


def _owners(bag_path) -> list:
    from rosbags.highlevel import AnyReader
    with AnyReader([bag_path]) as bag:
        conns = [c for c in bag.connections if c.topic == '/command_authority']
        return [bag.deserialize(raw, c.msgtype).data
                for c, _t, raw in bag.messages(connections=conns)]


def _request_detect(probe, front_end=True):
    """Ask the detector for a MAM detection; return the answer's future."""
    if front_end:       # both processes up first: the detector waits 2 s per measurement
        fe = probe.node.create_client(MamMeasure, '/inverter_sim/mam_measure')
        probe.wait_for('the MAM front end', fe.service_is_ready)
    client = probe.node.create_client(Detect, '/standstill_detector/detect')
    probe.wait_for('the detect service', client.service_is_ready)
    return client.call_async(Detect.Request(method='mam'))


def _detect(probe, front_end=True):
    future = _request_detect(probe, front_end)
    probe.wait_for('the detection result', future.done, timeout=120)
    return future.result().result


@contextlib.contextmanager
def front_end_and_detector(domain_id, inverter_args=(), detector_args=(),
                           probe_name='test_probe'):
    """inverter_sim (not started) + standstill_detector processes and a probe."""
    inv = start_node('inverter_sim', domain_id, *inverter_args)
    det = start_node('standstill_detector', domain_id, *detector_args)
    probe = Probe(domain_id, probe_name)
    try:
        yield probe
    finally:
        probe.close()
        stop(inv, det)


def test_front_end_that_never_answers_fails_the_detection(domain_id):
    # the detector first claims the inverter's command authority, which is there: its
    # discovery on a busy machine took more than 2 s once (a fresh clone, both cores busy),
    # so the waits are sized for that (and the claim's answer gets the default 10 s)
    with front_end_and_detector(
            domain_id, ('-p', 'node.mam_front_end:=false', '-p', 'node.autostart:=false'),
            ('-p', 'node.discovery_timeout:=15.0')) as probe:
        authority = probe.node.create_client(CommandAuthority, '/inverter_sim/command_authority')
        probe.wait_for('the inverter', authority.service_is_ready)
        r = _detect(probe, front_end=False)
    assert r.status == StandstillResult.STATUS_FAILED
    assert 'inverter_sim/mam_measure not available within 15.0 s' in r.reason, r.reason


def test_detection_succeeds_with_the_front_end(domain_id):
    with front_end_and_detector(
            domain_id, ('-p', 'node.autostart:=false', '-p', 'run.x0:=0.0731')) as probe:
        r = _detect(probe)
    assert r.status == StandstillResult.STATUS_SUCCEEDED, r.reason
    err = (2 * np.pi * (r.position - 0.0731) / 0.032 + np.pi) % (2 * np.pi) - np.pi
    assert abs(np.degrees(err)) < 10.0 and r.measurements == 6


def test_the_result_goes_out_once_its_readers_are_matched(domain_id):
    """
    node.result_readers: a reader that matches a latched writer after the write can miss
    the sample in Fast DDS (eProsima/Fast-DDS#3822; the estimator once never started), so
    the detector waits for its readers: even a volatile one, matched after the detection
    ended, gets the result.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from motor_drive.nodes.qos import STATUS
    with front_end_and_detector(domain_id, ('-p', 'node.autostart:=false'),
                                ('-p', 'node.result_readers:=1',
                                 '-p', 'node.discovery_timeout:=600.0')) as probe:
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        future = _request_detect(probe)
        waiting = 'waiting for the readers of standstill_result (0 of 1)'
        probe.wait_for('the detector to wait for a reader', lambda: any(
            waiting in st.message for m in probe.received['/diagnostics'] for st in m.status))
        assert not future.done()
        probe.subscribe(StandstillResult, '/standstill_result', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE))
        got = probe.received['/standstill_result']
        probe.wait_for('the result', lambda: got and future.done())
    answer = future.result().result
    assert answer.status == StandstillResult.STATUS_SUCCEEDED, answer.reason
    assert [(r.position, r.theta_e) for r in got] == [(answer.position, answer.theta_e)]


def test_missing_table_stops_the_detector_with_its_name(domain_id):
    p = start_node('standstill_detector', domain_id, '-p', 'startup.table:=nope.csv')
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 2 and 'nope.csv: MAM reference table not found' in out


@pytest.mark.parametrize('fault,text', [('non_finite', 'not finite'),
                                        ('saturated', 'reading saturated at 1.0 V')])
def test_bad_front_end_readings_fail_the_detection(domain_id, fault, text):
    with front_end_and_detector(
            domain_id, ('-p', 'node.autostart:=false', '-p', f'node.mam_fault:={fault}')) as probe:
        r = _detect(probe)
    assert r.status == StandstillResult.STATUS_FAILED and text in r.reason


def _call(probe, srv, name, request):
    client = probe.node.create_client(srv, name)
    probe.wait_for(name, client.service_is_ready)
    future = client.call_async(request)
    probe.wait_for(f'the answer of {name}', future.done)
    return future.result()


def test_command_authority_is_explicit_and_its_lease_expires(domain_id):
    """One holder at a time; the front end serves only it; a dead holder's lease ends."""
    from motor_drive.nodes.qos import AUTHORITY_QOS
    inv = start_node('inverter_sim', domain_id, '-p', 'node.autostart:=false')
    probe = Probe(domain_id)
    try:
        probe.subscribe(String, '/command_authority', AUTHORITY_QOS)
        owners = probe.received['/command_authority']
        probe.wait_for('the latched owner', lambda: owners)
        assert owners[-1].data == 'position_controller'
        name = '/inverter_sim/command_authority'
        mam = MamMeasure.Request(source='intruder', phase='a', sign=1, frequency=350e3,
                                 i_hat=0.01)
        r = _call(probe, MamMeasure, '/inverter_sim/mam_measure', mam)
        assert not r.success and 'intruder does not hold the command authority' in r.message
        # a lease longer than any service round trip here (a 0.5 s one ran out between two
        # calls with both cores busy), then renewed short to watch it expire
        claim = CommandAuthority.Request(source='intruder', claim=True, lease=600.0)
        r = _call(probe, CommandAuthority, name, claim)
        assert r.success and r.owner == 'intruder'
        r = _call(probe, CommandAuthority, name,
                  CommandAuthority.Request(source='standstill_detector', claim=True))
        assert not r.success and 'held by intruder' in r.message
        assert _call(probe, MamMeasure, '/inverter_sim/mam_measure', mam).success
        claim.lease = 0.5
        assert _call(probe, CommandAuthority, name, claim).success
        # the intruder never releases: its lease runs out, the controller owns it again
        probe.wait_for('the lease to expire', lambda: owners[-1].data == 'position_controller',
                       timeout=60)
        assert [o.data for o in owners[-2:]] == ['intruder', 'position_controller']
    finally:
        probe.close()
        stop(inv)


def test_detection_while_moving_is_refused(domain_id):
    """The probe plays the controller (by its node name) and pushes the glider; MAM refuses."""
    import math
    from motor_drive_msgs.msg import Measurement, VoltageCommand
    from motor_drive.nodes.qos import AUTHORITY_QOS, LOCKSTEP
    with front_end_and_detector(domain_id, ('-p', 'node.min_subscribers:=1', '-p',
                                            'run.duration:=5.0', '-p', 'run.x0:=0.05'),
                                probe_name='position_controller') as probe:
        pub = probe.publisher(VoltageCommand, '/voltage_command', LOCKSTEP)
        state = {'v': 0.0}

        def push(m):
            theta = 2 * math.pi * m.encoder_position / 0.032
            state['v'] = m.encoder_velocity
            cmd = VoltageCommand(k=m.k, enabled=True, source='position_controller')
            u_q = 3.0 if m.encoder_position < 0.1 else -3.0      # swing about 100 mm
            cmd.u_ab = [-u_q * math.sin(theta), u_q * math.cos(theta)]
            pub.publish(cmd)
        probe.node.create_subscription(Measurement, '/measurement', push, LOCKSTEP)
        probe.wait_for('the glider moving', lambda: abs(state['v']) > 0.05)
        probe.subscribe(String, '/command_authority', AUTHORITY_QOS)
        r = _detect(probe)
        owners = probe.received['/command_authority']
        probe.wait_for('the authority back', lambda: owners
                       and owners[-1].data == 'position_controller')
    assert r.status == StandstillResult.STATUS_FAILED
    assert 'MAM needs standstill' in r.reason
