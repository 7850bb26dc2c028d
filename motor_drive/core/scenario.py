"""
Scenario configuration (one YAML file per thesis experiment) and the in-process runner.

A scenario file holds any subset of the ``DriveConfig`` sections; what it leaves out takes
the defaults (thesis values). ``motor_file`` names a file of ``config/motors/``.
"""

import dataclasses
import math
import pathlib

import numpy as np

from motor_drive.core.config import (check_fields, config_dir, from_dict, load_yaml, spec,
                                     unflatten)
from motor_drive.core.control.identification import IdentificationPlan
from motor_drive.core.control.position import ControllerConfig
from motor_drive.core.drive import DriveController, DriveEstimator, STATUS_TRACKING
from motor_drive.core.ekf import EkfConfig
from motor_drive.core.estimation.position_sensor import PositionSensor, PositionSensorConfig
from motor_drive.core.errors import ConfigError
from motor_drive.core.inverter import CurrentSensorConfig, InverterConfig
from motor_drive.core.motors import motor_kind, plant_motor
from motor_drive.core.motors.hybrid_stepper import HybridStepperParams
from motor_drive.core.motors.linear_pmsm import LinearPmsmParams
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.loads import LoadConfig
from motor_drive.core.lock_monitor import LockMonitorConfig
from motor_drive.core.motor_instance import PlantConfig
from motor_drive.core.plant import SimulatedPlant
from motor_drive.core.profiles import make_profile, ReferenceConfig
from motor_drive.core.sensors.mrps import Mrps, MrpsConfig
from motor_drive.core.standstill.dc_alignment import DcAlignmentConfig
from motor_drive.core.standstill.mam import ReferenceTable
from motor_drive.core.standstill.mam_physics import MamPhysicsConfig
from motor_drive.core.standstill.pulse_physics import PulsePhysicsConfig
from motor_drive.core.standstill.pulses import PulseTable
from motor_drive.core.startup import (detect, Redetection, StartupConfig, StartupResult,
                                      with_homing)
from motor_drive.core.trace import Trace

__all__ = ['merge', 'RunConfig', 'ModelError', 'DriveConfig', 'load_scenario', 'run_in_process',
           'config_dir', 'build_blocks', 'drive_estimator', 'drive_controller']


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """Duration, seed and initial conditions of a run."""

    name: str = 'unnamed'
    description: str = ''
    duration: float = dataclasses.field(default=0.2, metadata=spec('s', gt=0.0, le=1e4))
    seed: int = dataclasses.field(default=1, metadata=spec('', ge=0, le=2 ** 63 - 1))
    x0: float = dataclasses.field(default=0.03, metadata=spec(
        'm', ge=-100.0, le=100.0, doc='true initial position'))
    estimate_offset: float = dataclasses.field(default=0.0, metadata=spec(
        'm', ge=-1.0, le=1.0, doc='initial EKF position minus the true one (L-S3)'))
    upset_at: float = dataclasses.field(default=-1.0, metadata=spec(
        's', ge=-1.0, le=1e4, doc='time since power-on of an upset of the angle estimate '
        '(a shock, a glitch of the current sensor); < 0: none'))
    upset_angle: float = dataclasses.field(default=0.0, metadata=spec(
        'deg el', ge=-360.0, le=360.0, doc='the upset displaces the position estimate by this'))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class ModelError:
    """Factors on the drive's model (EKF and controller) vs the plant, Persson Table 6.2."""

    L: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    R: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    K_m: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    K_f: float = dataclasses.field(default=1.0, metadata=spec('', ge=0.0, le=100.0))
    m: float = dataclasses.field(default=1.0, metadata=spec(
        '', gt=0.0, le=100.0, doc='the inertia: mass m, or J of a rotary motor'))
    T_s: float = dataclasses.field(default=1.0, metadata=spec('', gt=0.0, le=100.0))
    K_C: float = dataclasses.field(default=1.0, metadata=spec(
        '', ge=0.0, le=100.0, doc='the HSM\'s cogging (Persson Table 7.3); no effect elsewhere'))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class DriveConfig:
    """Everything a run needs: plant truth, drive design and the experiment."""

    run: RunConfig = RunConfig()
    motor: LinearPmsmParams = LinearPmsmParams()
    inverter: InverterConfig = InverterConfig()
    sensor: CurrentSensorConfig = CurrentSensorConfig()
    load: LoadConfig = LoadConfig()
    ekf: EkfConfig = EkfConfig()
    monitor: LockMonitorConfig = LockMonitorConfig()
    controller: ControllerConfig = ControllerConfig()
    reference: ReferenceConfig = ReferenceConfig()
    model_error: ModelError = ModelError()
    plant: PlantConfig = PlantConfig()
    startup: StartupConfig = StartupConfig()
    mam: MamPhysicsConfig = MamPhysicsConfig()
    pulses: PulsePhysicsConfig = PulsePhysicsConfig()
    mrps: MrpsConfig = MrpsConfig()
    position_sensor: PositionSensorConfig = PositionSensorConfig()
    dc_alignment: DcAlignmentConfig = DcAlignmentConfig()

    def __post_init__(self) -> None:
        self._check_sensor()
        mp = self.motor
        unit = mp.position_unit
        if not mp.x_min <= self.run.x0 <= mp.x_max:
            raise ConfigError(f'run.x0 = {self.run.x0} {unit} is outside the travel '
                              f'{mp.x_min} .. {mp.x_max} {unit}')
        if self.controller.design == 'lq_position':
            self.reference.check_travel(mp.x_min, mp.x_max)
        elif self.startup.homing:
            raise ConfigError(f'startup.homing needs controller.design = lq_position, not '
                              f'{self.controller.design!r} (homing is a position move)')
        turn_current = self.startup.bridge_identification_turn_current
        if turn_current > self.controller.i_max:
            raise ConfigError(f'startup.bridge_identification_turn_current = {turn_current} A '
                              f'is above controller.i_max = {self.controller.i_max} A')

    def _check_sensor(self) -> None:
        """The controller's feedback, the estimator's position sensor and the plant's MRPS agree."""
        source = self.position_sensor.source
        if source == 'none' and self.controller.feedback == 'sensor':
            raise ConfigError('controller.feedback = sensor needs a position sensor '
                              '(position_sensor.source)')
        if source != 'none' and self.controller.feedback == 'encoder':
            raise ConfigError(f'controller.feedback = encoder reads the encoder directly: with '
                              f'position_sensor.source = {source!r} use feedback sensor (its '
                              f'reading) or estimate (the EKF\'s)')
        if self.ekf.model == 'dq_decoupled' and source == 'none':
            raise ConfigError('ekf.model = dq_decoupled needs a position sensor '
                              '(position_sensor.source; Zhou §3.2.2: at least one angle)')
        if 'mrps' in self.position_sensor.uses and not self.mrps.enabled:
            raise ConfigError(f'position_sensor.source = {source!r} needs mrps.enabled = true')

    @property
    def drive_model(self) -> MotorParams:
        """The motor as the EKF and the controller believe it (with the model error)."""
        e = self.model_error
        cogging = {'K_C': e.K_C} if hasattr(self.motor, 'K_C') else {}
        return self.motor.scaled(L=e.L, R=e.R, K_m=e.K_m, K_f=e.K_f, inertia=e.m, **cogging)

    @property
    def true_motor(self) -> MotorParams:
        """The plant's motor instance: the nominal data times ``plant``'s factors."""
        p = self.plant
        return self.motor.scaled(L=p.L, R=p.R, K_m=p.K_m, K_f=p.K_f, inertia=p.m)

    @property
    def u_max(self) -> float:
        """The power stage's voltage limit for this motor's phases (V)."""
        return self.inverter.voltage_limit(self.motor.phases)

    @property
    def drive_T_s(self) -> float:
        """Sampling period the drive's discretisation assumes (s)."""
        return self.inverter.T_s * self.model_error.T_s

    @property
    def n_samples(self) -> int:
        """Number of samples of the run."""
        return int(round(self.run.duration / self.inverter.T_s))


@dataclasses.dataclass(frozen=True)
class HsmDriveConfig(DriveConfig):
    """DriveConfig of a hybrid stepper: its ``motor`` section is Table 7.1's set."""

    motor: HybridStepperParams = HybridStepperParams()


# the DriveConfig of each motor kind: its motor section's fields (and the nodes' parameters)
CONFIG_CLASSES = {'linear_pmsm': DriveConfig, 'hybrid_stepper': HsmDriveConfig}


def drive_config_class(kind: str):
    """The DriveConfig class whose ``motor`` section is that kind's parameter set."""
    return CONFIG_CLASSES[motor_kind({'kind': kind})]


PROFILES = ('exact', 'real_motor')


def merge(base: dict, top: dict) -> dict:
    """Return ``base`` updated by ``top``, nested mappings merged key by key."""
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            value = merge(out[key], value)
        out[key] = value
    return out


def load_profile(name: str, kind: str = 'linear_pmsm') -> dict:
    """
    Return the sections of plant profile ``name`` for a motor of ``kind``: 'exact' (the
    plant is the drive's model, as in the thesis's simulations) or a file of config/profiles/
    ('real_motor') with one mapping per motor kind.
    """
    if name not in PROFILES:
        raise ConfigError(f'profile = {name!r}: must be one of {list(PROFILES)}')
    if name == 'exact':
        return {}
    path = config_dir() / 'profiles' / f'{name}.yaml'
    data = load_yaml(path)
    if kind not in data:
        raise ConfigError(f'{path}: no profile for a {kind} motor (has {sorted(data)})')
    return data[kind]


def load_scenario(path, overrides: dict = None, profile: str = 'exact') -> DriveConfig:
    """
    Load a scenario YAML (with its ``motor_file``) into a validated DriveConfig.

    Precedence: defaults < the motor file's sections < plant profile < the scenario file <
    ``overrides`` (whose keys may be dotted within a section, as ``--set
    plant.thermal.enabled=true`` gives them).
    """
    path = pathlib.Path(path)
    data = load_yaml(path)
    motor_file = data.pop('motor_file', None)
    if motor_file is not None:
        motor_path = config_dir() / 'motors' / motor_file
        motor = load_yaml(motor_path)
        if 'motor' not in motor:
            raise ConfigError(f'{motor_path}: expected a top-level "motor" mapping')
        # every other section of the motor file is this motor's default for it: its
        # standstill front ends (mam, pulses) and the drive the thesis runs it with
        # (inverter, ekf, monitor); the scenario's values override single keys
        for section, values in motor.items():
            data[section] = {**values, **data.get(section, {})}
    # the profile sits under the scenario (which may override single values of it)
    data = merge(load_profile(profile, data.get('motor', {}).get('kind', 'linear_pmsm')), data)
    for key, value in (overrides or {}).items():
        data = merge(data, {key: unflatten(value)})
    try:
        # the motor's kind picks its parameter set (motors.MOTOR_KINDS)
        cls = CONFIG_CLASSES[motor_kind(data.get('motor', {}))]
        return after_power_on(from_dict(cls, data, base=cls()))
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from None


def after_power_on(cfg: DriveConfig) -> DriveConfig:
    """
    A scenario's load step counts from the scenario's start; the plant counts from power-on.
    Move the step by the drive's fixed power-on sequence (offset calibration, identification)
    so that it meets the motion the scenario describes, not the identification.
    """
    n = calibration_samples(cfg) + identification_plan(cfg).n_samples
    if not cfg.load.timed or not n:
        return cfg
    load = dataclasses.replace(cfg.load, step_time=cfg.load.step_time + n * cfg.inverter.T_s)
    return dataclasses.replace(cfg, load=load)


def calibration_samples(cfg: DriveConfig) -> int:
    """Samples of the power-on current-offset calibration (estimator and controller alike)."""
    return int(round(cfg.startup.current_calibration / cfg.drive_T_s))


def identification_plan(cfg: DriveConfig) -> IdentificationPlan:
    """The d-axis staircase (and turn) after the calibration (estimator and controller)."""
    st = cfg.startup
    turn = st.bridge_identification_turn
    return IdentificationPlan(
        levels=st.bridge_identification_levels,
        staircase_samples=int(round(st.bridge_identification / cfg.drive_T_s)),
        sweep=math.radians(turn),
        sweep_samples=int(round(st.bridge_identification_turn_time / cfg.drive_T_s)) if turn
        else 0,
        sweep_current=st.bridge_identification_turn_current,
        inductance_tolerance=st.bridge_identification_inductance_tolerance)


def drive_estimator(cfg: DriveConfig) -> DriveEstimator:
    """The drive's EKF + lock monitor for ``cfg`` (graph node and in-process alike)."""
    sensor = None
    if cfg.position_sensor.source != 'none':
        sensor = PositionSensor(cfg.position_sensor, cfg.inverter.T_s, cfg.mrps.name,
                                cfg.motor.name, cfg.drive_model)
    est = DriveEstimator(cfg.drive_model, cfg.ekf, cfg.monitor, cfg.drive_T_s,
                         cfg.run.x0 + cfg.run.estimate_offset, homing=cfg.startup.homing,
                         sensor=sensor, calibration_samples=calibration_samples(cfg),
                         identification=identification_plan(cfg))
    if cfg.run.upset_at >= 0.0:
        est.upset = (int(round(cfg.run.upset_at / cfg.inverter.T_s)),
                     cfg.run.upset_angle / 360.0 * cfg.drive_model.pole_period)
    return est


def drive_controller(cfg: DriveConfig) -> DriveController:
    """The drive's controller for ``cfg``, with the start-up's homing and friction run if
    configured."""
    return DriveController(cfg.drive_model, cfg.controller, cfg.drive_T_s, cfg.u_max,
                           cfg.startup if cfg.startup.homing else None,
                           resume=cfg.startup.redetect,
                           calibration_samples=calibration_samples(cfg),
                           identification=identification_plan(cfg),
                           friction_run=cfg.startup if cfg.startup.friction_identification
                           else None)


def build_blocks(cfg: DriveConfig):
    """Return (plant, estimator, controller, reference) for a run, fresh and seeded."""
    rng = np.random.default_rng(cfg.run.seed)
    # the sensor's noise has a stream of its own: fitting it changes no other draw
    mrps = (Mrps(cfg.mrps, np.random.default_rng([cfg.run.seed, 11])) if cfg.mrps.enabled
            else None)
    plant = SimulatedPlant(plant_motor(cfg.true_motor), cfg.inverter, cfg.sensor, cfg.load,
                           cfg.run.x0, rng, cfg.plant, mrps)
    return plant, drive_estimator(cfg), drive_controller(cfg), make_profile(cfg.reference)


class Detection:
    """The run's standstill detection; table and front-end noise persist across re-detections."""

    def __init__(self, cfg: DriveConfig) -> None:
        self.cfg = cfg
        self.table = None
        if cfg.startup.method == 'mam':
            self.table = ReferenceTable.load(config_dir() / 'mam' / cfg.startup.table,
                                             cfg.motor.name)
        elif cfg.startup.method == 'pulses' and cfg.startup.pulse_estimate == 'table':
            self.table = PulseTable.load(config_dir() / 'pulses' / cfg.startup.pulse_table,
                                         cfg.motor.name)
        # the same stream as inverter_sim's MAM front end: graph and in-process agree
        self.rng = np.random.default_rng([cfg.startup.mam_seed or cfg.run.seed, 7])

    def __call__(self, plant) -> StartupResult:
        c = self.cfg
        return detect(c.startup, plant, c.drive_model, c.mam, self.table, self.rng,
                      c.dc_alignment, c.pulses)

    def again(self, plant, estimator) -> StartupResult:
        """Re-detection after a lost lock: re-initialise the EKF if it succeeds."""
        try:
            r = self(plant)
        except ConfigError as exc:          # still moving: the next attempt comes later
            return StartupResult(False, str(exc), self.cfg.startup.method, math.nan, math.nan,
                                 math.nan, False, 0, 0.0, 0.0)
        if r.ok:
            estimator.reset(r.position, r.position_std, homing=self.cfg.startup.homing)
        return r


def start_up(cfg: DriveConfig, plant, estimator, controller, detection: Detection = None):
    """
    Run the configured standstill detection and initialise the EKF from it.

    A failed detection latches the controller's fault: the drive does not enable.
    Returns the StartupResult (None for a known start position).
    """
    if cfg.startup.method == 'known':
        return None
    result = (detection or Detection(cfg))(plant)
    if not result.ok:
        controller.trip(f'standstill detection failed: {result.reason}')
        return result
    estimator.reset(result.position, result.position_std, homing=cfg.startup.homing)
    return result


def run_in_process(cfg: DriveConfig, progress=None) -> Trace:
    """
    Run the scenario with the core blocks only (no DDS), in the graph's order.

    The trace holds the scenario's samples; those of the start-up (DC alignment, homing)
    only count in ``trace.start_up_samples``; ``trace.redetections`` lists the results of
    re-detections after a lost lock. ``progress(k, n)`` is called every 1000 samples.
    """
    plant, estimator, controller, reference = build_blocks(cfg)
    detection = Detection(cfg) if cfg.startup.method != 'known' else None
    startup = start_up(cfg, plant, estimator, controller, detection)
    k_start = plant.k                   # samples the detection ran (DC alignment)
    redetect = (Redetection(cfg.startup, cfg.inverter.T_s)
                if cfg.startup.redetect and detection is not None else None)
    n = cfg.n_samples
    trace = Trace(n)
    trace.start_up_samples = k_start
    while trace.n < n:
        meas = plant.measure()
        truth = plant.truth()
        est = estimator.step(meas)
        if redetect is not None and redetect.due(meas.k, est.status != STATUS_TRACKING):
            trace.redetections.append((meas.k, detection.again(plant, estimator)))
        cmd = controller.step(meas, est, reference)
        if cmd.home_shift is not None:
            estimator.shift(cmd.home_shift)
        if cmd.hold is not None:
            estimator.hold(cmd.hold)
        if cmd.follow is not None:
            estimator.follow_field(cmd.follow)
        if cmd.friction_run is not None:
            estimator.friction_run(cmd.friction_run)
        plant.apply(cmd.u_ab, cmd.enabled)
        if cmd.start_up:
            trace.start_up_samples += 1
        else:
            trace.record(meas, truth, est, cmd)
            if progress is not None and trace.n % 1000 == 1:
                progress(trace.n - 1, n)
        plant.advance()
    trace.startup = with_homing(startup, controller.homings)
    if controller.friction is not None and controller.friction.ok:
        trace.friction = controller.friction.friction
    return trace
