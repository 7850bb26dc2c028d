"""
Sensorless homing: find the pole pair at the lower end stop (beyond the thesis).

MAM and DC alignment know theta_e, but not which electrical period the glider is in. The
end stop is an index (Persson §4.9 asks for one): drive towards it at ``homing_speed`` with
``homing_current``, detect the stall (the position estimate moved less than 40 um in the
last 20 ms, i.e. a mean speed below 2 mm/s, while the reference is beyond the stop), then
shift the estimate by the whole periods that put it on x_min. A whole-period shift leaves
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

    def step(self, i_ab, theta_e: float, v_hat: float, x_hat: float) -> ControlOutput:
        """Return the command of this sample; end the move on a stall or the timeout."""
        self.samples += 1
        if self.x_ref is None:
            self.x_ref = x_hat
        if self.samples <= self.n_hold:       # r = the held position: i_q ~ 0, i_d locking
            return self.core.step(i_ab, theta_e, v_hat, x_hat, self.x_ref)
        # the reference runs ahead at homing_speed, at most LEAD_MAX beyond the estimate
        self.x_ref = max(self.x_ref - self.cfg.homing_speed * self.T_s, x_hat - LEAD_MAX)
        out = self.core.step(i_ab, theta_e, v_hat, x_hat, self.x_ref)
        if self.x_ref < x_hat - PUSHING:
            self.window.append(x_hat)
        else:
            self.window.clear()
        if self.stalled():
            n = round((x_hat - self.model.x_min) / self.model.pole_period)
            self.finish(True, '', -n * self.model.pole_period)
        elif self.samples >= self.n_max:
            self.finish(False, f'homing: no stall within {self.cfg.homing_timeout} s')
        return out

    def stalled(self) -> bool:
        """Pushing for the whole window, and moved less than STALL_SPEED * STALL_TIME."""
        return (len(self.window) == self.window.maxlen
                and abs(self.window[-1] - self.window[0]) < STALL_SPEED * STALL_TIME)

    def finish(self, ok: bool, reason: str, shift: float = 0.0) -> None:
        self.active, self.ok, self.reason, self.shift = False, ok, reason, shift

    @property
    def duration(self) -> float:
        """Time spent homing (s)."""
        return self.samples * self.T_s
