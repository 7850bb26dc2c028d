"""Motor models: the shared stator-frame model and the motors of the theses, by ``kind``."""

from motor_drive.core.config import from_dict
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors.hybrid_stepper import HybridStepper, HybridStepperParams
from motor_drive.core.motors.linear_pmsm import LinearPmsm, LinearPmsmParams

__all__ = ['MOTOR_KINDS', 'motor_kind', 'motor_params', 'plant_motor']

# kind (the ``motor.kind`` key of a config/motors file) -> (parameter set, plant motor)
MOTOR_KINDS = {
    'linear_pmsm': (LinearPmsmParams, LinearPmsm),
    'hybrid_stepper': (HybridStepperParams, HybridStepper),
}


def motor_params(data: dict, prefix: str = 'motor.'):
    """Build the parameter set a ``motor`` mapping names with its ``kind`` (strictly)."""
    return from_dict(MOTOR_KINDS[motor_kind(data, prefix)][0], data, prefix)


def motor_kind(data: dict, prefix: str = 'motor.') -> str:
    """The ``kind`` of a motor mapping (linear_pmsm when absent), checked."""
    kind = data.get('kind', 'linear_pmsm')
    if kind not in MOTOR_KINDS:
        raise ConfigError(f'{prefix}kind = {kind!r}: must be one of {sorted(MOTOR_KINDS)}')
    return kind


def plant_motor(params):
    """The plant's motor model for a parameter set."""
    return MOTOR_KINDS[params.kind][1](params)
