"""
The graph as a ROS user meets it (issue 7): started as the launch file starts it, started by
hand from a shell, stopped with Ctrl-C however SIGINT was inherited, a killed launcher, and a
paused node. ``motor_drive_startstop`` runs the same trials 20 times and counts them.
"""

import dataclasses
import os
import signal
import subprocess
import threading
import time
import warnings

import numpy as np
import pytest

from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools import startstop
from motor_drive.tools.bag import read_trace
from motor_drive.tools.processes import ros_environment, stop
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.suite import run_suite

pytestmark = pytest.mark.graph


def test_the_launch_file_arguments_start_the_drive(domain_id, tmp_path):
    """Before: the detector's start-up timer ran on /clock, which waits for the detection."""
    # a short run from near the lower end stop (a short homing move): fast on a loaded machine
    r = startstop.trial_launch(domain_id, tmp_path, ('-p', 'run.duration:=0.02',
                                                     '-p', 'run.x0:=0.01'))
    assert r['ok'], r['why']
    assert r['detected']


def test_the_hsm_launch_params_start_the_drive(domain_id, tmp_path):
    """
    The launch file with the HSM's params file (issue 9 §5): the detector's current pulses
    at power-on, the EKF initialised from them, H1 runs to its end by itself.
    """
    params = startstop.SHIPPED_PARAMS.parent / 'sensorless_hsm.yaml'
    r = startstop.trial_launch(domain_id, tmp_path, ('-p', 'run.duration:=0.01'),
                               params=params)
    assert r['ok'], r['why']
    assert r['detected'], 'no successful standstill_result: the pulses did not run'


def test_a_watcher_that_joins_after_the_run_still_learns_it_finished(domain_id, tmp_path):
    """
    Before: /diagnostics is volatile and a status went out once; a watcher that matched
    after a short run's "finished" waited 900 s for it (CI, 2026-12-16). Every node now
    repeats its status once a second (diagnostic_updater's rate).
    """
    first = startstop.Watcher(domain_id)
    procs = [subprocess.Popen(startstop.launch_arguments(name, startstop.SHIPPED_PARAMS,
                                                         tmp_path, ('-p', 'run.duration:=0.01',
                                                                    '-p', 'run.x0:=0.01')),
                              env=ros_environment(domain_id), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
             for name in startstop.LAUNCH_NODES]
    late = None
    try:
        assert first.spin_until(first.finished, 600.0), first.status
        late = startstop.Watcher(domain_id)           # joins after the run
        # discovery and a heartbeat: no tighter wall-clock bound than the machine gives
        assert late.spin_until(late.finished, 120.0), late.status
    finally:
        first.close()
        if late is not None:
            late.close()
        stop(procs)


def test_hand_started_nodes_start_and_stop_on_sigint(domain_id, tmp_path):
    """Four background jobs of a non-interactive shell (SIGINT inherited ignored)."""
    r = startstop.trial_shell(domain_id, tmp_path, {'duration': 0.02, 'x0': 0.01})
    assert r['ok'], r['why']
    for name in r['cut_short']:         # it stopped, but only by its watchdog: say where
        warnings.warn(f'{name} hung after SIGINT:\n' + (tmp_path / f'{name}.log').read_text())


def test_ctrl_c_stops_the_suite_with_sigint_inherited_ignored(domain_id, tmp_path):
    """Before: the suite ignored SIGINT, hung, and its nodes ran on as orphans."""
    r = startstop.trial_ctrl_c(domain_id, tmp_path, inherited_ignored=True)
    assert r['ok'], r['why']
    assert r['messages'] > 1000


def test_a_killed_suite_leaves_no_node_running(domain_id, tmp_path):
    out = tmp_path / 'run'
    suite = subprocess.Popen(
        [startstop.executable('motor_drive_suite'), 'l_e2', '--out', str(out), '--domain-id',
         str(domain_id), '--duration', '20', '--no-plot'], env=ros_environment(domain_id),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while len(startstop.children(suite.pid)) < 3 and time.monotonic() < deadline:
        time.sleep(0.1)
    nodes = startstop.children(suite.pid)
    assert len(nodes) == 3, 'the suite did not start its nodes'
    os.kill(suite.pid, signal.SIGKILL)
    suite.wait()
    assert not startstop.wait_gone(nodes, 60.0), 'a node outlived its killed launcher'


def test_a_paused_estimator_leaves_the_trajectory_unchanged(domain_id, tmp_path):
    """
    SIGSTOP the estimator for 10 s mid-run, then SIGCONT: lock-step waits, nothing trips,
    and the run equals the in-process one to 1e-12 (before: the controller tripped after
    its 2 s estimate timeout).
    """
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': 0.2}})
    paused = {}

    def pause_estimator() -> None:
        log = tmp_path / 'inverter_sim.log'
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if log.exists() and 'running' in log.read_text():
                break
            time.sleep(0.05)
        found = subprocess.run(['pgrep', '-f', f'motor_drive.nodes.ekf_estimator.*{tmp_path}'],
                               capture_output=True, text=True).stdout.split()
        if found:
            pid = int(found[0])
            os.kill(pid, signal.SIGSTOP)
            paused['at'] = time.monotonic()
            time.sleep(10.0)
            os.kill(pid, signal.SIGCONT)
    thread = threading.Thread(target=pause_estimator)
    thread.start()
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, make_plot=False)
    thread.join()
    assert 'at' in paused, 'the estimator was never paused'
    assert summary['completed'], summary['stop_reason']
    waits = [m for n, m in _diagnostics(tmp_path / 'bag') if n.endswith('position_controller')
             and m.startswith('waiting') and 'estimator_state' in m]
    assert waits, 'the controller never waited: the pause was not mid-run'
    graph = read_trace(tmp_path / 'bag')
    local = run_in_process(dataclasses.replace(cfg))
    for name in ('x_true', 'x_hat', 'u_ab'):
        np.testing.assert_allclose(graph[name], local[name], rtol=0, atol=1e-12, err_msg=name)


def _diagnostics(bag) -> list:
    """(node, message) of every status recorded on /diagnostics."""
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/diagnostics']
        return [(st.name, st.message) for c, _t, raw in reader.messages(connections=conns)
                for st in reader.deserialize(raw, c.msgtype).status]


@pytest.mark.long(rank=0)       # 1.5-7 min: as many 10 s pauses as the loop needs
def test_a_paused_recorder_loses_no_sample(domain_id, tmp_path):
    """
    Before: a recorder starved on a busy machine lost 4 of 11,250 samples of /dq_currents
    (the writers' keep-all histories filled, and they gave up after 5 s). Starve the
    suite's process, the recorder, as the load did: SIGSTOP for 10 s (inside DDS's 20 s
    participant lease), SIGCONT for 0.3 s, again, until the loop's writers report waiting
    for it (a slow loop needs several rounds to fill a history): the bag holds every sample.
    """
    out = tmp_path / 'run'
    suite = subprocess.Popen(
        [startstop.executable('motor_drive_suite'), 'l_e2', '--out', str(out), '--domain-id',
         str(domain_id), '--duration', '1.6', '--no-plot'], env=ros_environment(domain_id),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    logs = [out / f'{name}.log' for name in ('inverter_sim', 'ekf_estimator',
                                             'position_controller')]

    def logged(text):
        return any(log.exists() and text in log.read_text() for log in logs)
    try:
        mcap = out / 'bag' / 'bag.mcap'
        assert _wait(lambda: mcap.exists() and mcap.stat().st_size > 2e5, 120), \
            'the suite never recorded samples'
        waited, rounds = False, 0
        while not waited and rounds < 60 and suite.poll() is None:
            os.kill(suite.pid, signal.SIGSTOP)
            waited = _wait(lambda: logged('waits for a slow reader'), 10)
            os.kill(suite.pid, signal.SIGCONT)
            rounds += 1
            time.sleep(0.3)
        assert suite.wait(timeout=600) == 0
    finally:
        if suite.poll() is None:
            os.killpg(suite.pid, signal.SIGKILL)
    assert waited, 'the writers never waited for the paused recorder'
    graph = read_trace(out / 'bag')
    assert graph.n == round(1.6 / 80e-6) and list(graph.ks) == list(range(graph.n))


def _wait(done, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        time.sleep(0.05)
    return done()
