"""
Dry friction from a commissioning run out and back (beyond the thesis; issue 8).

Persson's model (6.21) has viscous friction only, so in motion the EKF's load estimate
carries the axis's dry friction against the motion, F_L = F(x) + F_c sign(v) (a load F_L > 0
opposes +x). At rest the field hold must push F(x) only (control.field_hold): against
friction that creeps, pushing F_c on as well slid the glider 1.5 mm past a held target
(README "Robustness"). One direction cannot tell F_c from a load; the same stroke run both
ways can: a spring, a payload, a table F(x) or gravity is the same both ways, the friction
changes sign. But the estimate lags a load that changes along the stroke by the load walk's
time constant, b v tau for a slope b, and that too changes sign with the motion: at 0.1 m/s
alone, a fit over 10 mm of the holding sweep's table (2.5 N/mm) found none of its 3 N. The
lag grows with the speed, the friction does not; so the stroke runs out and back at two
speeds, and the least-squares fit

    F_L = F(x) + F_c sign(v) + c v,   F(x) a table linear between KNOTS + 1 knots

over each leg from 30 % of its stroke on, where the speed estimate is within 25 % of the
leg's (the loop has settled to it), sets them apart; c also takes a viscous friction the
model has wrong. Drives commission friction the same way, runs both ways at several
constant speeds. On the real-motor profile it does not yet hold up: the EKF, which has no
dry friction, loses the speed at the reversals (README "Robustness").

``FrictionIdentification.step`` gives each sample's position reference; the drive controller
owns it (DriveController), after the homing and before the scenario's first sample.
"""

import numpy as np

__all__ = ['FrictionIdentification']

SETTLE_TIME = 0.1      # s at the start position after the run: the next move starts at rest
KNOTS = 8              # intervals of the load table fitted over the stroke


class FrictionIdentification:
    """
    The run of a StartupConfig: ``friction_identification`` (m) out and back at each of
    ``friction_identification_speeds``, then a settle; one sample per ``step``.

    State: ``active`` until it ends; then ``ok``, ``reason`` and ``friction`` (N, >= 0).
    """

    def __init__(self, startup, model, T_s: float, force_limit: float) -> None:
        self.stroke = startup.friction_identification
        self.force_limit = force_limit      # N: the loop's force at its current limit
        self.speeds = startup.friction_identification_speeds
        self.model = model
        self.T_s = T_s
        # (samples, speed, out: True / back: False) of each leg
        self.legs = [(max(2, int(round(self.stroke / v / T_s))), v, out)
                     for v in self.speeds for out in (True, False)]
        self.n_total = sum(n for n, _, _ in self.legs) + int(round(SETTLE_TIME / T_s))
        self.start = None          # (x_hat m, direction +-1) when the run began
        self.rows = []             # (x_hat - start m, reference speed m/s, F_L N)
        self.samples = 0
        self.active = True
        self.ok = False
        self.reason = ''
        self.friction = 0.0

    def _begin(self, x_hat: float) -> None:
        # out towards the longer free travel, so that the stroke stays inside it
        m = self.model
        direction = 1.0 if m.x_max - x_hat >= x_hat - m.x_min else -1.0
        if abs((m.x_max if direction > 0 else m.x_min) - x_hat) < self.stroke:
            self.finish(False, f'friction identification: a stroke of {1e3 * self.stroke:g} '
                        f'mm does not fit into the travel from {1e3 * x_hat:.2f} mm')
        self.start = (x_hat, direction)

    def _leg(self, j: int):
        """(leg samples, speed, out, index in the leg) of run sample j; None after the legs."""
        for n, v, out in self.legs:
            if j < n:
                return n, v, out, j
            j -= n
        return None

    def step(self, x_hat: float, v_hat: float, load: float) -> float:
        """Collect this sample's estimate; return its position reference (m)."""
        if self.start is None:
            self._begin(x_hat)
        x0, direction = self.start
        leg = self._leg(self.samples)
        self.samples += 1
        if abs(load) > self.force_limit:
            # no load the run could move is beyond the loop's force: the estimate has lost
            # the glider (on the real motor at a reversal, where the lock monitor missed it)
            self.finish(False, f'friction identification: the load estimate {load:.1f} N is '
                        f'beyond the force limit {self.force_limit:.1f} N: the estimate has '
                        f'lost the glider')
            return x0
        if leg is None:                       # back at the start: settle, then the fit
            if self.samples >= self.n_total and self.active:
                self._fit()
            return x0
        n, v, out, i = leg
        velocity = direction * v if out else -direction * v
        s = i / n                             # the leg's progress, 0..1
        if s >= 0.3 and abs(v_hat - velocity) < 0.25 * v:
            self.rows.append((x_hat - x0, velocity, load))
        return x0 + direction * self.stroke * (s if out else 1.0 - s)

    def _fit(self) -> None:
        rows = np.array(self.rows) if self.rows else np.zeros((0, 3))
        counts = [int(np.sum(np.isclose(rows[:, 1], sense * v)))
                  for v in self.speeds for sense in (1.0, -1.0)]
        need = min(int(0.25 * n) for n, _, _ in self.legs)   # a quarter of the shortest leg
        if min(counts) < need:
            self.finish(False, f'friction identification: the run kept its speed in '
                        f'{counts} samples of its legs (at least {need} each needed): the '
                        f'loop did not follow {list(self.speeds)} m/s')
            return
        # F(x) as a table over the stroke, linear between KNOTS + 1 knots: any load
        # shape that is smooth on that scale (a spring, a table, gravity)
        knots = np.linspace(0.0, self.start[1] * self.stroke, KNOTS + 1)
        if knots[-1] < 0.0:
            knots = knots[::-1]
        table = np.column_stack([np.interp(rows[:, 0], knots, np.eye(KNOTS + 1)[j])
                                 for j in range(KNOTS + 1)])
        columns = [np.sign(rows[:, 1]), table]
        if len(set(self.speeds)) > 1:
            columns.append(rows[:, 1:2])
        coef = np.linalg.lstsq(np.column_stack(columns), rows[:, 2], rcond=None)[0]
        # a negative friction is the fit's noise around none: no friction to leave out
        self.friction = max(0.0, float(coef[0]))
        self.finish(True, '')

    def finish(self, ok: bool, reason: str) -> None:
        self.active, self.ok, self.reason = False, ok, reason

    def describe(self) -> str:
        """The result in words, for the logs."""
        if not self.ok:
            return self.reason
        return (f'friction identification: dry friction {self.friction:.2f} N from a run of '
                f'{1e3 * self.stroke:g} mm out and back at {list(self.speeds)} m/s')

    @property
    def duration(self) -> float:
        """Time spent (s)."""
        return self.samples * self.T_s
