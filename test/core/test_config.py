"""Configuration: strict YAML loading; every bad value is named with its allowed range."""

import math

import pytest

from motor_drive.core.config import from_dict
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import PROFILES, DriveConfig, build_blocks, load_scenario
from motor_drive.tools.scenarios import resolve_scenario, scenario_names


def _write(tmp_path, text):
    p = tmp_path / 'scenario.yaml'
    p.write_text(text)
    return p


def test_every_shipped_scenario_loads():
    for name in scenario_names():
        cfg = load_scenario(resolve_scenario(name))
        # h*: Persson's hybrid stepper (ch. 7), z*: Zhou's; the others the linear motor
        motor = {'h': 'Sonceboz 6600-20', 'z': 'Zhou 2018 HSM (assumed data)'}
        assert cfg.motor.name == motor.get(name[0], 'ETEL ILD 06-030')
        assert cfg.motor.kind == ('linear_pmsm' if name[0] not in motor else 'hybrid_stepper')
        assert cfg.n_samples > 0


@pytest.mark.parametrize('profile', PROFILES)
def test_every_shipped_scenario_builds_its_drive_on_every_profile(profile):
    """A README command runs any scenario with --profile: each must build, not just load."""
    for name in scenario_names():
        build_blocks(load_scenario(resolve_scenario(name), profile=profile))


def test_malformed_yaml_names_the_file(tmp_path):
    p = _write(tmp_path, 'run: {duration: 0.1\n')
    with pytest.raises(ConfigError, match='scenario.yaml: malformed YAML'):
        load_scenario(p)


def test_out_of_range_value_names_key_unit_and_range(tmp_path):
    p = _write(tmp_path, 'motor: {R: -4.43}\n')
    with pytest.raises(ConfigError, match=r'motor\.R = -4\.43 ohm: must be > 0\.0'):
        load_scenario(p)


def test_unknown_key_is_rejected(tmp_path):
    p = _write(tmp_path, 'ekf: {R3: [1, 2]}\n')
    with pytest.raises(ConfigError, match=r'ekf\.R3: unknown key'):
        load_scenario(p)


def test_wrong_type_and_length(tmp_path):
    with pytest.raises(ConfigError, match=r'ekf\.R2 has 3 elements: must have 2'):
        load_scenario(_write(tmp_path, 'ekf: {R2: [1, 2, 3]}\n'))
    with pytest.raises(ConfigError, match=r'run\.duration = .fast.: expected a number'):
        load_scenario(_write(tmp_path, 'run: {duration: fast}\n'))
    with pytest.raises(ConfigError, match=r"ekf\.convention = 'X': must be one of"):
        load_scenario(_write(tmp_path, 'ekf: {convention: X}\n'))


def test_nan_is_rejected(tmp_path):
    with pytest.raises(ConfigError, match=r'inverter\.u_dc = nan V: must be finite'):
        load_scenario(_write(tmp_path, 'inverter: {u_dc: .nan}\n'))


def test_inconsistent_values_are_rejected(tmp_path):
    with pytest.raises(ConfigError, match=r'x_max = 0\.01 m must be > x_min = 0\.05 m'):
        load_scenario(_write(tmp_path, 'motor: {x_min: 0.05, x_max: 0.01}\n'))
    with pytest.raises(ConfigError, match=r'hold_current = 5\.0 A must be <= i_max = 4\.0'):
        load_scenario(_write(tmp_path, 'controller: {hold_current: 5.0}\n'))
    with pytest.raises(ConfigError, match=r'reference\.positions\[1\] = 0\.5 m is outside'):
        load_scenario(_write(tmp_path, 'reference: {positions: [0.03, 0.5]}\n'))
    with pytest.raises(ConfigError, match=r'run\.x0 = 0\.3 m is outside the travel'):
        load_scenario(_write(tmp_path, 'run: {x0: 0.3}\n'))


def test_missing_motor_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match='nonexistent.yaml: cannot read'):
        load_scenario(_write(tmp_path, 'motor_file: nonexistent.yaml\n'))


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r"unknown scenario 'l_x9'; known: \[.*'l_e2'"):
        resolve_scenario('l_x9')


def test_defaults_are_the_thesis_values():
    cfg = from_dict(DriveConfig, {}, base=DriveConfig())
    assert (cfg.motor.R, cfg.motor.L, cfg.motor.K_m, cfg.motor.K_f, cfg.motor.m) == \
        (4.43, 1.0e-3, 7.82, 2.94, 0.768)                       # Persson Table 6.1
    assert cfg.ekf.R1 == (10.0, 10.0, 1e-7, 1e-6, 10.0) and cfg.ekf.R2 == (100.0, 100.0)
    assert cfg.inverter.T_s == 80e-6 and cfg.inverter.u_dc == 80.0
    assert math.isclose(cfg.motor.p, 2 * math.pi / 0.032)


def test_an_exponent_without_a_dot_is_a_number(tmp_path):
    """YAML 1.1 reads 1e-7 as a string; scenario files and --set read it as 1.0e-7."""
    from motor_drive.tools.run_scenario import parse_overrides
    cfg = load_scenario(_write(tmp_path, 'ekf: {R1: [10, 10, 1e-7, 1E-6, 1e1]}\n'))
    assert cfg.ekf.R1 == (10.0, 10.0, 1e-7, 1e-6, 10.0)
    assert parse_overrides(['ekf.P0_scale=1e-7', 'run.name=1x']) == \
        {'ekf': {'P0_scale': 1e-7}, 'run': {'name': '1x'}}


def test_the_start_up_sweep_seed_sets_positions_and_noise():
    from motor_drive.tools.sweep import startup_draws
    a, b = startup_draws(9, 50, 0.0, 0.2), startup_draws(10, 50, 0.0, 0.2)
    assert a == startup_draws(9, 50, 0.0, 0.2)                      # reproducible
    assert len({s for _x, s in a}) == 50                            # a noise seed per run
    assert not {s for _x, s in a} & {s for _x, s in b}              # --seed changes them
    assert all(0.0 <= x <= 0.2 for x, _s in a + b)


def test_the_holding_sweep_runs_the_rows_asked_for_and_names_them_when_none_match():
    from motor_drive.tools.sweep import holding_loads
    assert set(holding_loads(['payload'])) == {
        'payload +20 N', 'payload +40 N', 'payload -20 N', 'payload -40 N'}
    assert 'no load' in holding_loads(None)
    with pytest.raises(ConfigError, match=r'--loads glue: .*its rows: no load, spring'):
        holding_loads(['glue'])
