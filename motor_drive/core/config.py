"""
Typed, validated configuration: frozen dataclasses loaded strictly from YAML.

Each field carries a ``spec`` (unit, allowed range, source) in its metadata. The same
metadata validates YAML at load time, validates ROS parameters on change and builds each
node's ``ParameterDescriptor``, so ranges live in one place.
"""

import dataclasses
import math
import pathlib
import re
import typing

import yaml

from motor_drive.core.errors import ConfigError

__all__ = ['config_dir', 'spec', 'check_fields', 'from_dict', 'to_dict', 'load_yaml', 'parse_yaml',
           'flatten', 'unflatten', 'field_specs']


def config_dir() -> pathlib.Path:
    """Return the package's config/ directory (source tree or installed share/)."""
    here = pathlib.Path(__file__).resolve().parents[2] / 'config'
    if here.is_dir():
        return here
    from ament_index_python.packages import get_package_share_directory
    return pathlib.Path(get_package_share_directory('motor_drive')) / 'config'


def spec(unit: str = '', gt=None, ge=None, lt=None, le=None, choices=None, source: str = '',
         doc: str = '', length=None) -> dict:
    """Return field metadata: unit, bounds, allowed choices, list length and source."""
    return {'unit': unit, 'gt': gt, 'ge': ge, 'lt': lt, 'le': le, 'choices': choices,
            'source': source, 'doc': doc, 'length': length}


def _check_number(name: str, value, meta: dict) -> None:
    unit = f" {meta['unit']}" if meta.get('unit') else ''
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{name} = {value!r}: must be a number{unit}')
    if not math.isfinite(value):
        raise ConfigError(f'{name} = {value!r}{unit}: must be finite')
    for key, ok, text in (('gt', lambda b: value > b, '>'), ('ge', lambda b: value >= b, '>='),
                          ('lt', lambda b: value < b, '<'), ('le', lambda b: value <= b, '<=')):
        bound = meta.get(key)
        if bound is not None and not ok(bound):
            raise ConfigError(f'{name} = {value!r}{unit}: must be {text} {bound}{unit}'
                              f'{_range_text(meta)}')


def _range_text(meta: dict) -> str:
    lo = meta.get('gt') if meta.get('gt') is not None else meta.get('ge')
    hi = meta.get('lt') if meta.get('lt') is not None else meta.get('le')
    if lo is None or hi is None:
        return ''
    return f' (allowed range {lo} .. {hi})'


def check_fields(obj, prefix: str = '') -> None:
    """Validate every field of dataclass ``obj`` against its spec; raise ConfigError."""
    for f in dataclasses.fields(obj):
        meta = f.metadata
        if not meta:
            continue
        name = f'{prefix}{f.name}'
        value = getattr(obj, f.name)
        if meta.get('choices') is not None:
            if value not in meta['choices']:
                raise ConfigError(f'{name} = {value!r}: must be one of {list(meta["choices"])}')
            continue
        if isinstance(value, tuple):
            if meta.get('length') is not None and len(value) != meta['length']:
                raise ConfigError(f'{name} has {len(value)} elements: must have '
                                  f'{meta["length"]}')
            for i, item in enumerate(value):
                _check_number(f'{name}[{i}]', item, meta)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            _check_number(name, value, meta)


def _hint(cls, name):
    return typing.get_type_hints(cls)[name]


def _coerce(name: str, hint, value):
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise ConfigError(f'{name}: expected a mapping, got {value!r}')
        return from_dict(hint, value, prefix=f'{name}.')
    origin = typing.get_origin(hint)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'{name} = {value!r}: expected a list of numbers')
        (item_type, *_rest) = typing.get_args(hint)
        return tuple(_coerce(f'{name}[{i}]', item_type, v) for i, v in enumerate(value))
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{name} = {value!r}: expected a number')
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f'{name} = {value!r}: expected an integer')
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f'{name} = {value!r}: expected true or false')
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f'{name} = {value!r}: expected a string')
        return value
    raise ConfigError(f'{name}: unsupported field type {hint!r}')


def from_dict(cls, data: dict, prefix: str = '', base=None):
    """
    Build dataclass ``cls`` from ``data`` strictly.

    Unknown keys are rejected; missing keys take the value of ``base`` (or the field
    default). Nested dataclasses are built recursively; messages name the key path.
    """
    if not isinstance(data, dict):
        raise ConfigError(f'{prefix or cls.__name__}: expected a mapping, got {data!r}')
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f'{prefix}{unknown[0]}: unknown key (known: {sorted(names)})')
    kwargs = {}
    for f in dataclasses.fields(cls):
        hint = _hint(cls, f.name)
        sub_base = getattr(base, f.name) if base is not None else None
        if f.name in data:
            if dataclasses.is_dataclass(hint) and isinstance(data[f.name], dict):
                kwargs[f.name] = from_dict(hint, data[f.name], f'{prefix}{f.name}.', sub_base)
            else:
                kwargs[f.name] = _coerce(f'{prefix}{f.name}', hint, data[f.name])
        elif base is not None:
            kwargs[f.name] = sub_base
    try:
        obj = cls(**kwargs)
    except TypeError as exc:
        raise ConfigError(f'{prefix or cls.__name__}: {exc}') from None
    except ConfigError as exc:
        # a field's own check names the field; a check across fields names its section
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(prefix) else f'{prefix}{msg}') from None
    return obj


def to_dict(obj) -> dict:
    """Return the dataclass tree ``obj`` as plain dicts and lists (YAML-ready)."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = to_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading 1e-7 as a number (YAML 1.2) as well as 1.0e-7."""


# YAML 1.1, which PyYAML implements, types an exponent without a dot (1e-7) as a string;
# ROS params files and users write it all the time
_Loader.add_implicit_resolver('tag:yaml.org,2002:float', re.compile(
    r'^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$'), list('-+0123456789'))


def parse_yaml(text: str):
    """Parse YAML text (a file, or one ``--set`` value) with the project's loader."""
    return yaml.load(text, Loader=_Loader)


def load_yaml(path) -> dict:
    """Read a YAML mapping; malformed YAML raises ConfigError naming the file and line."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read ({exc.strerror})') from None
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path}: malformed YAML: {exc}') from None
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping at the top level')
    return data


def flatten(data: dict, prefix: str = '') -> dict:
    """Flatten nested dicts to dotted keys, as ROS 2 does with nested parameter YAML."""
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(flatten(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def unflatten(flat: dict) -> dict:
    """Invert ``flatten``."""
    out: dict = {}
    for key, value in flat.items():
        node = out
        *parents, leaf = key.split('.')
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return out


def field_specs(cls, prefix: str = '') -> dict:
    """Return {dotted name: (type hint, metadata)} for every leaf field of ``cls``."""
    out = {}
    for f in dataclasses.fields(cls):
        hint = _hint(cls, f.name)
        if dataclasses.is_dataclass(hint):
            out.update(field_specs(hint, f'{prefix}{f.name}.'))
        else:
            out[f'{prefix}{f.name}'] = (hint, dict(f.metadata))
    return out
