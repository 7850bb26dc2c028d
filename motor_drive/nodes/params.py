"""
ROS parameters from the core's config dataclasses: one descriptor per leaf field.

Parameter names are the dotted field paths (``ekf.R1``, ``motor.L``); the YAML keys are the
same nested mappings, so a params file mirrors a scenario file. Ranges and units come from
the field specs (motor_drive.core.config); a change is validated by building the config
again, and rejected with the ConfigError text.
"""

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from motor_drive.core.config import field_specs, flatten, from_dict, to_dict, unflatten
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors import MOTOR_KINDS
from motor_drive.core.scenario import drive_config_class

__all__ = ['declare_config', 'declare_drive_config', 'read_config']


def _descriptor(name: str, hint, meta: dict, read_only: bool) -> ParameterDescriptor:
    unit = meta.get('unit') or ''
    text = ' '.join(x for x in (meta.get('doc', ''), f'[{unit}]' if unit else '',
                                f'({meta["source"]})' if meta.get('source') else '') if x)
    if meta.get('choices'):
        text += f' one of {list(meta["choices"])}'
    # dynamic typing lets an integer stand for a float in YAML; the config loader checks it
    d = ParameterDescriptor(name=name, description=text, read_only=read_only,
                            dynamic_typing=hint is float)
    lo = meta.get('ge') if meta.get('ge') is not None else meta.get('gt')
    hi = meta.get('le') if meta.get('le') is not None else meta.get('lt')
    if lo is not None and hi is not None:
        if hint is int:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        elif hint is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


def declare_config(node, cls, default, writable: tuple = (), prefix: str = '',
                   read_only: tuple = ()):
    """
    Declare every leaf of dataclass ``cls`` as a parameter (default from ``default``).

    Parameters whose name starts with one of ``writable`` may change at run time (the
    node re-reads them), except those named in ``read_only``; all others are read-only.
    Returns the validated config built from the parameter values (YAML overrides). Raises
    ConfigError naming the parameter when the values are invalid; a run-time change is
    validated the same way and refused with the ConfigError text.
    """
    defaults = flatten(to_dict(default))
    for name, (hint, meta) in field_specs(cls).items():
        if node.has_parameter(prefix + name):      # motor.kind, read first
            continue
        ro = not name.startswith(tuple(writable)) or name in read_only
        node.declare_parameter(prefix + name, defaults[name],
                               _descriptor(prefix + name, hint, meta, ro))
    cfg = read_config(node, cls, default, prefix)

    def on_set(params):
        names = set(field_specs(cls))
        mine = {p.name[len(prefix):]: p.value for p in params
                if p.name.startswith(prefix) and p.name[len(prefix):] in names}
        if not mine:
            return SetParametersResult(successful=True)
        try:
            flat = {n: node.get_parameter(prefix + n).value for n in names}
            flat.update(mine)
            from_dict(cls, _lists_to_tuples(unflatten(flat)), base=default)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(on_set)
    return cfg


def declare_drive_config(node, **kwargs):
    """
    The DriveConfig of the motor the parameters name: ``motor.kind`` (read-only, default
    linear_pmsm) picks the class whose motor section's fields are declared. Returns
    (class, config).
    """
    kind = node.declare_parameter('motor.kind', 'linear_pmsm', ParameterDescriptor(
        name='motor.kind', read_only=True,
        description=f'the motor model, one of {sorted(MOTOR_KINDS)}')).value
    try:
        cls = drive_config_class(kind)
    except ConfigError as exc:
        raise ConfigError(f'parameter {exc}') from None
    return cls, declare_config(node, cls, cls(), **kwargs)


def _lists_to_tuples(data):
    if isinstance(data, dict):
        return {k: _lists_to_tuples(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)) or hasattr(data, 'tolist'):
        return [float(v) for v in data]
    return data


def read_config(node, cls, default, prefix: str = ''):
    """Build ``cls`` from the node's current parameter values."""
    flat = {}
    for name in field_specs(cls):
        p = node.get_parameter(prefix + name)
        flat[name] = p.value if p.type_ != Parameter.Type.NOT_SET else None
    try:
        return from_dict(cls, _lists_to_tuples(unflatten(flat)), base=default)
    except ConfigError as exc:
        raise ConfigError(f'parameter {prefix}{exc}') from None
