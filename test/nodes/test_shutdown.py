"""
A node asked to stop stops (nodes.common.run): SIGINT ends it with code 0; a node that
hangs after SIGINT, in a callback or in its teardown, is cut short with its stack on stderr;
SIGUSR1 shows where a running node is.
CI, 2026-12-18: one of four hand-started nodes outlived its SIGINT by 30 s, and nothing
said which or where; not reproduced in 102 trials since, hence the two diagnostics.
"""

import signal
import subprocess
import sys
import time

from motor_drive.tools.processes import ros_environment, start_node

from conftest import CONFIG

STUCK_TEARDOWN = '''
import time
import rclpy
from rclpy.node import Node
from motor_drive.nodes import common

class Stuck(Node):
    def destroy_node(self):
        time.sleep(3600)

rclpy.init()
common._tear_down(None, [Stuck('stuck')], grace=1.0)
'''


SWALLOWED_SIGINT = '''
import time
from rclpy.node import Node
from motor_drive.nodes import common

class Swallow(Node):
    def __init__(self):
        super().__init__('swallow')
        self.create_timer(0.05, self.block)

    def block(self):
        while True:
            try:        # the print inside: a SIGINT right after it must not end the callback
                print('blocking', flush=True)
                time.sleep(3600)
            except KeyboardInterrupt:
                pass

common.run(Swallow)
'''


def test_a_node_that_never_returns_from_a_callback_still_ends_after_sigint(domain_id):
    """rclpy's own handler shuts the context down; the watchdog thread then gives it 10 s."""
    proc = subprocess.Popen([sys.executable, '-c', SWALLOWED_SIGINT],
                            env=ros_environment(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'blocking'   # blocks until the callback runs
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 1, err
        assert 'in block' in err, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_a_teardown_that_hangs_is_cut_short_with_its_stack(domain_id):
    done = subprocess.run([sys.executable, '-c', STUCK_TEARDOWN], env=ros_environment(domain_id),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    assert 'in destroy_node' in done.stderr, done.stderr


def test_sigusr1_prints_the_stacks_and_sigint_still_stops_the_node(domain_id, tmp_path):
    log = tmp_path / 'ekf_estimator.log'
    with open(log, 'w') as out:
        proc = start_node('motor_drive.nodes.ekf_estimator',
                          ['--params-file', str(CONFIG / 'nodes' / 'sensorless_linear.yaml')],
                          ros_environment(domain_id), stdout=out, stderr=out)
    try:
        deadline = time.monotonic() + 120           # a node starts in seconds on a busy machine
        while 'ready (' not in log.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)
        proc.send_signal(signal.SIGUSR1)
        while 'in run' not in log.read_text():      # the main thread's frame in common.run
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=120) == 0, log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
