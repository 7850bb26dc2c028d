"""Node parameters: descriptors from the config specs, validation on start and on change."""

import rclpy
from rclpy.parameter import Parameter
import pytest
import yaml

from motor_drive.core.scenario import load_scenario
from motor_drive.nodes.ekf_estimator import EkfEstimatorNode
from motor_drive.nodes.position_controller import PositionControllerNode
from motor_drive.tools.scenarios import resolve_scenario
from motor_drive.tools.suite import write_params

from conftest import CONFIG


@pytest.fixture
def context(domain_id):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_descriptors_carry_unit_source_and_range(context):
    node = EkfEstimatorNode(context=context)
    try:
        d = node.describe_parameter('motor.R')
        assert '[ohm]' in d.description and 'Persson Table 6.1' in d.description
        assert d.read_only
        r = d.floating_point_range[0]
        assert (r.from_value, r.to_value) == (0.0, 1e3)
        assert list(node.get_parameter('ekf.R1').value) == [10.0, 10.0, 1e-7, 1e-6, 10.0]
    finally:
        node.destroy_node()


def test_invalid_change_is_rejected_with_the_reason(context):
    node = PositionControllerNode(context=context)
    try:
        # motor data is read-only at run time
        res = node.set_parameters([Parameter('motor.R', value=5.0)])[0]
        assert not res.successful
        # an inconsistent gain set is refused with the validator's text
        res = node.set_parameters([Parameter('controller.i_max', value=1.0)])[0]
        assert not res.successful
        assert 'hold_current = 1.5 A must be <= i_max = 1.0 A' in res.reason
        assert node.controller.cfg.i_max == 4.0
        res = node.set_parameters([Parameter('controller.i_max', value=3.5)])[0]
        assert res.successful and node.controller.cfg.i_max == 3.5
    finally:
        node.destroy_node()


@pytest.mark.parametrize('scenario, shipped', [('l_e2_startup', 'sensorless_linear.yaml'),
                                               ('h1', 'sensorless_hsm.yaml')])
def test_shipped_params_file_is_the_generated_one(tmp_path, scenario, shipped):
    """The launch params files stay in step with their scenarios (linear motor, HSM)."""
    cfg = load_scenario(resolve_scenario(scenario))
    fresh = tmp_path / 'p.yaml'
    write_params(cfg, fresh, autostart=True)
    shipped = CONFIG / 'nodes' / shipped
    assert yaml.safe_load(shipped.read_text()) == yaml.safe_load(fresh.read_text())


def test_launch_params_refuse_a_start_up_that_needs_the_suite(tmp_path):
    """DC alignment runs in the loop before the drive: motor_drive_suite orchestrates it."""
    import dataclasses
    from motor_drive.core.errors import ConfigError
    cfg = load_scenario(resolve_scenario('l_e2_startup'))
    dc = dataclasses.replace(cfg, startup=dataclasses.replace(cfg.startup,
                                                              method='dc_alignment'))
    with pytest.raises(ConfigError, match='dc_alignment is orchestrated by motor_drive_suite'):
        write_params(dc, tmp_path / 'p.yaml', autostart=True)
    write_params(dc, tmp_path / 'p.yaml')       # the suite's own params: accepted
    data = yaml.safe_load((tmp_path / 'p.yaml').read_text())
    assert data['/**/ekf_estimator']['ros__parameters']['node']['require_standstill']
