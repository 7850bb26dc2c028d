"""
The simulated sensorless drive behind the CiA 402 device: the core blocks of a scenario
(plant, estimator, controller, start-up), stepped per bus cycle, with the target the host
writes in place of the scenario's profile.
"""

import math

from motor_drive.core.drive import STATUS_TRACKING
from motor_drive.core.scenario import build_blocks, DriveConfig, start_up

__all__ = ['SimulatedAxis', 'IdealAxis']


class SimulatedAxis:
    """``advance(dt, enabled)`` runs the drive's samples of dt; ``target`` is held."""

    def __init__(self, cfg: DriveConfig, trip_current: float = None) -> None:
        self.cfg = cfg
        # the power stage's over-current trip: twice the current the controller may ask for
        self.trip_current = trip_current or 2.0 * cfg.controller.i_max
        self.plant, self.estimator, self.controller, _ = build_blocks(cfg)
        self.startup = start_up(cfg, self.plant, self.estimator, self.controller)
        # the torque the drive reports is the one its model believes it makes (the model is
        # built and validated once, not per sample)
        self.force_constant = cfg.drive_model.force_constant
        self.target = cfg.run.x0
        self.position = self.velocity = self.torque = self.load = 0.0
        self.ekf_status = 0
        self._debt = 0.0                 # s of the bus cycles not yet run as samples

    @property
    def fault(self) -> str:
        """The drive's latched fault ('' if none): the start-up's, the estimator's, ..."""
        return self.controller.fault

    def clear_fault(self) -> None:
        """The host's fault reset: clear the latched fault (it returns if its cause stays)."""
        self.controller.clear()

    def _reference(self, _t: float, _x: float = 0.0) -> float:
        return self.target

    def advance(self, dt: float, enabled: bool) -> None:
        """Run the samples of dt (s); with ``enabled`` false the output stays off."""
        T_s = self.cfg.inverter.T_s
        feedback_sensor = self.cfg.controller.feedback == 'sensor'
        self._debt += dt
        while self._debt >= 0.5 * T_s:
            self._debt -= T_s
            meas = self.plant.measure()
            peak = max(abs(i) for i in meas.i_abc)
            if peak > self.trip_current:
                self.controller.trip(f'over-current: {peak:.2f} A > {self.trip_current:.2f} A')
            est = self.estimator.step(meas)
            if enabled:
                cmd = self.controller.step(meas, est, self._reference)
            else:                       # output off: no integrator winds up meanwhile
                self.controller.core.reset()
                cmd = self.controller.disabled(meas.k)
            on = enabled and cmd.enabled
            self.plant.apply(cmd.u_ab, on)
            self.plant.advance()
            position = est.sensor_position if feedback_sensor else est.x[3]
            if not (math.isfinite(position) and math.isfinite(est.x[2])):
                # the last finite values stay on the bus; the fault says why
                self.controller.trip('position not finite')
                continue
            self.position, self.velocity, self.load = position, est.x[2], est.x[4]
            self.torque = self.force_constant * cmd.i_q if on else 0.0
            self.ekf_status = 1 if est.status == STATUS_TRACKING else 2


class IdealAxis:
    """
    A drive without dynamics (the position is the target at once; never faults): the
    device of the bus benchmark, which must answer a SYNC in far less than the simulated
    drive's milliseconds so that what is measured is the bus and the host.
    """

    fault = ''

    def __init__(self) -> None:
        self.target = self.position = self.velocity = self.torque = self.load = 0.0
        self.ekf_status = 1

    def clear_fault(self) -> None:
        pass

    def advance(self, dt: float, enabled: bool) -> None:
        self.velocity = (self.target - self.position) / dt if enabled and dt > 0 else 0.0
        if enabled:
            self.position = self.target
