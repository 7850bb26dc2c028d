"""
The plant is a motor, not the model (DESIGN.md §3): how one motor instance differs from the
nominal data the drive's EKF and controller use.

Every difference is a YAML switch (section ``plant``), all off by default: that is the "exact
model" profile of the thesis's simulations. ``config/profiles/real_motor.yaml`` turns them
on with stated values (the "real motor" profile). None of these values is in the thesis; each
field says where its default comes from.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError

__all__ = ['ThermalConfig', 'PlantConfig', 'WindingThermal', 'force_ripple']

# Copper's temperature coefficient of resistance at 20 degC (IEC 60028)
ALPHA_COPPER = 3.93e-3


@dataclasses.dataclass(frozen=True)
class ThermalConfig:
    """
    First-order winding temperature: C dT/dt = P_copper - (T - T_ambient) / R_th, and
    R(T) = R_20 (1 + alpha (T - T_ref)) with ``motor.R`` (times ``plant.R``) at T_ref.

    Defaults: ETEL ILD 06-030 dissipates 54 W at its continuous 32 N (Persson §1.7); a
    100 K rise there gives R_th = 1.85 K/W; C = 60 J/K (about 150 g of copper and epoxy) is an
    assumption, tau = 110 s.
    """

    enabled: bool = dataclasses.field(default=False, metadata=spec(
        doc='integrate the winding temperature; R follows it'))
    T_initial: float = dataclasses.field(default=20.0, metadata=spec(
        'degC', ge=-50.0, le=250.0, doc='winding temperature at t = 0'))
    T_ambient: float = dataclasses.field(default=20.0, metadata=spec('degC', ge=-50.0, le=250.0))
    T_ref: float = dataclasses.field(default=20.0, metadata=spec(
        'degC', ge=-50.0, le=250.0, doc='temperature of the datasheet resistance'))
    alpha: float = dataclasses.field(default=ALPHA_COPPER, metadata=spec(
        '1/K', ge=0.0, le=0.1, source='copper, IEC 60028'))
    heat_capacity: float = dataclasses.field(default=60.0, metadata=spec(
        'J/K', gt=0.0, le=1e6, source='assumed', doc='of the winding'))
    thermal_resistance: float = dataclasses.field(default=1.85, metadata=spec(
        'K/W', gt=0.0, le=1e3, source='54 W continuous (Persson §1.7), 100 K rise assumed',
        doc='winding to ambient'))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class PlantConfig:
    """
    The true motor: factors on the nominal ``motor`` data, winding heating, the inverter's
    dead time and device drop (the drive only knows the commanded voltage, as on the DSP),
    current-sensor offset and gain, and force ripple.
    """

    R: float = dataclasses.field(default=1.0, metadata=spec(
        '', gt=0.0, le=100.0, doc='true resistance at T_ref / nominal'))
    L: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    K_m: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    K_f: float = dataclasses.field(default=1.0, metadata=spec('', ge=0.0, le=100.0))
    m: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    thermal: ThermalConfig = ThermalConfig()
    dead_time: float = dataclasses.field(default=0.0, metadata=spec(
        's', ge=0.0, le=1e-4, doc='bridge dead time per switching period T_s'))
    device_drop: float = dataclasses.field(default=0.0, metadata=spec(
        'V', ge=0.0, le=10.0, doc='forward drop of the conducting device'))
    dead_time_current: float = dataclasses.field(default=0.05, metadata=spec(
        'A', gt=0.0, le=10.0, doc='below this |i| the error fades with tanh(i / this): the '
        'output capacitance carries small currents through the dead time'))
    current_offset: tuple[float, ...] = dataclasses.field(default=(0.0, 0.0, 0.0), metadata=spec(
        'A', ge=-10.0, le=10.0, doc='per-phase current-sensor offset (3 or 2 phases)'))
    current_gain: tuple[float, ...] = dataclasses.field(default=(1.0, 1.0, 1.0), metadata=spec(
        '', gt=0.5, le=2.0, doc='per-phase current-sensor gain (3 or 2 phases)'))
    ripple_amplitude: float = dataclasses.field(default=0.0, metadata=spec(
        'N or N m', ge=0.0, le=1e4, doc='force ripple amplitude (EMF harmonics, end effects; '
        'the HSM\'s detent harmonics its model leaves out)'))
    ripple_period: float = dataclasses.field(default=0.0, metadata=spec(
        'm or rad', ge=0.0, le=10.0, doc='ripple period; 0 = a sixth of the pole period'))
    ripple_phase: float = dataclasses.field(default=0.0, metadata=spec('rad', ge=-10.0, le=10.0))
    core_loss_resistance: float = dataclasses.field(default=0.0, metadata=spec(
        'ohm', ge=0.0, le=1e6, doc='iron losses: a resistance across the speed voltage of '
        'the flux, omega_e^2 |lambda|^2 / R_c (0 = none; the thesis\'s models have none, H6 '
        'needs them; motors.stator_frame)'))

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ('current_offset', 'current_gain'):
            if len(getattr(self, name)) not in (2, 3):
                raise ConfigError(f'{name} has {len(getattr(self, name))} elements: one per '
                                  f'phase, 3 or 2')

    def inverter_drop(self, u_dc: float, T_s: float) -> float:
        """Per-leg voltage lost to dead time and device drop (V)."""
        return u_dc * self.dead_time / T_s + self.device_drop

    @property
    def exact(self) -> bool:
        """True when the plant is the nominal model (the thesis's simulations)."""
        return self == PlantConfig()


class WindingThermal:
    """Winding temperature and resistance, advanced once per sample from the copper loss."""

    def __init__(self, cfg: ThermalConfig, R_ref: float, phases: int = 3) -> None:
        self.cfg = cfg
        self.R_ref = R_ref
        # copper loss per |i_ab|^2: 3/2 R (amplitude-invariant Clarke) or R (two windings)
        self.loss_factor = 1.5 if phases == 3 else 1.0
        self.T = cfg.T_initial

    @property
    def R(self) -> float:
        """Phase resistance at the present temperature (ohm)."""
        return self.R_ref * (1.0 + self.cfg.alpha * (self.T - self.cfg.T_ref))

    def advance(self, i_ab: tuple, dt: float) -> None:
        """Heat by the copper loss over dt (s)."""
        c = self.cfg
        p_cu = self.loss_factor * self.R * (i_ab[0] ** 2 + i_ab[1] ** 2)
        self.T += dt * (p_cu - (self.T - c.T_ambient) / c.thermal_resistance) / c.heat_capacity


def force_ripple(x_p: float, cfg: PlantConfig, pole_period: float) -> float:
    """Return the ripple force (N), counted like a load (opposing +x when positive)."""
    period = cfg.ripple_period or pole_period / 6.0
    return cfg.ripple_amplitude * math.sin(2.0 * math.pi * x_p / period + cfg.ripple_phase)
