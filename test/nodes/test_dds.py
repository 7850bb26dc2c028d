"""
The suite's DDS defaults (motor_drive.nodes.dds): user data over UDP loopback, never through
Fast DDS's shared-memory ports, whose watchdog disowns a paused reader (issue 7).
"""

import time

from motor_drive.tools.processes import ros_environment, start_node, stop

from conftest import CONFIG


def _shared_memory_ports(env, tmp_path) -> list:
    """The Fast DDS shared-memory ports a started ekf_estimator has mapped, once it is ready."""
    log = tmp_path / 'ekf_estimator.log'
    with open(log, 'w') as out:
        proc = start_node('motor_drive.nodes.ekf_estimator',
                          ['--params-file', str(CONFIG / 'nodes' / 'sensorless_linear.yaml')],
                          env, stdout=out, stderr=out)
    try:
        deadline = time.monotonic() + 120           # a node starts in seconds on a busy machine
        while 'ready (' not in log.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)
        with open(f'/proc/{proc.pid}/maps') as maps:
            return sorted({line.split()[-1] for line in maps if 'fastdds_port' in line})
    finally:
        stop([proc])


def test_a_node_maps_no_shared_memory_port_by_default(domain_id, tmp_path):
    """As `ros2 run` starts it: only the discovery range and domain id in its environment."""
    env = ros_environment(domain_id)
    env.pop('FASTDDS_DEFAULT_PROFILES_FILE')
    assert _shared_memory_ports(env, tmp_path) == []


def test_a_profile_of_the_users_own_is_kept(domain_id, tmp_path):
    """The control: a user's profile without the UDP locator list brings shared memory back."""
    own = tmp_path / 'own.xml'
    own.write_text('<?xml version="1.0"?><dds xmlns="http://www.eprosima.com"><profiles/></dds>')
    env = ros_environment(domain_id)
    env['FASTDDS_DEFAULT_PROFILES_FILE'] = str(own)
    assert _shared_memory_ports(env, tmp_path) != []
