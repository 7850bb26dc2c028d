"""
The robot-stack side of issue 11 as processes: can_bridge (a lifecycle node started with
the shipped params file) talks slcan over a socat pty pair to motor_drive_can_device (the
simulated drive as a CiA 402 device); the test plays the robot stack (lifecycle
transitions, joint_commands, Trigger services).
"""

import math
import os
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from motor_drive.tools.can_demo import can_chain, run_demo
from motor_drive.tools.robot_stack import RobotStack

pytestmark = pytest.mark.graph


def _trigger(robot, name: str):
    client = robot.node.create_client(Trigger, f'/can_bridge/{name}')
    robot.spin_until(client.service_is_ready, f'~/{name}')
    future = client.call_async(Trigger.Request())
    robot.spin_until(future.done, f'the answer of ~/{name}')
    return future.result()


def _state(robot):
    return robot.latest.get('/can_bridge/drive_state')


def _wait_state(robot, predicate, what: str):
    robot.spin_until(lambda: _state(robot) is not None and predicate(_state(robot)), what)
    return _state(robot)


def _diagnostics(robot, level) -> str:
    d = robot.latest.get('/diagnostics')
    return ' '.join(s.message for s in d.status if s.level == level) if d else ''


def test_a_trapezoid_on_joint_commands_reaches_the_drive_and_tracks_as_direct(tmp_path,
                                                                               domain_id):
    """
    The README's command: joint_commands -> bridge -> CAN -> device -> simulated drive. How
    late the commands come depends on the machine's load; what must not depend on it: the
    drive does what it is told, and what it is told is the trapezoid.
    """
    a_max = 50.0
    s = run_demo(tmp_path, 'z_sinusoid', domain_id, a_max=a_max, progress=False)
    bus, via, targets = s['bus'], s['through_the_bridge'], s['targets']
    assert bus['all_answered'] and bus['cycles'] >= 600
    # cycle for cycle, to the increment, the drive did what the in-process drive does with
    # the targets and enable states that crossed the bus: nothing added, lost or reordered
    assert s['replayed'] == {'cycles': bus['cycles'], 'max_difference_counts': 0}
    # and those targets are the trapezoid: commands stamped with when they were computed are
    # extrapolated along the secant of the last two; one that got tau old before the next
    # replaced it (tau >= the 10 ms command period h) is off by at most
    # a_max tau (tau + h) / 2 <= a_max tau^2 (Taylor, |r''| <= a_max), however late it came;
    # plus the increment the target is rounded to
    # (tau has no upper bound here: it is the machine's load, 0.101 s once with both cores
    # busy and a second suite beside; the bound below is stated in it)
    tau = targets['command_age_max_ms'] * 1e-3
    assert 10e-3 <= tau                        # at least the command period
    assert math.radians(targets['max_deviation_deg']) <= a_max * tau ** 2 + 2 * math.pi / 40000
    # at rest at the end, within the drive's own hunting (Zhou Table 5.1: tenths of a deg)
    assert via['final_deg'] < 0.1 and s['direct']['final_deg'] < 0.1
    assert (tmp_path / 'bag' / 'metadata.yaml').exists() and (tmp_path / 'can.blf').exists()
    # both ends stopped before the bus between them: the device shut down, not cut off
    # (stopped together, socat went first and its read failed in python-can's thread)
    device_log = (tmp_path / 'can_device.log').read_text()
    assert 'Traceback' not in device_log and 'stopped after' in device_log, device_log


def test_the_lifecycle_gates_the_output_and_bad_commands_are_refused(tmp_path, domain_id):
    with can_chain(tmp_path, 'z_sinusoid', domain_id) as procs, \
            RobotStack(domain_id, None, procs) as robot:
        r = _trigger(robot, 'enable')
        assert not r.success and 'not configured' in r.message
        robot.transition('configure')              # the bus is up, the output off
        s = _wait_state(robot, lambda s: s.state == 'SWITCH ON DISABLED', 'configured')
        assert not s.following
        robot.wait_joint_state()                   # states readable while inactive
        r = _trigger(robot, 'enable')
        assert not r.success and 'inactive' in r.message
        robot.transition('activate')
        s = _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled')
        assert s.following and s.mode == 'cyclic_position'
        # a second commander: another joint (ignored), then NaN for ours (refused, named)
        other = robot.node.create_publisher(JointState, '/joint_commands', 1)
        # matched to the bridge first (a volatile message sent before is lost; it was once)
        robot.spin_until(lambda: other.get_subscription_count() >= 1, 'the second commander')

        def refused():
            other.publish(JointState(name=['elbow'], position=[3.0]))
            other.publish(JointState(name=['joint1'], position=[float('nan')]))
            return 'not finite' in _diagnostics(robot, DiagnosticStatus.WARN)
        robot.spin_until(refused, 'the refusal of the NaN command')
        assert 'joint_commands for joint1: not finite (nan, None)' in \
            _diagnostics(robot, DiagnosticStatus.WARN)
        assert _state(robot).state == 'OPERATION ENABLED'
        assert _trigger(robot, 'halt').success
        s = _wait_state(robot, lambda s: not s.following, 'halted')
        assert 'halted' in s.reason and s.state == 'OPERATION ENABLED'
        robot.transition('deactivate')
        s = _wait_state(robot, lambda s: s.state == 'SWITCH ON DISABLED', 'disabled')
        robot.transition('cleanup')


def test_a_paused_host_faults_the_drive_and_recover_brings_it_back(tmp_path, domain_id):
    """
    SIGSTOP the bridge for 3 s: its heartbeat stops, the drive (watching it with 1 s,
    0x1016) faults with EMCY 8130h; on SIGCONT the bridge reports the fault and refuses
    ~/enable until ~/recover.
    """
    with can_chain(tmp_path, 'z_sinusoid', domain_id) as procs, \
            RobotStack(domain_id, None, procs) as robot:
        robot.transition('configure')
        robot.transition('activate')
        _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled')
        bridge = procs[2]
        os.kill(bridge.pid, signal.SIGSTOP)
        time.sleep(3.0)
        os.kill(bridge.pid, signal.SIGCONT)
        s = _wait_state(robot, lambda s: s.state == 'FAULT', 'the drive fault')
        assert s.error_code == 0x8130 and 'EMCY 8130h heartbeat' in s.reason
        r = _trigger(robot, 'enable')
        assert not r.success and 'call ~/recover first' in r.message
        r = _trigger(robot, 'recover')
        assert r.success, r.message
        _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled again')


def test_a_paused_drive_does_not_blame_the_host(tmp_path, domain_id):
    """
    A busy soak (5e809a9) faulted the drive with EMCY 8130h although the host's log shows
    its heartbeat every 50 ms: the drive's process had stalled 1.3 s, and its watch looked
    before it had read the beats queued on the bus. SIGSTOP the drive's process for 2 s
    (its watch: 1 s; the host's patience raised to 10 s so that only the drive can judge):
    after SIGCONT it reads the beats and stays enabled.
    """
    with can_chain(tmp_path, 'z_sinusoid', domain_id,
                   bridge_args=('-p', 'host.drive_timeout:=10.0')) as procs, \
            RobotStack(domain_id, None, procs) as robot:
        robot.transition('configure')
        robot.transition('activate')
        _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled')
        os.kill(procs[1].pid, signal.SIGSTOP)
        time.sleep(2.0)
        os.kill(procs[1].pid, signal.SIGCONT)
        # 300 bus cycles on: the drive's watch has looked many times (it faulted 0.1 s after
        # the stall), and a faulted drive would still report, but never as enabled
        seen = len(robot.joint_log)
        robot.spin_until(lambda: len(robot.joint_log) >= seen + 300, '300 bus cycles')
        assert _state(robot).state == 'OPERATION ENABLED'


def test_a_killed_drive_is_reported_and_the_bridge_lives_on(tmp_path, domain_id):
    with can_chain(tmp_path, 'z_sinusoid', domain_id) as procs, \
            RobotStack(domain_id, None, procs[::2]) as robot:
        robot.transition('configure')
        robot.transition('activate')
        _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled')
        procs[1].kill()                            # the drive's process dies
        s = _wait_state(robot, lambda s: 'drive 5' in s.reason, 'the lost drive reported')
        assert 'output off' in s.reason
        robot.spin_until(lambda: 'drive 5' in _diagnostics(robot, DiagnosticStatus.ERROR),
                         'the ERROR diagnostic')
        assert procs[2].poll() is None


def test_two_axes_run_side_by_side_under_their_namespaces(tmp_path, domain_id):
    """Two bridges, two drives, one graph: a command to one axis moves that axis only."""
    def args(ns, joint):
        return ('-r', f'__ns:=/{ns}', '-p', f'bridge.joint:={joint}',
                '-p', 'node.publish_clock:=false')      # one /clock per graph at most
    with can_chain(tmp_path / 'a', 'z_sinusoid', domain_id, args('axis1', 'joint_a')) as pa, \
            can_chain(tmp_path / 'b', 'z_sinusoid', domain_id, args('axis2', 'joint_b')) as pb, \
            RobotStack(domain_id, None, pa + pb, namespace='/axis1', joint='joint_a') as a, \
            RobotStack(domain_id, None, pa + pb, namespace='/axis2', joint='joint_b') as b:
        for robot in (a, b):
            robot.transition('configure')
            robot.transition('activate')
        xa, xb = a.wait_joint_state().position[0], b.wait_joint_state().position[0]
        assert a.latest['/joint_states'].name == ['joint_a']
        a.pub.publish(JointState(name=['joint_b'], position=[xb + 1.0]))   # not axis1's joint

        def moved():
            a.command(xa + 0.5)
            b.executor.spin_once(timeout_sec=0.01)
            return abs(a.latest['/joint_states'].position[0] - (xa + 0.5)) < 0.01
        a.spin_until(moved, 'axis1 at its target')
        assert abs(b.latest['/joint_states'].position[0] - xb) < 0.01     # axis2 stayed
        assert _state(b).following and _state(b).joint == 'joint_b'


def test_ctrl_c_on_the_bridge_switches_the_drive_off_first(tmp_path, domain_id):
    """SIGINT to an active bridge: the drive ends SWITCH ON DISABLED, not faulted later."""
    with can_chain(tmp_path, 'z_sinusoid', domain_id) as procs, \
            RobotStack(domain_id, None, procs) as robot:
        robot.transition('configure')
        robot.transition('activate')
        _wait_state(robot, lambda s: s.state == 'OPERATION ENABLED', 'enabled')
        bridge, device = procs[2], procs[1]
        os.killpg(bridge.pid, signal.SIGINT)
        assert bridge.wait(timeout=60) == 0
        time.sleep(2.0)                  # past the drive's 1 s watch of the host's heartbeat
        os.killpg(device.pid, signal.SIGINT)
        device.wait(timeout=60)
    log = (tmp_path / 'can_device.log').read_text()
    assert 'in SWITCH ON DISABLED' in log, log
