"""
Holding at rest on a current vector fixed in the stator frame, as a stepper holds (issue 8).

At rest the EMF carries no position (Persson §4.10), so any voltage the drive's model misses
(a bridge loss, a resistance, a sensor gain) reads as a speed: the estimate creeps, and the
position loop, which follows the estimate, drags the glider along, 8 mm per 0.06 V q-axis
error and second on the ETEL motor (error / K_m). Persson's locking current (6.46) does not
stop this: its d axis turns with the estimated angle. Here, once the approach has settled,
the current vector is frozen in the stator frame with a d-axis current added: the glider
sits in the field's well (stiffness 3/2 K_m p i_d, 3.5 kN/m at 1.5 A), where it is, whatever
the estimate does; and the estimator is told that it is held there (``DriveEstimator.hold``).
The hold ends when the reference moves.

The held force is the loop's, load feed-forward included. The EKF has no dry friction
(Persson (6.21): viscous only), so while the glider moves its load estimate carries the
friction against the motion, and the feed-forward pushes it: friction compensation. At rest
dry friction only resists; pushing it on would keep the glider sliding (a push equal to the
sliding friction leaves the speed as it is). So a known ``friction`` is taken out of the
frozen force, against the last move (the last estimated speed beyond ``move_speed``), as
much of it as the load estimate still carries: once the glider stops, stuck or short of the
hold's window, the estimate relaxes towards the force the loop pushes, and what it has given
back since the last move is no longer in the frozen force; given back more, the glider creeps
back and the estimate carries the friction the other way (``_friction_left``).

Friction that sticks holds the glider wherever the approach left it, anywhere the well's pull
stays below the breakaway force: up to friction / stiffness from the well's centre, 2.9 mm at
10 N and 1.5 A, and on the real motor the glider sticks and slips on the approach while the
estimate moves on. So the held force is dithered, as drives with stiction are (Armstrong-
Helouvry, Dupont, Canudas de Wit, Automatica 30(7), 1994): a sine larger than the
friction keeps the glider sliding into the well, and it fades out so that the glider settles
at the centre.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec

__all__ = ['FieldHoldConfig', 'FieldHold']


@dataclasses.dataclass(frozen=True)
class FieldHoldConfig:
    """When the drive freezes its current vector at rest, and with what locking current."""

    enabled: bool = dataclasses.field(default=False, metadata=spec(
        doc='beyond the thesis: hold at rest on a stator-fixed current vector'))
    settle_time: float = dataclasses.field(default=0.02, metadata=spec(
        's', gt=0.0, le=10.0, doc='the reference constant and the approach settled this long'))
    window: float = dataclasses.field(default=1e-4, metadata=spec(
        'm or rad', gt=0.0, le=1.0, doc='settled: |r - x_hat| below this ...'))
    speed: float = dataclasses.field(default=5e-3, metadata=spec(
        'm/s or rad/s', gt=0.0, le=10.0, doc='... and |v_hat| below this'))
    move_speed: float = dataclasses.field(default=0.01, metadata=spec(
        'm/s or rad/s', gt=0.0, le=10.0,
        doc='a move, whose friction the hold leaves out: |v_hat| above this, beyond the '
            'estimate\'s noise at rest (+-5 mm/s on the real motor)'))
    current: float = dataclasses.field(default=1.5, metadata=spec(
        'A', gt=0.0, le=100.0, source='Persson (6.46)',
        doc='d-axis locking current added to the held force current'))
    position_std: float = dataclasses.field(default=2e-5, metadata=spec(
        'm or rad', gt=0.0, le=1.0, doc='how well the estimator is told the held position'))
    friction: float = dataclasses.field(default=0.0, metadata=spec(
        'N or N m', ge=0.0, le=1e4,
        doc='the axis\'s dry friction, left out of the held force (it only resists at rest)'))
    dither: float = dataclasses.field(default=2.5, metadata=spec(
        '1', ge=0.0, le=10.0,
        doc='amplitude of the held force\'s dither at entry, in multiples of friction'))
    dither_frequency: float = dataclasses.field(default=50.0, metadata=spec(
        'Hz', gt=0.0, le=1e4,
        doc='above the well\'s own frequency (11 Hz: ETEL, 1.5 A), below the current loop'))
    dither_time: float = dataclasses.field(default=0.5, metadata=spec(
        's', gt=0.0, le=100.0, doc='the dither fades linearly to zero over this long'))
    dither_current: float = dataclasses.field(default=0.0, metadata=spec(
        'A', ge=0.0, le=100.0,
        doc='d-axis locking current while the dither runs, if above current: a stiffer well'))

    def __post_init__(self) -> None:
        check_fields(self)


class FieldHold:
    """
    The hold's state machine: following the estimate, or holding a frozen current vector.

    ``step`` returns 'enter' on the sample the hold begins, 'leave' on the one it ends,
    else ''; while ``active``, ``theta``, ``i_d_ref`` and ``i_q_ref`` are the frozen vector,
    ``i_q_ref`` dithered over the first ``dither_time`` when a friction is known.
    """

    def __init__(self, cfg: FieldHoldConfig, T_s: float, force_constant: float,
                 i_max: float = math.inf) -> None:
        self.cfg = cfg
        self.i_max = i_max          # A: the dither stays within the loop's force current
        self.n_settle = max(1, round(cfg.settle_time / T_s))
        self.force_constant = force_constant
        self.friction_current = cfg.friction / force_constant
        self.direction = 0.0        # sign of the last estimated speed beyond cfg.move_speed
        self.load_moving = math.nan     # the load estimate then
        self.T_s = T_s
        self.reset()

    def reset(self) -> None:
        """Follow the estimate again (after a fault, or before enabling)."""
        self.active = False
        self.count = 0
        self.x_ref = math.nan
        self.position = self.theta = self.i_d_ref = self.i_q_ref = self.i_q_held = math.nan
        self.n_held = 0             # samples since the hold began
        self.dithering = False

    def step(self, x_ref: float, x_p: float, v_p: float, theta: float, i_q: float,
             load: float = 0.0) -> str:
        """
        Update with sample k's reference, estimate, the loop's force current i_q (A) and the
        load estimate (N or N m).
        """
        if self.active:
            if x_ref == self.x_ref:
                self._dither()
                return ''
            self.reset()
            self.x_ref = x_ref
            return 'leave'
        c = self.cfg
        if abs(v_p) >= c.move_speed:
            self.direction = math.copysign(1.0, v_p)
            self.load_moving = load
        settled = x_ref == self.x_ref and abs(x_ref - x_p) < c.window and abs(v_p) < c.speed
        self.count = self.count + 1 if settled else 0
        self.x_ref = x_ref
        if self.count < self.n_settle:
            return ''
        # the force current that balances the load where the glider is now, plus the lock
        self.active = True
        self.position, self.theta = x_p, theta
        self.i_q_ref = self.i_q_held = i_q - self.direction * self._friction_left(load)
        self.dithering = bool(c.dither and self.friction_current)
        self.i_d_ref = max(c.current, c.dither_current) if self.dithering else c.current
        return 'enter'

    def _friction_left(self, load: float) -> float:
        """
        The friction current the load estimate still carries against the last move: all of
        it less what the estimate has given back since, down to all of it the other way
        (-friction to friction). On the real motor (the load walk scheduled by the speed,
        the 3.5 A well, the friction found by the start-up's run) the glider overshot the
        table's target by 0.3 mm and stuck; before the hold began the estimate fell by
        4.0-4.2 N, about the 3.6-4.4 N of friction the run had found, and taking all of that
        out of the frozen force left the glider 0.73-0.78 mm short (seeds 3 and 4 of the
        holding sweep; 0.10 and 0.17 mm with what is left, README "Holding"). On the tanh
        law the glider can creep back slower than ``move_speed``: on the exact model (seed
        2, the table) the estimate fell by 6.1 N, the friction's 3 N released and turned,
        and the hold left 0.39 mm short with none of it put back.
        """
        if not math.isfinite(self.load_moving):
            return self.friction_current
        given_back = self.direction * (self.load_moving - load) / self.force_constant
        f = self.friction_current
        return min(max(f - given_back, -f), f)

    def _dither(self) -> None:
        """The held force current, dithered by a sine that fades out (friction known only)."""
        if not self.dithering:
            return
        c = self.cfg
        self.n_held += 1
        t = self.n_held * self.T_s
        fade = max(0.0, 1.0 - t / c.dither_time)
        i_q = self.i_q_held + c.dither * self.friction_current * fade * math.sin(
            2 * math.pi * c.dither_frequency * t)
        self.i_q_ref = min(max(i_q, -self.i_max), self.i_max)
        if not fade:
            # settled in the well: the stick holds the glider on the hold's own current
            self.dithering = False
            self.i_d_ref = c.current
