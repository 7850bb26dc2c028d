"""
Sensorless homing: find the pole pair at the lower end stop (beyond the thesis).

MAM and DC alignment know theta_e, but not which electrical period the glider is in. The
end stop is an index (Persson §4.9 asks for one): drive towards it at ``homing_speed`` with
``homing_current``, detect the stall while the reference is beyond the estimate (the
position estimate moved less than 40 um in the last 20 ms, i.e. a mean speed below 2 mm/s,
or the load estimate carried at least half the push all along), then shift the estimate by
the whole periods that put it on x_min. The load rule is for the estimate that creeps at the
stall: any q-axis voltage the model misses reads as a speed there (0.1 V: 13 mm/s), but the
force balance of the EKF's model, m dv/dt = 3/2 K_m i_q - K_f v - F_L, puts the push on the
load whatever the speed estimate does. A whole-period shift leaves
theta_e, and so the EKF's dynamics, unchanged. With ``homing_hold`` the move starts after a
hold in place on the d-axis locking current (6.46): an EKF resistance state converges while
R i_d and the EMF (on q) are apart, before the stall puts R i_q on the EMF's axis.

``Homing.step`` runs one sample; the drive controller owns it (DriveController), so the
in-process runner and the position_controller node home the same way.
"""

import collections
import dataclasses

from motor_drive.core.control.output import ControlOutput
from motor_drive.core.control.position import ControllerConfig, PositionController

__all__ = ['Homing', 'STALL_SPEED', 'STALL_TIME', 'LEAD_MAX']

# The mean speed over the window, not each sample's: at the stop the speed estimate's noise
# (about 2 mm/s rms) would hold a per-sample test off for up to a second
STALL_SPEED = 2e-3      # m/s: a mean speed below this ...
STALL_TIME = 0.02       # s: ... over this window counts as stalled
LEAD_MAX = 5e-3         # m: the reference runs at most this far beyond the estimate
PUSHING = 2e-3          # m: reference beyond the estimate by this: pushing on the stop


class Homing:
    """
    The homing move of a StartupConfig, one sample per ``step``.

    State: ``active`` until it ends; then ``ok``, ``reason``, ``shift`` (m, whole pole
    periods to add to the position estimate) and ``samples`` (its duration).
    """

    def __init__(self, startup, model, controller_cfg: ControllerConfig, T_s: float,
                 u_max: float) -> None:
        self.cfg = startup
        self.model = model
        # no load feed-forward: the end stop's force is the load the move looks for
        cfg = dataclasses.replace(controller_cfg, i_max=startup.homing_current,
                                  load_feedforward=False,
                                  hold_current=min(controller_cfg.hold_current,
                                                   startup.homing_current))
        self.core = PositionController(model, cfg, T_s, u_max)
        self.T_s = T_s
        self.n_still = int(round(STALL_TIME / T_s))
        self.n_max = int(round(startup.homing_timeout / T_s))
        self.n_hold = int(round(startup.homing_hold / T_s))
        self.x_ref = None
        self.window = collections.deque(maxlen=self.n_still + 1)   # x_hat while pushing
        self.samples = 0
        self.active = True
        self.ok = False
        self.reason = ''
        self.shift = 0.0

    def step(self, i_ab, theta_e: float, v_hat: float, x_hat: float,
             load: float = 0.0) -> ControlOutput:
        """
        Return the command of this sample; end the move on a stall or the timeout. ``load``
        is the EKF's load estimate F_L (N).
        """
        self.samples += 1
        if self.x_ref is None:
            self.x_ref = x_hat
        if self.samples <= self.n_hold:       # r = the held position: i_q ~ 0, i_d locking
            return self.core.step(i_ab, theta_e, v_hat, x_hat, self.x_ref)
        # the reference runs ahead at homing_speed, at most LEAD_MAX beyond the estimate
        self.x_ref = max(self.x_ref - self.cfg.homing_speed * self.T_s, x_hat - LEAD_MAX)
        out = self.core.step(i_ab, theta_e, v_hat, x_hat, self.x_ref)
        if self.x_ref < x_hat - PUSHING:
            self.window.append((x_hat, load))
        else:
            self.window.clear()
        if self.stalled():
            n = round((x_hat - self.model.x_min) / self.model.pole_period)
            self.finish(True, '', -n * self.model.pole_period)
        elif self.samples >= self.n_max:
            self.finish(False, f'homing: no stall within {self.cfg.homing_timeout} s')
        return out

    def stalled(self) -> bool:
        """
        Pushing for the whole window, and moved less than STALL_SPEED * STALL_TIME or held
        off by a load of at least ``homing_stall_load`` of the push (towards -x: F_L < 0)
        all along.
        """
        if len(self.window) < self.window.maxlen:
            return False
        still = abs(self.window[-1][0] - self.window[0][0]) < STALL_SPEED * STALL_TIME
        push = self.cfg.homing_stall_load * self.model.force_constant * self.cfg.homing_current
        return still or (push > 0.0 and all(load <= -push for _, load in self.window))

    def finish(self, ok: bool, reason: str, shift: float = 0.0) -> None:
        self.active, self.ok, self.reason, self.shift = False, ok, reason, shift

    @property
    def duration(self) -> float:
        """Time spent homing (s)."""
        return self.samples * self.T_s
