"""
Bad input and faults in the graph (DESIGN.md §7): each is named, the output goes safe.

The probe node plays the inverter (or the controller) so the test controls every message.
"""

import json
import os
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from motor_drive_msgs.msg import EstimatorState, Measurement, VoltageCommand
from motor_drive_msgs.srv import ResetEstimator
import pytest
from rosbags.rosbag2 import Reader
from std_srvs.srv import Trigger

from motor_drive.nodes.qos import LOCKSTEP, STATUS
from motor_drive.tools.processes import ros_environment

from graph_helpers import Probe, start_node, stop

pytestmark = pytest.mark.graph


def _measurement(k: int, i_abc=(0.0, 0.0, 0.0)) -> Measurement:
    m = Measurement()
    m.k, m.t = k, k * 80e-6
    m.i_abc = [float(v) for v in i_abc]
    m.i_ab = [m.i_abc[0], (m.i_abc[1] - m.i_abc[2]) / 3 ** 0.5]
    m.u_dc = 80.0
    m.output_enabled = True
    return m


def _diag_text(probe, level) -> str:
    return ' | '.join(s.message for arr in probe.received['/diagnostics'] for s in arr.status
                      if s.level == level)


@pytest.fixture
def estimator_and_controller(domain_id):
    args = ('-p', 'run.x0:=0.05', '-p', 'reference.kind:=step', '-p',
            'reference.positions:=[0.05, 0.05]')
    procs = [start_node('ekf_estimator', domain_id, *args),
             start_node('position_controller', domain_id, *args, '-p',
                        'node.estimate_timeout:=1.0')]
    probe = Probe(domain_id)
    try:
        probe.subscribe(EstimatorState, '/estimator_state', LOCKSTEP)
        probe.subscribe(VoltageCommand, '/voltage_command', LOCKSTEP)
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        pub = probe.publisher(Measurement, '/measurement', LOCKSTEP)
        probe.wait_for('both nodes subscribed to measurement',
                       lambda: pub.get_subscription_count() >= 2)
        probe.wait_for('controller matched to the estimator',
                       lambda: probe.node.count_publishers('/estimator_state') >= 1
                       and probe.node.count_subscribers('/estimator_state') >= 2)
        yield probe, pub
    finally:
        probe.close()
        stop(*procs)


def _command(probe, k):
    cmds = [c for c in probe.received['/voltage_command'] if c.k == k]
    return cmds[-1] if cmds else None


def _run_samples(probe, pub, ks) -> None:
    """Play the inverter for samples ks: publish each and wait for its command."""
    for k in ks:
        m = _measurement(k)
        pub.publish(m)
        probe.wait_for(f'voltage_command k={k}', lambda k=k: _command(probe, k) is not None,
                       resend=(pub, m))


def test_nan_measurement_disables_the_output(estimator_and_controller):
    probe, pub = estimator_and_controller
    _run_samples(probe, pub, range(5))
    assert _command(probe, 4).enabled
    pub.publish(_measurement(5, (0.1, float('nan'), 0.0)))
    probe.wait_for('estimator_state k=5 marked lost',
                   lambda: any(e.k == 5 and e.status == EstimatorState.STATUS_LOST
                               for e in probe.received['/estimator_state']))
    probe.wait_for('command k=5', lambda: _command(probe, 5) is not None)
    cmd = _command(probe, 5)
    assert not cmd.enabled and list(cmd.u_ab) == [0.0, 0.0]
    assert 'i_abc[1] is nan' in cmd.fault
    probe.wait_for('an ERROR diagnostic naming the field',
                   lambda: 'i_abc[1] is nan' in _diag_text(probe, DiagnosticStatus.ERROR))
    pub.publish(_measurement(6))                     # a good sample does not re-enable
    probe.wait_for('command k=6', lambda: _command(probe, 6) is not None)
    assert not _command(probe, 6).enabled


def test_skipped_and_stale_samples_are_detected(estimator_and_controller):
    probe, pub = estimator_and_controller
    _run_samples(probe, pub, range(3))
    pub.publish(_measurement(6))                     # 3..5 never sent
    probe.wait_for('estimator_state k=6 lost with the gap named',
                   lambda: any(e.k == 6 and 'skipped samples 3..5' in e.fault
                               for e in probe.received['/estimator_state']))
    probe.wait_for('command k=6', lambda: _command(probe, 6) is not None)
    assert not _command(probe, 6).enabled
    pub.publish(_measurement(2))                     # older than the last one: stale
    probe.wait_for('a WARN diagnostic about the stale sample',
                   lambda: 'stale measurement k=2' in _diag_text(probe, DiagnosticStatus.WARN))
    # reset + clear: the drive can be re-enabled explicitly, never silently
    for srv, cls, req in (('/ekf_estimator/reset', ResetEstimator,
                           ResetEstimator.Request(position=0.05)),
                          ('/position_controller/clear_fault', Trigger, Trigger.Request())):
        client = probe.node.create_client(cls, srv)
        probe.wait_for(f'service {srv}', lambda c=client: c.service_is_ready())
        future = client.call_async(req)
        probe.wait_for(f'{srv} answered', future.done)
        assert future.result().success
    pub.publish(_measurement(7))
    probe.wait_for('command k=7', lambda: _command(probe, 7) is not None)
    assert _command(probe, 7).enabled


def test_a_slow_estimator_is_waited_for_and_a_dead_one_trips(domain_id):
    """
    Lock-step: an estimate that is late is waited for and reported, never answered by a
    wall-clock trip (before: disabled after 2 s); an estimator that died (kill -9; found
    when DDS drops its participant) ends the wait with a named fault and a safe command.
    """
    ctl = start_node('position_controller', domain_id, '-p', 'node.estimate_timeout:=0.5')
    est = start_node('ekf_estimator', domain_id)
    probe = Probe(domain_id)
    try:
        probe.subscribe(VoltageCommand, '/voltage_command', LOCKSTEP)
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        pub = probe.publisher(Measurement, '/measurement', LOCKSTEP)
        probe.wait_for('both subscribed', lambda: pub.get_subscription_count() >= 2)
        probe.wait_for('the controller sees the estimator',
                       lambda: probe.node.count_subscribers('/estimator_state') >= 1
                       and probe.node.count_publishers('/voltage_command') >= 1)
        _run_samples(probe, pub, range(3))
        assert _command(probe, 2).enabled
        os.kill(est.pid, signal.SIGSTOP)             # slow: no estimate for sample 3
        m = _measurement(3)
        pub.publish(m)
        probe.wait_for('the controller reporting the wait', lambda: 'for estimator_state k=3'
                       in _diag_text(probe, DiagnosticStatus.WARN), resend=(pub, m))
        assert _command(probe, 3) is None            # it waits: no trip, no command
        os.kill(est.pid, signal.SIGCONT)
        probe.wait_for('command k=3', lambda: _command(probe, 3) is not None, resend=(pub, m))
        assert _command(probe, 3).enabled
        os.kill(est.pid, signal.SIGKILL)             # dead: DDS drops it within its lease
        m = _measurement(4)
        pub.publish(m)
        probe.wait_for('command k=4', lambda: _command(probe, 4) is not None, timeout=120,
                       resend=(pub, m))
        cmd = _command(probe, 4)
        assert not cmd.enabled and 'ekf_estimator gone' in cmd.fault
    finally:
        probe.close()
        stop(ctl, est)


def test_inverter_waits_for_a_slow_holder_and_cuts_a_gone_one(domain_id):
    """Lock-step: no wall-clock cut while the holder is there; cut once it has gone."""
    inv = start_node('inverter_sim', domain_id, '-p', 'node.min_subscribers:=1', '-p',
                     'node.command_timeout:=0.6')
    probe = Probe(domain_id, 'position_controller')      # the holder, by its node name
    try:
        probe.subscribe(Measurement, '/measurement', LOCKSTEP)
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        pub = probe.publisher(VoltageCommand, '/voltage_command', LOCKSTEP)   # silent
        probe.wait_for('the wait reported', lambda: 'waiting' in _diag_text(
            probe, DiagnosticStatus.WARN))
        assert not _diag_text(probe, DiagnosticStatus.ERROR)
        probe.node.destroy_publisher(pub)                # the holder stops publishing
        probe.wait_for('the ERROR diagnostic of the gone holder',
                       lambda: 'publishes no voltage_command any more' in
                       _diag_text(probe, DiagnosticStatus.ERROR))
        ks = [m.k for m in probe.received['/measurement']]
        assert ks and set(ks) == {0}                 # waits (re-sending k=0), never advances
    finally:
        probe.close()
        stop(inv)


def test_invalid_parameter_stops_the_node_with_its_name(domain_id):
    p = start_node('ekf_estimator', domain_id, '-p', 'ekf.R2:=[-1.0, 1.0]')
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 2
    assert 'ekf.R2' in out and '-1.0' in out


def test_a_domain_id_beyond_fast_dds_ports_is_refused_before_anything_starts(tmp_path):
    """Fast DDS's ports are 7400 + 250 id + ...: 233 is past 65535, and it only logs that."""
    p = subprocess.run([sys.executable, '-m', 'motor_drive.tools.suite', 'l_e2', '--out',
                        str(tmp_path / 'run'), '--domain-id', '233'],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "ROS_DOMAIN_ID must be within 0..232, got '233'" in p.stderr
    assert not (tmp_path / 'run').exists()


def test_a_node_in_a_domain_beyond_fast_dds_ports_names_it_and_ends(domain_id):
    env = {**ros_environment(domain_id), 'ROS_DOMAIN_ID': '1210'}
    p = subprocess.run([sys.executable, '-m', 'motor_drive.nodes.ekf_estimator'],
                       env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "EkfEstimatorNode: ROS_DOMAIN_ID must be within 0..232, got '1210'" in p.stderr


def test_malformed_params_file_is_refused(domain_id, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    motor: {R: [1, \n')
    p = start_node('inverter_sim', domain_id, '--params-file', str(bad))
    out, _ = p.communicate(timeout=30)
    assert p.returncode != 0
    assert 'bad.yaml' in out


def _start_long_suite(out, domain_id):
    """Start a 20 s L-E2 suite run; return it once its loop has recorded a few samples."""
    suite = subprocess.Popen(
        [sys.executable, '-m', 'motor_drive.tools.suite', 'l_e2', '--out', str(out),
         '--domain-id', str(domain_id), '--duration', '20', '--no-plot'],
        env=ros_environment(domain_id), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, start_new_session=True)
    log = out / 'inverter_sim.log'
    mcap = out / 'bag' / 'bag.mcap'
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if log.exists() and 'running' in log.read_text() and mcap.exists() \
                and mcap.stat().st_size > 2e5:
            return suite
        time.sleep(0.1)
    os.killpg(suite.pid, signal.SIGKILL)
    raise AssertionError('the suite never started recording samples')


def _finish(suite) -> str:
    """Return the suite's output once it ended; a suite still running after 60 s fails."""
    try:
        text, _ = suite.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.kill(suite.pid, signal.SIGUSR1)          # its threads' stacks, into the failure
        time.sleep(1.0)
        os.killpg(suite.pid, signal.SIGKILL)
        text, _ = suite.communicate()
        raise AssertionError(f'the suite did not end within 60 s:\n{text[-6000:]}')
    return text


def test_killed_node_stops_the_run_and_keeps_the_bag(domain_id, tmp_path):
    """
    kill -9 of the estimator mid-run while the recorder lags behind the loop: the suite
    names it, stops, and the bag reads. (CI, stop 32: the recorder waited for the dead
    writer's last samples until the test gave up.)
    """
    out = tmp_path / 'run'
    suite = _start_long_suite(out, domain_id)
    pgrep = subprocess.run(['pgrep', '-f', f'motor_drive.nodes.ekf_estimator.*{out}'],
                           capture_output=True, text=True)
    estimator = int(pgrep.stdout.split()[0])
    os.kill(suite.pid, signal.SIGSTOP)       # the recorder falls behind, as a starved one does
    time.sleep(5.0)
    os.kill(estimator, signal.SIGKILL)
    os.kill(suite.pid, signal.SIGCONT)
    text = _finish(suite)
    assert suite.returncode == 1
    assert 'node ekf_estimator exited with code -9' in text
    summary = json.loads((out / 'summary.json').read_text())
    assert not summary['completed']
    with Reader(out / 'bag') as reader:                # closed properly: metadata is there
        assert reader.message_count > 100


def test_ctrl_c_stops_every_node_and_keeps_the_bag(domain_id, tmp_path):
    out = tmp_path / 'run'
    suite = _start_long_suite(out, domain_id)
    os.killpg(suite.pid, signal.SIGINT)
    text = _finish(suite)
    assert suite.returncode == 1 and 'interrupted at sample' in text
    left = subprocess.run(['pgrep', '-f', f'motor_drive.nodes.*{out}'], capture_output=True)
    assert left.returncode == 1, 'a node process outlived the suite'
    with Reader(out / 'bag') as reader:
        assert reader.message_count > 100


def test_a_late_standstill_result_is_waited_for(domain_id):
    """
    Hand start (issue 7, item 2): the loop's first sample reaches the estimator before the
    latched standstill_result (2.4-2.7 s late in the slow discovery mode). Before: the
    sample was dropped silently and the controller tripped after 2 s. Now the estimator
    says what it waits for, and the drive starts once the result is there.
    """
    from motor_drive_msgs.msg import StandstillResult
    from motor_drive.nodes.qos import RESULT_QOS
    args = ('-p', 'run.x0:=0.05', '-p', 'reference.kind:=step', '-p',
            'reference.positions:=[0.05, 0.05]')
    procs = [start_node('ekf_estimator', domain_id, *args, '-p',
                        'node.require_standstill:=true'),
             start_node('position_controller', domain_id, *args)]
    probe = Probe(domain_id)
    try:
        probe.subscribe(VoltageCommand, '/voltage_command', LOCKSTEP)
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        pub = probe.publisher(Measurement, '/measurement', LOCKSTEP)
        result = probe.publisher(StandstillResult, '/standstill_result', RESULT_QOS)
        probe.wait_for('both subscribed', lambda: pub.get_subscription_count() >= 2)
        m = _measurement(0)
        pub.publish(m)
        probe.wait_for('the estimator saying why', lambda: 'waiting for standstill_result'
                       in _diag_text(probe, DiagnosticStatus.WARN), resend=(pub, m))
        t0 = time.monotonic()
        probe.wait_for('3 s of waiting', lambda: time.monotonic() - t0 > 3.0, resend=(pub, m))
        assert _command(probe, 0) is None            # no trip while it waits
        # to a matched reader, as the detector publishes (a late joiner can miss it)
        probe.wait_for('the estimator to read standstill_result',
                       lambda: result.get_subscription_count() >= 1, resend=(pub, m))
        result.publish(StandstillResult(status=StandstillResult.STATUS_SUCCEEDED,
                                        method='mam', position=0.05, position_std=1e-3))
        probe.wait_for('command k=0', lambda: _command(probe, 0) is not None, resend=(pub, m))
        assert _command(probe, 0).enabled, _command(probe, 0).fault
    finally:
        probe.close()
        stop(*procs)


@pytest.mark.parametrize('node,key', [('ekf_estimator', 'motor.Rr'),
                                      ('position_controller', 'controller.gain_typo'),
                                      ('inverter_sim', 'nodee.mode')])
def test_unknown_parameter_in_a_params_file_is_refused(domain_id, tmp_path, node, key):
    """Before: ignored silently. Now: exit 2 naming the node and the key."""
    section, name = key.split('.')
    params = tmp_path / 'params.yaml'
    params.write_text(f'/**:\n  ros__parameters:\n    {section}:\n      {name}: 1.0\n')
    p = start_node(node, domain_id, '--params-file', str(params))
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 2, out
    assert f'node {node}: unknown parameter {key}' in out


def test_safety_mode_switches_are_read_only(estimator_and_controller):
    """controller.feedback decides the estimator-status trip: refused at run time."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    probe, _pub = estimator_and_controller
    client = probe.node.create_client(SetParameters, '/position_controller/set_parameters')
    probe.wait_for('the parameter service', client.service_is_ready)
    results = {}
    for name, value in (('controller.feedback', 'encoder'), ('controller.i_max', 3.0)):
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        future = client.call_async(req)
        probe.wait_for(f'set {name}', future.done)
        results[name] = future.result().results[0]
    assert not results['controller.feedback'].successful
    assert 'read-only' in results['controller.feedback'].reason
    assert results['controller.i_max'].successful          # gains stay re-tunable


def test_diagnostics_after_a_fault_are_rate_limited(estimator_and_controller):
    """
    After a fault, a WARN for every stale estimate used to alternate with the ERROR at the
    loop rate (~150 Hz). Changes are still published at once; repeats at most ~2 Hz.
    """
    probe, pub = estimator_and_controller
    est_pub = probe.publisher(EstimatorState, '/estimator_state', LOCKSTEP)
    _run_samples(probe, pub, range(3))
    pub.publish(_measurement(3, (0.1, float('nan'), 0.0)))          # the fault
    probe.wait_for('command k=3', lambda: _command(probe, 3) is not None)
    t0, n0 = time.monotonic(), len(probe.received['/diagnostics'])
    for k in range(4, 204):                         # a stale estimate with every sample
        est_pub.publish(EstimatorState(k=1))
        _run_samples(probe, pub, [k])
    elapsed = time.monotonic() - t0
    mine = [s for arr in probe.received['/diagnostics'][n0:] for s in arr.status
            if s.name.endswith('position_controller')]
    assert len(mine) <= 2.0 * elapsed + 4, ([s.message for s in mine], elapsed)   # 2 Hz


def test_a_linear_only_key_in_an_hsm_params_file_is_refused(domain_id, tmp_path):
    """Issue 9 §5: motor.kind picks the parameter set; the linear motor's mass is not one."""
    params = tmp_path / 'params.yaml'
    params.write_text('/**:\n  ros__parameters:\n    motor:\n      kind: hybrid_stepper\n'
                      '      m: 0.768\n')
    p = start_node('ekf_estimator', domain_id, '--params-file', str(params))
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 2, out
    assert 'node ekf_estimator: unknown parameter motor.m' in out
