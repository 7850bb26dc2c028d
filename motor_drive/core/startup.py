"""
Sensorless start-up: standstill detection, then the EKF initialised from its result.

Persson places the glider by hand (§6.4.3) and names DC alignment and MAM (§5.4) as the
ways to do without; the HSM starts from current pulses (§5.3, §7.4.3). ``detect`` runs
one of them on the simulated plant and returns the
position (an absolute guess: MAM knows theta_e modulo 360 deg el, and the pole pair only
as well as the magnets' irregularity tells them apart) with its 1-sigma spread, or says why
it failed, in which case the drive must not enable.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.errors import ConfigError
from motor_drive.core.standstill.dc_alignment import align, DcAlignmentConfig
from motor_drive.core.standstill.mam import estimate, features, ReferenceTable, SEQUENCE
from motor_drive.core.standstill.mam_physics import MamFrontEnd, MamPhysicsConfig
from motor_drive.core.standstill import pulses
from motor_drive.core.standstill.pulse_physics import PulseFrontEnd, PulsePhysicsConfig

__all__ = ['StartupConfig', 'StartupResult', 'detect', 'mam_result', 'dc_alignment_result',
           'pulses_result',
           'with_homing',
           'Redetection']


@dataclasses.dataclass(frozen=True)
class StartupConfig:
    """How the drive finds its initial position."""

    method: str = dataclasses.field(default='known', metadata=spec(
        choices=('known', 'mam', 'dc_alignment', 'pulses'),
        doc='known: placed by hand (Persson §6.4.3); mam (§5.4); dc_alignment; pulses '
            '(the HSM, §5.3)'))
    table: str = dataclasses.field(default='etel_ild_06-030.csv', metadata=spec(
        doc='MAM reference table in config/mam/'))
    frequency: float = dataclasses.field(default=350e3, metadata=spec('Hz', gt=0.0, le=1e8))
    i_hat: float = dataclasses.field(default=0.010, metadata=spec('A', gt=0.0, le=10.0))
    measurement_time: float = dataclasses.field(default=1e-3, metadata=spec(
        's', gt=0.0, le=10.0, doc='time per MAM measurement (not given in the thesis)'))
    min_polarity_margin: float = dataclasses.field(default=1.5, metadata=spec(
        '', ge=1.0, le=1e6, doc='MAM: below this the 180 deg el choice is refused'))
    max_spread_deg: float = dataclasses.field(default=15.0, metadata=spec(
        'deg el', gt=0.0, le=180.0, doc='MAM: a larger angle spread is refused'))
    mam_seed: int = dataclasses.field(default=0, metadata=spec(
        '', ge=0, le=2 ** 63 - 1, doc='noise of the MAM front end (0: from run.seed)'))
    current_calibration: float = dataclasses.field(default=0.0, metadata=spec(
        's', ge=0.0, le=1.0, doc='first, the output off for this long: the current sensors\' '
        'offsets are the mean of their readings (0: none; beyond the thesis, issue 8)'))
    bridge_identification: float = dataclasses.field(default=0.0, metadata=spec(
        's', ge=0.0, le=10.0, doc='after the calibration (and the detection), hold in place '
        'for this long on a staircase of d-axis currents and fit R and the bridge\'s drop '
        'to it (estimation.bridge_fit; 0: none; beyond the thesis, issue 8)'))
    bridge_identification_levels: tuple[float, ...] = dataclasses.field(
        default=(0.25, 0.5, 1.0, 2.0), metadata=spec(
            'A', gt=0.0, le=100.0, doc='the staircase\'s d-axis currents, in equal steps'))
    bridge_identification_inductance_tolerance: float = dataclasses.field(
        default=0.2, metadata=spec(
            '', ge=0.0, le=10.0, doc='the staircase\'s transients give L too '
            '(estimation.bridge_fit.fit_inductance); the EKF and the current loops take it '
            'only when it differs from the model\'s by more than this fraction. The fit '
            'scatters by 4 % (1 sigma) and reads up to 10 % high on the real-motor profile, '
            'whose winding is 5 % below its datasheet: there the datasheet is the better '
            'value, and a drive told L x 0.3 or x 4 is not (0: always the fit)'))
    bridge_identification_turn: float = dataclasses.field(default=0.0, metadata=spec(
        'deg el', ge=0.0, le=360.0, doc='after the staircase, turn its frame by this much and '
        'back, and fit the current sensors\' gain error to the d-axis voltage '
        '(control.identification; 0: none, 90 or more: all of it; the rotor moves with the '
        'field)'))
    bridge_identification_turn_current: float = dataclasses.field(default=0.0, metadata=spec(
        'A', ge=0.0, le=100.0, doc='the d-axis current while the frame turns (0: the '
        'staircase\'s last level). The turn\'s signal R i grows with it and the error '
        'that friction makes of it (the EMF\'s part along a current that leads the rotor by '
        'the friction\'s load angle) falls with it: their ratio goes as 1 / i^2'))
    bridge_identification_turn_time: float = dataclasses.field(default=0.5, metadata=spec(
        's', gt=0.0, le=10.0, doc='the turn\'s duration, out and back: several periods of '
        'the rotor\'s ringing in the field, which the turn would otherwise excite (the ETEL '
        'glider rings at 12 Hz: after a turn of 0.1 s it still swung, and the EKF restarted '
        '22 mm off; 0.2 s and more are fine)'))
    homing: bool = dataclasses.field(default=False, metadata=spec(
        doc='after detection, find the pole pair at the lower end stop (beyond the thesis)'))
    homing_speed: float = dataclasses.field(default=0.2, metadata=spec(
        'm/s', gt=0.0, le=5.0, doc='reference speed of the homing move'))
    homing_current: float = dataclasses.field(default=1.5, metadata=spec(
        'A', gt=0.0, le=100.0, doc='current limit while homing (pushes on the stop)'))
    homing_timeout: float = dataclasses.field(default=4.0, metadata=spec('s', gt=0.0, le=600.0))
    homing_stall_load: float = dataclasses.field(default=0.5, metadata=spec(
        '', ge=0.0, le=1.0, doc='a stall is also a load estimate of at least this part of the '
        'push 3/2 K_m homing_current over the window: the estimate may creep at the stop '
        '(core.homing; 0: the speed rule alone)'))
    homing_hold: float = dataclasses.field(default=0.0, metadata=spec(
        's', ge=0.0, le=10.0, doc='before the homing move, hold in place on the d-axis '
        'locking current: no force, so a resistance state sees R i_d apart from the EMF '
        '(beyond the thesis; issue 8)'))
    friction_identification: float = dataclasses.field(default=0.0, metadata=spec(
        'm', ge=0.0, le=1.0, doc='after the homing, run this stroke out and back at each of '
        'friction_identification_speeds and fit the dry friction to the load estimate; the '
        'field hold then leaves it out of the held force instead of controller.field_hold.'
        'friction (core.friction_identification; 0: none; beyond the thesis, issue 8)'))
    friction_identification_speeds: tuple[float, ...] = dataclasses.field(
        default=(0.1, 0.05), metadata=spec(
            'm/s', gt=0.0, le=5.0, doc='the run\'s speeds, out and back at each: with two or '
            'more, the part of the load estimate that grows with the speed (its lag behind a '
            'load that changes along the stroke, a viscous friction off the model\'s) is '
            'fitted apart from the dry friction'))
    redetect: bool = dataclasses.field(default=False, metadata=spec(
        doc='a lost lock triggers a new detection once the glider is at rest (then homing '
            'again if configured) and the drive resumes'))
    redetect_attempts: int = dataclasses.field(default=5, metadata=spec(
        '', ge=1, le=1000, doc='re-detections allowed per run'))
    pulse_estimate: str = dataclasses.field(default='table', metadata=spec(
        choices=('table', 'atan'), source='Persson (5.10) / (5.9)',
        doc='pulses: the 50-point reference look-up (S-HSM2) or atan2 (S-HSM1)'))
    pulse_table: str = dataclasses.field(default='sonceboz_6600_20.csv', metadata=spec(
        doc='pulses: reference table in config/pulses/'))
    pulse_voltage: float = dataclasses.field(default=40.0, metadata=spec(
        'V', gt=0.0, le=1e3, source='Persson §5.2.3 (presumed for §5.3)'))
    pulse_time: float = dataclasses.field(default=0.1e-3, metadata=spec(
        's', gt=0.0, le=0.1, source='Persson §5.2.3 (presumed for §5.3)'))
    pulse_slot: float = dataclasses.field(default=1e-3, metadata=spec(
        's', gt=0.0, le=1.0, doc='pulses: time per pulse with the current\'s decay (assumed)'))
    redetect_delay: float = dataclasses.field(default=0.1, metadata=spec(
        's', gt=0.0, le=600.0, doc='after a lost lock (and between attempts): output off, '
        'the glider comes to rest'))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.redetect and self.method not in ('mam', 'pulses'):
            # DC alignment would command the loop in the middle of a run; known has no
            # detection to repeat
            raise ConfigError(f'startup.redetect = true needs startup.method = mam or '
                              f'pulses, not {self.method!r}')
        if self.friction_identification and not self.friction_identification_speeds:
            raise ConfigError('startup.friction_identification needs at least one speed in '
                              'startup.friction_identification_speeds')


@dataclasses.dataclass(frozen=True)
class StartupResult:
    """Outcome of the standstill detection (the graph carries it as msg StandstillResult)."""

    ok: bool
    reason: str
    method: str
    position: float           # m, absolute guess
    position_std: float       # m
    theta_e: float            # rad
    polarity_resolved: bool
    measurements: int
    duration: float           # s, of the detection
    travel: float             # m
    homing_duration: float = 0.0    # s, of every homing move (core.homing); 0 without
    homing_shift: float = 0.0       # m, whole periods added to the detected position


def mam_result(cfg: StartupConfig, u: dict, table: ReferenceTable, model) -> StartupResult:
    """Turn the six MAM amplitudes ``u[(phase, sign)]`` (V) into a start-up result."""
    e = estimate(table, features(u), margin_min=cfg.min_polarity_margin)
    spread = math.degrees(e.spread)
    reason = ''
    if not e.polarity_resolved:
        reason = f'polarity margin {e.polarity_margin:.2f} < {cfg.min_polarity_margin}'
    elif spread > cfg.max_spread_deg:
        reason = f'angle spread {spread:.1f} deg el > {cfg.max_spread_deg}'
    # the absolute position is uncertain by whole periods; the EKF only needs theta_e to
    # be right, so P0 gets the angle spread (at least one table spacing)
    step = float(table.positions[1] - table.positions[0])
    std = max(e.spread / model.p, step)
    return StartupResult(not reason, reason, 'mam', e.position, std, e.theta_e,
                         e.polarity_resolved, len(SEQUENCE), len(SEQUENCE) * cfg.measurement_time,
                         0.0)


def dc_alignment_result(theta_e: float, duration: float, model,
                        travel: float = math.nan) -> StartupResult:
    """
    The start-up result of a DC alignment: theta_e is known, the pole pair is not.

    Take the position with that angle nearest to the start guess, the centre of the travel
    (like MAM's worst case); 0.2 mm covers the settling error.
    """
    centre = 0.5 * (model.x_min + model.x_max)
    n = round((centre - theta_e / model.p) / model.pole_period)
    pos = theta_e / model.p + n * model.pole_period
    return StartupResult(True, '', 'dc_alignment', pos, 0.2e-3, theta_e, True, 0, duration,
                         travel)


# the thesis's spreads (S-HSM2, S-HSM1) as the EKF's initial angle uncertainty
PULSE_SIGMA = {'table': math.radians(6.47), 'atan': math.radians(22.4)}


def pulses_result(cfg: StartupConfig, peaks: dict, table, model,
                  saturated: float = math.inf) -> StartupResult:
    """Turn the four pulse peaks ``peaks[(phase, sign)]`` (A) into a start-up result."""
    n = len(pulses.RESET) + len(pulses.SEQUENCE)
    try:
        d_a, d_b = pulses.deltas(peaks, saturated)
    except ConfigError as exc:
        return StartupResult(False, str(exc), 'pulses', math.nan, math.nan, math.nan, False,
                             n, n * cfg.pulse_slot, 0.0)
    theta = (pulses.table_angle(table, d_a, d_b) if cfg.pulse_estimate == 'table'
             else pulses.atan_angle(d_a, d_b))
    # theta_e only: the rotor angle within the first electrical period (Persson §4.9)
    return StartupResult(True, '', 'pulses', theta / model.p,
                         PULSE_SIGMA[cfg.pulse_estimate] / model.p, theta, True, n,
                         n * cfg.pulse_slot, 0.0)


def detect(cfg: StartupConfig, plant, model, mam_cfg: MamPhysicsConfig = None,
           table=None, rng=None, dc_cfg: DcAlignmentConfig = None,
           pulse_cfg: PulsePhysicsConfig = None) -> StartupResult:
    """
    Run the configured detection on ``plant``; a MAM reading of a moving glider is refused
    by the plant's front end (ConfigError), as inverter_sim's ~/mam_measure refuses it.
    """
    # the detector claims the command authority first, and a claim cuts the output
    # (inverter_sim's set_owner): the drive's first sample after it sees the output off
    plant.apply((0.0, 0.0), False)
    if cfg.method == 'mam':
        if mam_cfg is None or table is None:
            raise ConfigError('MAM start-up needs the motor\'s "mam" section and a table')
        fe = MamFrontEnd(mam_cfg, model.pole_period, rng)
        u = {k: plant.mam_measure(fe, k[0], cfg.frequency, cfg.i_hat, k[1]) for k in SEQUENCE}
        return mam_result(cfg, u, table, model)
    if cfg.method == 'pulses':
        fe = PulseFrontEnd(pulse_cfg or PulsePhysicsConfig(), plant.model.params, rng)
        peaks = pulses.run_pulses(lambda ph, s, u, T: plant.pulse_measure(fe, ph, s, u, T),
                                  cfg.pulse_voltage, cfg.pulse_time)
        return pulses_result(cfg, peaks, table, model, fe.cfg.saturation_current)
    if cfg.method == 'dc_alignment':
        r = align(plant, dc_cfg or DcAlignmentConfig(), model)
        return dc_alignment_result(r.theta_e, r.duration, model, r.travel)
    raise ConfigError(f'startup.method = {cfg.method!r}: nothing to detect')


def with_homing(result: StartupResult, homings) -> StartupResult:
    """
    Return the start-up result including its homing (the first of ``homings``, a list of
    core.homing.Homing); homing_duration is that of every homing move of the run.
    """
    if result is None or not homings or not result.ok:
        return result
    first = homings[0]
    reason = 'homing did not end' if first.active else first.reason
    return dataclasses.replace(result, ok=first.ok, reason=reason,
                               homing_duration=sum(h.duration for h in homings),
                               homing_shift=first.shift)


class Redetection:
    """
    When a lost lock triggers a new standstill detection (``startup.redetect``).

    The controller has cut the output (a lost lock is a fault), so the glider comes to
    rest; ``redetect_delay`` after the loss, and again after every refused attempt (MAM
    refuses while the glider still moves), ``due`` says to detect, up to
    ``redetect_attempts`` times per run.
    """

    def __init__(self, cfg: StartupConfig, T_s: float) -> None:
        self.delay = max(1, int(round(cfg.redetect_delay / T_s)))
        self.left = cfg.redetect_attempts
        self.lost_since = None
        self.attempts = 0

    def due(self, k: int, lost: bool) -> bool:
        """Return whether to detect at sample k, given whether the lock is lost there."""
        if not lost:
            self.lost_since = None
            return False
        if self.lost_since is None:
            self.lost_since = k
        if self.left > 0 and k - self.lost_since >= self.delay:
            self.left -= 1
            self.attempts += 1
            self.lost_since = k           # the next attempt, if needed, one delay later
            return True
        return False
