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
from motor_drive.tools.suite import ros_environment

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
            'reference.positions:=[0.05, 0.05]', '-p', 'node.estimate_timeout:=1.0')
    procs = [start_node('ekf_estimator', domain_id, *args),
             start_node('position_controller', domain_id, *args)]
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


def test_silent_estimator_times_out_to_a_safe_command(domain_id):
    ctl = start_node('position_controller', domain_id, '-p', 'node.estimate_timeout:=0.5')
    probe = Probe(domain_id)
    try:
        probe.subscribe(VoltageCommand, '/voltage_command', LOCKSTEP)
        pub = probe.publisher(Measurement, '/measurement', LOCKSTEP)
        probe.wait_for('controller subscribed', lambda: pub.get_subscription_count() >= 1)
        probe.wait_for('controller publishes commands',
                       lambda: probe.node.count_publishers('/voltage_command') >= 1)
        m = _measurement(0)
        pub.publish(m)
        probe.wait_for('a command for k=0', lambda: _command(probe, 0) is not None,
                       resend=(pub, m))
        cmd = _command(probe, 0)
        assert not cmd.enabled and 'no estimator_state for sample 0' in cmd.fault
    finally:
        probe.close()
        stop(ctl)


def test_inverter_without_commands_cuts_its_output(domain_id):
    inv = start_node('inverter_sim', domain_id, '-p', 'node.min_subscribers:=1', '-p',
                     'node.command_timeout:=0.6')
    probe = Probe(domain_id)
    try:
        probe.subscribe(Measurement, '/measurement', LOCKSTEP)
        probe.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        probe.publisher(VoltageCommand, '/voltage_command', LOCKSTEP)   # and never publish
        probe.wait_for('the ERROR diagnostic of the missing command',
                       lambda: 'no voltage_command for sample 0' in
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
    try:
        text, _ = suite.communicate(timeout=60)
    finally:
        if suite.poll() is None:
            os.killpg(suite.pid, signal.SIGKILL)
            suite.communicate()
    return text


def test_killed_node_stops_the_run_and_keeps_the_bag(domain_id, tmp_path):
    """kill -9 of the estimator mid-run: the suite names it, stops, and the bag reads."""
    out = tmp_path / 'run'
    suite = _start_long_suite(out, domain_id)
    pgrep = subprocess.run(['pgrep', '-f', f'motor_drive.nodes.ekf_estimator.*{out}'],
                           capture_output=True, text=True)
    os.kill(int(pgrep.stdout.split()[0]), signal.SIGKILL)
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
