"""The start-up sequence in the graph: MAM detection -> EKF init -> control (issue 3)."""

import numpy as np
import pytest
from motor_drive_msgs.msg import StandstillResult
from motor_drive_msgs.srv import Detect

from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools.bag import read_trace
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.suite import run_suite

from graph_helpers import Probe, start_node, stop

pytestmark = pytest.mark.graph


def test_start_up_through_the_graph_equals_in_process(tmp_path, domain_id):
    cfg = load_scenario(resolve_scenario('l_e2_startup'), {'run': {'duration': 0.05}})
    summary = run_suite(cfg, tmp_path, domain_id=domain_id, progress=False, timeout=60,
                        make_plot=False)
    assert summary['completed'], summary['stop_reason']
    local = run_in_process(cfg)
    assert summary['startup']['ok']
    assert summary['startup']['position_m'] == local.startup.position
    graph = read_trace(tmp_path / 'bag')
    np.testing.assert_allclose(graph['x_hat'], local['x_hat'], rtol=0, atol=1e-12)


def _detect(probe):
    client = probe.node.create_client(Detect, '/standstill_detector/detect')
    probe.wait_for('the detect service', client.service_is_ready)
    future = client.call_async(Detect.Request(method='mam'))
    probe.wait_for('the detection result', future.done, timeout=30)
    return future.result().result


def test_front_end_that_never_answers_fails_the_detection(domain_id):
    inv = start_node('inverter_sim', domain_id, '-p', 'node.mam_front_end:=false',
                     '-p', 'node.autostart:=false')
    det = start_node('standstill_detector', domain_id, '-p', 'node.measurement_timeout:=0.5')
    probe = Probe(domain_id)
    try:
        r = _detect(probe)
        assert r.status == StandstillResult.STATUS_FAILED
        assert 'inverter_sim/mam_measure not available' in r.reason
    finally:
        probe.close()
        stop(inv, det)


def test_detection_succeeds_with_the_front_end(domain_id):
    inv = start_node('inverter_sim', domain_id, '-p', 'node.autostart:=false',
                     '-p', 'run.x0:=0.0731')
    det = start_node('standstill_detector', domain_id)
    probe = Probe(domain_id)
    try:
        r = _detect(probe)
        assert r.status == StandstillResult.STATUS_SUCCEEDED, r.reason
        err = (2 * np.pi * (r.position - 0.0731) / 0.032 + np.pi) % (2 * np.pi) - np.pi
        assert abs(np.degrees(err)) < 10.0 and r.measurements == 6
    finally:
        probe.close()
        stop(inv, det)


def test_missing_table_stops_the_detector_with_its_name(domain_id):
    p = start_node('standstill_detector', domain_id, '-p', 'startup.table:=nope.csv')
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 2 and 'nope.csv: MAM reference table not found' in out
