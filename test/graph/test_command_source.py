"""
Only the holder of the command authority commands the inverter (issue 7, item 4): a second
publisher on voltage_command, whatever source it claims, never steps the plant.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from motor_drive_msgs.msg import Measurement, VoltageCommand
import pytest

from motor_drive.nodes.qos import LOCKSTEP, STATUS

from graph_helpers import Probe, start_node, stop

pytestmark = pytest.mark.graph


def _warnings(probe) -> str:
    return ' | '.join(s.message for arr in probe.received['/diagnostics'] for s in arr.status
                      if s.level == DiagnosticStatus.WARN)


def test_a_foreign_publisher_never_steps_the_plant(domain_id):
    """
    A node named 'intruder' publishes commands stamped as the controller's for the sample
    the inverter waits on (before: applied, or the sample advanced at 0 V and the real
    commands were dropped as stale). The holder's own commands then run the loop.
    """
    inv = start_node('inverter_sim', domain_id, '-p', 'node.min_subscribers:=2')
    holder = Probe(domain_id, 'position_controller')
    intruder = Probe(domain_id, 'intruder')
    try:
        holder.subscribe(Measurement, '/measurement', LOCKSTEP)
        holder.subscribe(DiagnosticArray, '/diagnostics', STATUS)
        intruder.subscribe(Measurement, '/measurement', LOCKSTEP)
        pub = holder.publisher(VoltageCommand, '/voltage_command', LOCKSTEP)
        foreign = intruder.publisher(VoltageCommand, '/voltage_command', LOCKSTEP)
        meas = holder.received['/measurement']
        holder.wait_for('measurement k=0', lambda: meas)
        forged = VoltageCommand(k=0, u_ab=[30.0, 0.0], enabled=True,
                                source='position_controller')
        holder.wait_for('the forged commands reported', lambda: 'node intruder' in
                        _warnings(holder), resend=(foreign, forged))   # every 0.25 s
        for _ in range(20):
            foreign.publish(forged)
        holder.wait_for('20 more forged commands delivered',
                        lambda: intruder.node.count_subscribers('/voltage_command') >= 1)
        assert {m.k for m in meas} == {0}          # the plant did not advance
        assert _warnings(holder).count('node intruder') == 1      # reported once
        for k in range(3):                          # the holder's commands step the plant
            holder.wait_for(f'measurement k={k}', lambda k=k: any(m.k == k for m in meas))
            pub.publish(VoltageCommand(k=k, u_ab=[0.0, 0.0], enabled=True,
                                       source='position_controller'))
        holder.wait_for('measurement k=3', lambda: any(m.k == 3 for m in meas))
        # 30 V for one sample would give 2.4 A (T_s u / L); the holder's 0 V gives noise only
        assert max(abs(m.i_ab[0]) for m in meas if m.k >= 1) < 0.5
        assert all(m.output_enabled for m in meas)
    finally:
        intruder.close()
        holder.close()
        stop(inv)


def test_sros2_enforce_fails_safe_with_these_wheels(domain_id, tmp_path):
    """
    DDS security (SROS2) would let only the suite's enclaves publish commands. The PyPI
    Fast DDS is built without its security plugins: with ROS_SECURITY_STRATEGY=Enforce a
    node refuses to start (it does not run unsecured). If this ever passes the other way,
    the wheels gained security and an opt-in secure mode can be built on them.
    """
    import subprocess
    import sys
    from motor_drive.tools.processes import ros_environment
    enclave = tmp_path / 'keystore' / 'enclaves' / 'drive'
    enclave.mkdir(parents=True)
    for name in ('identity_ca.cert.pem', 'cert.pem', 'key.pem', 'permissions_ca.cert.pem',
                 'governance.p7s', 'permissions.p7s'):
        (enclave / name).write_text('placeholder: never read, the plugins are missing\n')
    env = dict(ros_environment(domain_id), ROS_SECURITY_ENABLE='true',
               ROS_SECURITY_STRATEGY='Enforce', ROS_SECURITY_KEYSTORE=str(tmp_path / 'keystore'),
               ROS_SECURITY_ENCLAVE_OVERRIDE='/drive')
    done = subprocess.run([sys.executable, '-m', 'motor_drive.nodes.inverter_sim'], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode != 0
    assert "doesn't have the security libraries" in done.stdout + done.stderr
