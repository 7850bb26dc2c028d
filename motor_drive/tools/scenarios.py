"""Find scenario files by name (config/scenarios/<name>.yaml) or path."""

import pathlib

from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import config_dir

__all__ = ['resolve_scenario', 'scenario_names']


def scenario_names() -> list:
    """Return the names of the shipped scenarios."""
    return sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))


def resolve_scenario(name_or_path: str) -> pathlib.Path:
    """Return the scenario file for a name or a path; ConfigError lists the known names."""
    p = pathlib.Path(name_or_path)
    if p.suffix in ('.yaml', '.yml'):
        if not p.is_file():
            raise ConfigError(f'{p}: scenario file not found')
        return p
    p = config_dir() / 'scenarios' / f'{name_or_path.lower().replace("-", "_")}.yaml'
    if not p.is_file():
        raise ConfigError(f'unknown scenario {name_or_path!r}; known: {scenario_names()}')
    return p
