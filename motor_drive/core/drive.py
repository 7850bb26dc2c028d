"""
The estimator and controller blocks of one sample, shared by the ROS nodes and the
in-process runner (so both give the same trajectory for the same scenario and seed).

Order per sample k (DESIGN.md §4): measurement k -> EKF update, publish estimate k, EKF
predict with the voltage held over [k, k+1] -> controller command k -> inverter applies it
over [k+1, k+2].
"""

import dataclasses
import math

from motor_drive.core.control.field_hold import FieldHold
from motor_drive.core.control.identification import DAxisStaircase, IdentificationPlan
from motor_drive.core.control.microstep import Microstepper
from motor_drive.core.control.pid_position import PidPositionController
from motor_drive.core.control.position import ControllerConfig, PositionController
from motor_drive.core.control.speed import RPM, SpeedController
from motor_drive.core.ekf import EkfConfig, make_ekf
from motor_drive.core.errors import ConfigError
from motor_drive.core.estimation.bridge_fit import BridgeFit
from motor_drive.core.estimation.current_offsets import CurrentOffsets
from motor_drive.core.estimation.position_sensor import PositionSensor
from motor_drive.core.friction_identification import FrictionIdentification
from motor_drive.core.homing import Homing
from motor_drive.core.inverter import inverter_voltage_error, phase_currents
from motor_drive.core.motors.stator_frame import MotorParams
from motor_drive.core.lock_monitor import LockMonitor, LockMonitorConfig
from motor_drive.core.plant import MeasurementSample

__all__ = ['EstimateSample', 'CommandSample', 'DriveEstimator', 'DriveController']

STATUS_UNINITIALISED, STATUS_TRACKING, STATUS_LOST = 0, 1, 2


@dataclasses.dataclass(frozen=True)
class EstimateSample:
    """EKF posterior of sample k (see msg EstimatorState)."""

    k: int
    x: tuple
    P: tuple            # row-major 5x5
    theta_e: float
    innovation: tuple
    nis: float
    observable: bool
    status: int
    fault: str
    resistance: float = math.nan    # ohm, the EKF's resistance state (NaN without it)
    inductance: float = math.nan    # H, the EKF's L: the datasheet's, or measured at power-on
    sensor_position: float = math.nan   # m or rad: the processed position sensor (Zhou)


@dataclasses.dataclass(frozen=True)
class CommandSample:
    """Controller output of sample k (see msgs VoltageCommand and DqCurrents)."""

    k: int
    u_ab: tuple
    enabled: bool
    fault: str
    theta_e: float = 0.0
    i_d: float = 0.0
    i_q: float = 0.0
    i_d_ref: float = 0.0
    i_q_ref: float = 0.0
    u_d: float = 0.0
    u_q: float = 0.0
    position_ref: float = 0.0
    start_up: bool = False      # a start-up sample (DC alignment, homing), not the run's
    home_shift: float = None    # homing ended here: add this to the position estimate (m)
    hold: tuple = None          # field hold began here, (position m, std m), or ended: ()
    follow: tuple = None        # microstepping began here, (angle std rad el,), or ended: ()
    friction_run: bool = None   # the start-up's friction run began here (True) or ended


class DriveEstimator:
    """EKF + lock monitor; ``step(measurement)`` returns the posterior of that sample."""

    def __init__(self, model: MotorParams, ekf: EkfConfig, monitor: LockMonitorConfig,
                 T_s: float, x0: float, x0_std: float = 0.0, homing: bool = False,
                 sensor: PositionSensor = None, calibration_samples: int = 0,
                 identification: IdentificationPlan = IdentificationPlan()) -> None:
        self.model = model
        # the same first samples as the controller's (it holds the output off for them)
        self.offsets = CurrentOffsets(calibration_samples)
        # then the controller's d-axis staircase: R and the bridge's drop (and the turn: the
        # current sensors' gain error)
        self.bridge = BridgeFit(identification, model.phases, T_s, model.L)
        if self.bridge.collecting and not ekf.estimate_resistance:
            raise ConfigError('startup.bridge_identification needs ekf.estimate_resistance '
                              '= true')
        # the drive's model of its bridge: V per leg, fading as tanh(i / fade)
        self.bridge_drop, self.bridge_fade = ekf.inverter_drop, ekf.inverter_fade
        self._id_start = None     # (x_hat m, its 1-sigma m, theta_e rad) when the steps began
        self.identified = ''      # what the identification found, in words, once it has
        self.ekf = make_ekf(model, ekf, T_s, x0, x0_std)
        self.T_s = T_s
        self.monitor = LockMonitor(monitor, model.x_min, model.x_max)
        self.homing_pending = homing
        self.upset = None     # (sample k, dx in m): displace the estimate there (tests)
        self.sensor = sensor  # a position sensor (Zhou), or None: sensorless
        self._sensor_seen = False
        self._walk = ekf.resistance_walk      # the resistance state's walk in the EKF's Q
        self.held = ()        # (position m, std m) while the controller holds the field
        self.follow = ()      # (angle std rad el,) while the controller microsteps

    def hold(self, held: tuple) -> None:
        """The controller froze its current vector here, (position m, std m), or () no more."""
        if held and not (math.isfinite(held[0]) and math.isfinite(held[1]) and held[1] > 0.0):
            raise ConfigError(f'field hold at {held[0]} m with 1-sigma {held[1]} m: the '
                              f'position must be finite and the 1-sigma finite and > 0')
        self.held = tuple(held)

    def follow_field(self, follow: tuple) -> None:
        """The controller microsteps: the rotor follows the current vector, (std rad el,)."""
        if follow and not (math.isfinite(follow[0]) and 0.0 < follow[0] <= math.pi):
            raise ConfigError(f'follow_field with 1-sigma {follow[0]} rad el: it must be '
                              f'finite, > 0 and <= pi')
        self.follow = tuple(follow)

    def friction_run(self, active: bool) -> None:
        """The controller's friction run began or ended: the load walk it needs, or the run's."""
        if not hasattr(self.ekf, 'set_moving_walk'):
            return            # Zhou's dq filter walks no load (EkfConfig refuses one for it)
        cfg = self.ekf.cfg
        walk = cfg.load_walk_friction_run if active else 0.0
        self.ekf.set_moving_walk(walk or cfg.load_walk_moving)

    def _field_row(self, i_ab: tuple) -> tuple:
        """The rotor's position as the microstepped current vector tells it (control.microstep)."""
        z = math.atan2(i_ab[1], i_ab[0])
        x = self.ekf.x_list()
        d = math.remainder(z - self.ekf.theta_e, 2.0 * math.pi)
        p = self.model.p
        return (x[3] + d / p, (self.follow[0] / p) ** 2)

    def shift(self, dx: float) -> None:
        """Apply the homing correction: dx whole pole periods (m); then check the travel."""
        n = dx / self.model.pole_period
        if abs(n - round(n)) > 1e-6:
            raise ConfigError(f'position shift {dx} m is not a whole number of pole '
                              f'periods ({self.model.pole_period} m): theta_e would jump')
        self.ekf.shift_position(dx)
        self.homing_pending = False

    @property
    def homing_pending(self) -> bool:
        """True until the homing shift: the estimate may be whole periods off the travel."""
        return not self.monitor.travel_check

    @homing_pending.setter
    def homing_pending(self, pending: bool) -> None:
        self.monitor.travel_check = not pending

    def reset(self, position: float, position_std: float = 0.0, homing: bool = None) -> None:
        """Re-initialise at a known position (m), Persson §4.9; ``homing``: one follows."""
        self.ekf.reset(position, position_std)
        self.monitor.reset()
        self.held = ()
        if homing is not None:
            self.homing_pending = homing

    def step(self, meas: MeasurementSample) -> EstimateSample:
        """Update with the measured currents, check the lock, predict to k+1."""
        est = self.update(meas)
        self.predict(meas)
        return est

    def applied_voltage(self, meas: MeasurementSample) -> tuple:
        """The voltage over [k, k+1] as the drive knows it: commanded, less its bridge's loss."""
        u = meas.u_ab
        if self.bridge_drop and meas.output_enabled:
            # the drive's model of its own bridge, on the estimated (less noisy) currents
            x = self.ekf.x_list()
            e = inverter_voltage_error(phase_currents(x[0], x[1], self.model.phases),
                                       self.bridge_drop, self.bridge_fade)
            u = (u[0] + e[0], u[1] + e[1])
        return u

    def predict(self, meas: MeasurementSample) -> None:
        """Time update to k+1 with the voltage the inverter holds over [k, k+1]."""
        cfg = self.ekf.cfg
        if cfg.estimate_resistance:
            # issue 8: slower while homing, where the stall puts R i_q on the EMF's axis
            walk = cfg.resistance_walk_homing if self.homing_pending else cfg.resistance_walk
            if walk != self._walk:
                self.ekf.set_resistance_walk(walk)
                self._walk = walk
        self.ekf.predict(self.applied_voltage(meas))

    def _identify(self, meas: MeasurementSample) -> None:
        """
        A sample of the controller's d-axis staircase (and turn); after the last, take the
        fit and start the EKF again where the staircase began: the field held the glider
        there (and brought it back), while the EKF, its bridge model not yet fitted, read
        the bridge's error as a speed.
        """
        if self.bridge.count == 0:
            # the controller freezes its frame at the same estimate (control.identification)
            x = self.ekf.x_list()
            self._id_start = (x[3], math.sqrt(self.ekf.P_array()[3, 3]), self.ekf.theta_e)
        self.bridge.add(meas.i_ab, meas.u_ab, self._id_start[2])
        if self.bridge.collecting or self.monitor.fault:
            return                  # a fault before the fit stays the one reported (latched)
        R, U, fade, residual = self.bridge.result
        R0, L, L0 = self.model.R, self.bridge.inductance, self.model.L
        if not (0.0 < R <= 50.0 * R0 and 0.0 <= U <= 0.5 * meas.u_dc
                and 0.0 < L <= 50.0 * L0):
            self.monitor.fault = (f'bridge identification failed: R = {R:.3g} ohm (model '
                                  f'{R0:.3g}), L = {L:.3g} H (model {L0:.3g}), drop {U:.3g} '
                                  f'V per leg, residual {residual:.3g} V')
            return
        i_ab = meas.i_ab
        C = self.bridge.correction
        if C is not None:
            error = max(abs(C[0, 0] - 1.0), abs(C[0, 1]), abs(C[1, 1] - 1.0))
            if not error < 0.2:
                self.monitor.fault = (f'bridge identification failed: the current sensors\' '
                                      f'gains differ by {100 * error:.3g} % (limit 20 %)')
                return
            # the EKF's readings from now on; the controller's current loops keep theirs
            # (a force 0.6 % off at worst, which the load estimate takes up)
            self.offsets.correction = tuple(map(tuple, C.tolist()))
            i_ab = tuple((C @ i_ab).tolist())
        self.ekf.reset(*self._id_start[:2])
        # the last step's current still flows: an EKF restarted at zero current would read
        # the difference as motion (Persson §4.9's x0 assumes the current off)
        self.ekf.set_currents(i_ab)
        # the fit's own spread is far below the heating the walk has to follow
        self.ekf.set_resistance(R, 0.02 * R)
        tolerance = self.bridge.plan.inductance_tolerance
        taken = abs(L / L0 - 1.0) > tolerance
        if taken:
            self.ekf.set_inductance(L)
        self.bridge_drop, self.bridge_fade = U, fade
        self.identified = (f'power-on identification: R = {R:.4g} ohm (model {R0:.4g}), '
                           f'L = {1e3 * L:.4g} mH (model {1e3 * L0:.4g}: '
                           f'{"replaced" if taken else "kept"}, tolerance '
                           f'{100 * tolerance:g} %), bridge {U:.3g} V per leg fading below '
                           f'{fade:.3g} A')

    def _sensor_reading(self, meas: MeasurementSample) -> float:
        """The position sensor's reading of this sample (rad); NaN without one."""
        if self.sensor is None:
            return math.nan
        z = self.sensor.read(meas, self.ekf.x_list()[2])
        if math.isfinite(z) and not self._sensor_seen:     # the first reading places it
            self.ekf.reset(z)
            self._sensor_seen = True
        return z

    def update(self, meas: MeasurementSample) -> EstimateSample:
        """Measurement update of sample k and lock check; return the posterior."""
        calibrating = self.offsets.calibrating
        meas = self.offsets.correct(meas)
        identifying = not calibrating and self.bridge.collecting
        if identifying:
            self._identify(meas)
        if self.upset is not None and meas.k == self.upset[0]:
            self.ekf.shift_position(self.upset[1])
        z = self._sensor_reading(meas)
        rows = self.sensor.rows if self.sensor is not None else ()
        if not meas.output_enabled:
            self.held = self.follow = ()      # no field, no hold
        if self.held:
            # the field holds the glider where the hold began (control.field_hold)
            rows = (*rows, (self.held[0], self.held[1] ** 2))
        if self.follow:
            # the rotor lags the microstepped field by its load angle (control.microstep)
            rows = (*rows, self._field_row(meas.i_ab))
        self.ekf.update(meas.i_ab, rows)
        x = self.ekf.x_list()
        # while the staircase runs, the model it identifies is not yet the EKF's: no verdict
        per_speed = self.T_s * self.ekf.mp.K_m / self.ekf.mp.L
        fault = (self.monitor.fault if identifying else
                 self.monitor.check(self.ekf.innovation, x[2], x[3], per_speed))
        if self.sensor is not None:
            fault = fault or self.sensor.fault
        est = EstimateSample(
            k=meas.k, x=tuple(x[:5]), P=self.ekf.P_flat(),
            resistance=x[5] if len(x) > 5 else math.nan, inductance=self.ekf.mp.L,
            sensor_position=z,
            theta_e=self.ekf.theta_e, innovation=self.ekf.innovation, nis=self.ekf.nis,
            observable=self.monitor.observable(x[2]),
            status=STATUS_LOST if fault else STATUS_TRACKING, fault=fault)
        return est


class DriveController:
    """
    Position controller with explicit fault latching: a fault disables the output.

    ``step(meas, est, reference)`` returns the command for sample k, ``reference(t, x)`` the
    position (or, with the speed design, speed) reference at scenario time t, given the
    position estimate x. With encoder feedback (sensored runs, L-S1)
    ``est`` may be None. With ``homing`` (a StartupConfig) the first samples home the
    axis (core.homing); the scenario's time starts at the sample after. With
    ``calibration_samples`` the output stays off for the first samples, in which the current
    sensors' offsets are measured (core.estimation.current_offsets). With ``identification``
    (d-axis levels in A, samples) a staircase of d-axis currents follows at rest
    (core.control.identification). With ``friction_run`` (a StartupConfig) the dry friction
    is found after the homing (core.friction_identification).
    """

    def __init__(self, model: MotorParams, cfg: ControllerConfig, T_s: float,
                 u_max: float, homing=None, resume: bool = False,
                 calibration_samples: int = 0,
                 identification: IdentificationPlan = IdentificationPlan(),
                 friction_run=None) -> None:
        self.model = model
        self.offsets = CurrentOffsets(calibration_samples)
        self.staircase = DAxisStaircase(identification)
        self.cfg = cfg
        self.hold = (FieldHold(cfg.field_hold, T_s, model.force_constant, cfg.i_max)
                     if cfg.field_hold.enabled else None)
        self.microstep = (Microstepper(cfg.microstep, model.p, T_s) if cfg.microstep.enabled
                          else None)
        if cfg.design == 'pi_speed':      # Persson §7.5: the reference is a speed
            self.core = SpeedController(model, cfg.speed, cfg.i_max, T_s, u_max)
        elif cfg.design == 'pid_position':      # Zhou §2.4
            self.core = PidPositionController(model, cfg.pid, cfg.i_max, T_s, u_max)
        else:
            self.core = PositionController(model, cfg, T_s, u_max)
        if self.staircase.active and not hasattr(self.core, 'hold'):
            raise ConfigError(f'startup.bridge_identification needs current loops on a held '
                              f'frame: controller.design = lq_position or pi_speed, not '
                              f'{cfg.design!r}')
        self.T_s, self.u_max = T_s, u_max
        self.homing_cfg = homing
        self.homings = []         # every homing move of the run: start-up, re-detections
        self.homing = self._new_homing()
        self.friction = None      # the start-up's friction run (core.friction_identification)
        if friction_run is not None:
            if not isinstance(self.core, PositionController):
                raise ConfigError(f'startup.friction_identification needs controller.design '
                                  f'= lq_position, not {cfg.design!r}')
            self.friction = FrictionIdentification(friction_run, model, T_s,
                                                   model.force_constant * cfg.i_max)
        self.t0 = None            # measurement time of the scenario's first sample (s)
        self.resume = resume      # re-enable when a lost estimator is tracking again
        self.estimator_fault = False
        self.fault = ''

    def trip(self, reason: str, estimator: bool = False) -> None:
        """Latch a fault: output disabled until ``clear``."""
        if not self.fault:
            self.fault = reason
            self.estimator_fault = estimator
        self.core.reset()
        if self.hold is not None:
            self.hold.reset()
        if self.microstep is not None:
            self.microstep.reset()

    def restart(self) -> None:
        """Re-detection succeeded: clear the fault and home again if configured."""
        self.clear()
        self.homing = self._new_homing()

    def _new_homing(self):
        if self.homing_cfg is None:
            return None
        self.homings.append(Homing(self.homing_cfg, self.model, self.cfg, self.T_s, self.u_max))
        return self.homings[-1]

    def clear(self) -> None:
        """Clear a latched fault (operator action); an interrupted homing starts afresh."""
        self.fault = ''
        self.estimator_fault = False
        self.core.reset()
        if self.hold is not None:
            self.hold.reset()
        if self.homing is not None and self.homing.active and self.homing.samples:
            self.homing = self._new_homing()

    def disabled(self, k: int, x_ref: float = 0.0) -> CommandSample:
        """Return the safe command of sample k."""
        return CommandSample(k=k, u_ab=(0.0, 0.0), enabled=False, fault=self.fault,
                             position_ref=x_ref)

    @property
    def homing_active(self) -> bool:
        """True while the start-up's homing move runs."""
        return self.homing is not None and self.homing.active and not self.fault

    def step(self, meas: MeasurementSample, est, reference) -> CommandSample:
        """Return the voltage command of sample k."""
        calibrating = self.offsets.calibrating
        meas = self.offsets.correct(meas)
        load = 0.0
        if self.cfg.feedback == 'encoder':
            x_p, v_p = meas.encoder_position, meas.encoder_velocity
            theta = self.model.p * x_p
        else:
            if est.status != STATUS_TRACKING:
                self.trip(f'estimator: {est.fault or "not tracking"}', estimator=True)
            elif self.fault and self.estimator_fault and self.resume:
                self.restart()        # re-initialised by a new standstill detection
            x_p, v_p, theta, load = est.x[3], est.x[2], est.theta_e, est.x[4]
            if self.cfg.feedback == 'sensor':    # Zhou: the sensor's angle, the EKF's speed
                x_p = est.sensor_position
                theta = self.model.p * x_p if math.isfinite(x_p) else 0.0
        if calibrating:
            return dataclasses.replace(self.disabled(meas.k), start_up=True)
        self._follow_inductance(est.inductance)
        if self.staircase.active and not self.fault:
            return self._identify(meas, theta, x_p)
        if self.homing_active:
            return self._home(meas, theta, v_p, x_p, load)
        if self.friction is not None and self.friction.active and not self.fault:
            return self._identify_friction(meas, theta, v_p, x_p, load)
        if self.t0 is None:
            self.t0 = meas.t
        ref = self._reference(reference, meas.t - self.t0, x_p)
        x_ref = ref[0] if isinstance(ref, tuple) else ref
        if not math.isfinite(x_ref):
            self.trip(f'position reference is not finite ({x_ref})')
        if self.fault:
            return self.disabled(meas.k, x_ref)
        if self.hold is not None:
            return self._held(meas, theta, v_p, x_p, x_ref, load)
        if self.microstep is not None:
            return self._microstepped(meas, theta, v_p, x_p, ref, load)
        out = self.core.step(meas.i_ab, theta, v_p, x_p, ref, load)
        return self._command(meas.k, out, theta, x_ref)

    def _held(self, meas, theta: float, v_p: float, x_p: float, x_ref: float,
              load: float) -> CommandSample:
        """The LQ loop, or at rest the field hold's frozen vector (control.field_hold)."""
        h = self.hold
        change = h.step(x_ref, x_p, v_p, theta,
                        self.core.force_reference(v_p, x_p, x_ref, load), load)
        extra = {}
        if change == 'enter':
            extra['hold'] = (h.position, self.cfg.field_hold.position_std)
        elif change == 'leave':
            extra['hold'] = ()
        if h.active:
            out = self.core.hold(meas.i_ab, h.theta, h.i_d_ref, h.i_q_ref)
            return self._command(meas.k, out, h.theta, x_ref, **extra)
        out = self.core.step(meas.i_ab, theta, v_p, x_p, x_ref, load)
        return self._command(meas.k, out, theta, x_ref, **extra)

    def _microstepped(self, meas, theta: float, v_p: float, x_p: float, w_ref: float,
                      load: float) -> CommandSample:
        """Below the sensorless range, the field turned open loop (control.microstep)."""
        ms = self.microstep
        change = ms.step(w_ref, v_p, theta)
        extra = {}
        if change == 'enter':
            extra['follow'] = (math.radians(ms.cfg.angle_std),)
        elif change == 'leave':
            extra['follow'] = ()
            self.core.reset()       # the speed PI starts afresh on the EKF's angle
        if ms.active:
            i_q = ms.cfg.damping * (w_ref - v_p) / RPM
            out = self.core.hold(meas.i_ab, ms.theta, ms.cfg.current, i_q)
            return self._command(meas.k, out, ms.theta, w_ref, **extra)
        out = self.core.step(meas.i_ab, theta, v_p, x_p, w_ref, load)
        return self._command(meas.k, out, theta, w_ref, **extra)

    def _follow_inductance(self, L: float) -> None:
        """
        Tune the current loops to the estimator's L once it has measured the winding
        (estimation.bridge_fit): a loop tuned to an L 4 x too high rings at rest, and its
        currents' innovations then read as a lost lock (README "Robustness").
        """
        if (hasattr(self.core, 'retune') and math.isfinite(L) and L > 0.0
                and L != self.core.model.L):
            self.core.retune(L)

    def _identify(self, meas, theta: float, x_p: float) -> CommandSample:
        """
        A sample of the d-axis staircase on the frame of its first sample (then turning with
        the plan): no force, the field holds (or carries) the glider; the estimate, its
        bridge not yet fitted, would wander.
        """
        i_d_ref, th = self.staircase.step(x_p, theta)
        out = self.core.hold(meas.i_ab, th, i_d_ref, 0.0)
        return self._command(meas.k, out, th, self.staircase.position, start_up=True)

    def _reference(self, reference, t: float, x_p: float):
        """The reference at t: the motion (x, v, a) for Zhou's designs, else the value."""
        if self.cfg.design != 'pid_position':
            return reference(t, x_p)
        if hasattr(reference, 'motion'):
            return reference.motion(t)
        return (reference(t, x_p), 0.0, 0.0)

    def _home(self, meas, theta: float, v_p: float, x_p: float,
              load: float) -> CommandSample:
        h = self.homing
        out = h.step(meas.i_ab, theta, v_p, x_p, load)
        if h.active:
            return self._command(meas.k, out, theta, h.x_ref, start_up=True)
        if not h.ok:
            self.trip(f'start-up failed: {h.reason}')
            return dataclasses.replace(self.disabled(meas.k, h.x_ref), start_up=True)
        return self._command(meas.k, out, theta, h.x_ref, start_up=True, home_shift=h.shift)

    def _identify_friction(self, meas, theta: float, v_p: float, x_p: float,
                           load: float) -> CommandSample:
        """A sample of the friction run; at its end the hold leaves the friction found out."""
        f = self.friction
        began = f.samples == 0
        x_ref = f.step(x_p, v_p, load)
        # the estimator is told when the run begins and ends (its load walk, DriveEstimator)
        told = {}
        if not f.active:
            told = {'friction_run': False}
        elif began:
            told = {'friction_run': True}
        if not f.active and not f.ok:
            self.trip(f'start-up failed: {f.reason}')
            return dataclasses.replace(self.disabled(meas.k, x_ref), start_up=True, **told)
        if not f.active and self.hold is not None:
            self.hold.friction_current = f.friction / self.model.force_constant
        out = self.core.step(meas.i_ab, theta, v_p, x_p, x_ref, load)
        return self._command(meas.k, out, theta, x_ref, start_up=True, **told)

    @staticmethod
    def _command(k: int, out, theta: float, x_ref: float, **extra) -> CommandSample:
        return CommandSample(k=k, u_ab=out.u_ab, enabled=True, fault='', theta_e=theta,
                             i_d=out.i_d, i_q=out.i_q, i_d_ref=out.i_d_ref,
                             i_q_ref=out.i_q_ref, u_d=out.u_d, u_q=out.u_q,
                             position_ref=x_ref, **extra)
