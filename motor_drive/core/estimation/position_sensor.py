"""
The drive's position sensor and its processing (Zhou 2018): which reading becomes the rotor
angle, its LRHC compensation and unwrapping, and the checks on it.

This is sensor processing, so it runs in the estimator (node ``ekf_estimator``): the
compensated, continuous position is a measurement row of the EKF (Zhou (3.9), S = 1) and
travels in the estimator state to the controller, which never sees a raw reading.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, config_dir, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.estimation.back_emf import BackEmfAngle
from motor_drive.core.estimation.lrhc import LrhcModel, Unwrapper, wrap_pi
from motor_drive.core.motors.stator_frame import MotorParams

__all__ = ['PositionSensorConfig', 'PositionSensor', 'SOURCES']

SOURCES = ('none', 'encoder', 'mrps', 'mrps_lrhc', 'back_emf', 'mrps_lrhc+back_emf')


@dataclasses.dataclass(frozen=True)
class PositionSensorConfig:
    """The position source of a sensored drive; 'none' is the sensorless drive of Persson."""

    source: str = dataclasses.field(default='none', metadata=spec(
        choices=SOURCES, source='Zhou §5.2, §5.4, §3.3',
        doc='none, the high-end encoder, the MRPS raw, the MRPS through LRHC, the back-EMF '
            'angle (the MRPS + LRHC below its cut-off and for its period), or the MRPS + '
            'LRHC fused with the back-EMF angle in the EKF (two rows)'))
    lrhc_file: str = dataclasses.field(default='', metadata=spec(
        doc='the installation\'s LRHC fit (motor_drive_lrhc calibrate), relative to '
            'config/lrhc/; needed by mrps_lrhc'))
    lrhc_order: int = dataclasses.field(default=10, metadata=spec(
        '', ge=0, le=100, doc='harmonics of the fit applied (0: its bias only, the sensor '
        'aligned but uncompensated, as in Zhou ch. 3 before LRHC)'))
    std: float = dataclasses.field(default=0.003, metadata=spec(
        'deg mech', gt=0.0, le=90.0, doc='1 sigma of the position row in the EKF (encoder: '
        'a count is 0.009 deg; MRPS + LRHC: about 0.05)'))
    emf_std: float = dataclasses.field(default=0.316, metadata=spec(
        'deg mech', gt=0.0, le=90.0, source='Zhou §3.3: R_emf = 0.1 (deg^2 read)',
        doc='1 sigma of the back-EMF row'))
    emf_cutoff: float = dataclasses.field(default=4.0, metadata=spec(
        'rad/s', gt=0.0, le=1e4, source='digest §8.3 (30-50 rpm)',
        doc='below it the back-EMF angle is not valid'))
    cross_check: float = dataclasses.field(default=0.0, metadata=spec(
        'deg mech', ge=0.0, le=360.0, doc='fault when the MRPS and the encoder disagree by '
        'more than this (both fitted); 0: no check'))
    stuck_time: float = dataclasses.field(default=0.02, metadata=spec(
        's', gt=0.0, le=10.0, doc='fault when the MRPS repeats one reading this long while '
        'the estimate turns faster than stuck_speed'))
    stuck_speed: float = dataclasses.field(default=2.0, metadata=spec('rad/s', gt=0.0, le=1e4))

    def __post_init__(self) -> None:
        check_fields(self)
        if 'lrhc' in self.uses and not self.lrhc_file:
            raise ConfigError(f'position_sensor.source = {self.source} needs '
                              'position_sensor.lrhc_file (an LRHC fit of this installation)')

    @property
    def uses(self) -> set:
        """What the source reads and processes: encoder, mrps, lrhc, emf."""
        return {'none': set(), 'encoder': {'encoder'}, 'mrps': {'mrps'},
                'mrps_lrhc': {'mrps', 'lrhc'}, 'back_emf': {'mrps', 'lrhc', 'emf'},
                'mrps_lrhc+back_emf': {'mrps', 'lrhc', 'emf'}}[self.source]


class PositionSensor:
    """
    ``read(meas, speed)``: the continuous rotor angle (rad) the controller uses, and
    ``rows``, the EKF's position rows (reading, variance in rad^2) of that sample;
    ``fault`` names a bad reading.
    """

    def __init__(self, cfg: PositionSensorConfig, T_s: float, sensor: str = '',
                 motor: str = '', model: MotorParams = None) -> None:
        self.cfg = cfg
        self.lrhc = None
        if 'lrhc' in cfg.uses:
            self.lrhc = LrhcModel.load(config_dir() / 'lrhc' / cfg.lrhc_file, sensor,
                                       motor).truncated(cfg.lrhc_order)
        self.emf = BackEmfAngle(model, T_s, cfg.emf_cutoff) if 'emf' in cfg.uses else None
        self.var = math.radians(cfg.std) ** 2
        self.var_emf = math.radians(cfg.emf_std) ** 2
        self.rows = ()
        self.unwrap = Unwrapper()
        self.stuck_samples = max(1, int(round(cfg.stuck_time / T_s)))
        self.repeats = 0
        self.last = None
        self.fault = ''

    def read(self, meas, speed: float) -> float:
        """The position of sample ``meas`` (rad); NaN with ``fault`` set when it is bad."""
        if self.cfg.source == 'encoder':
            x = meas.encoder_position
            self.rows = ((x, self.var),)
            return x
        x = self._mrps(meas, speed)
        self.rows = ((x, self.var),) if math.isfinite(x) else ()
        if self.emf is None:
            return x
        x_emf = self.emf.step(meas, speed, x)
        if not math.isfinite(x_emf):          # below the cut-off: the MRPS alone
            return x
        if self.cfg.source == 'back_emf':
            self.rows = ((x_emf, self.var_emf),)
            return x_emf
        self.rows += ((x_emf, self.var_emf),)    # Zhou §3.2: S = 2 rows, fused in the EKF
        return x

    def _mrps(self, meas, speed: float) -> float:
        """The MRPS reading, compensated and unwrapped (rad)."""
        raw = meas.mrps_angle
        if not math.isfinite(raw):
            return self._bad(f'MRPS reading is not finite ({raw})')
        self.repeats = self.repeats + 1 if raw == self.last else 0
        self.last = raw
        if self.repeats >= self.stuck_samples and abs(speed) > self.cfg.stuck_speed:
            return self._bad(f'MRPS reading stuck at {math.degrees(raw):.3f} deg for '
                             f'{self.repeats} samples while turning at {speed:.1f} rad/s')
        theta = float(self.lrhc.compensate(raw)) if self.lrhc is not None else raw
        if self.unwrap.last is None:        # absolute in one turn: start in [-pi, pi)
            theta = float(wrap_pi(theta))
        x = self.unwrap(theta)
        limit = math.radians(self.cfg.cross_check)
        if limit and abs(x - meas.encoder_position) > limit:
            return self._bad(f'MRPS and encoder disagree by '
                             f'{math.degrees(x - meas.encoder_position):.3f} deg '
                             f'(position_sensor.cross_check = {self.cfg.cross_check} deg)')
        return x

    def _bad(self, why: str) -> float:
        self.fault = self.fault or f'position sensor: {why}'
        self.rows = ()
        return math.nan
