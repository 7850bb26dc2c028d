"""Per-sample record of a run (in-process or read back from a bag) as numpy arrays."""

import numpy as np

__all__ = ['Trace', 'FIELDS']

# name -> number of columns
FIELDS = {
    't': 1, 'i_abc_meas': 3, 'u_ab': 2, 'x_true': 1, 'v_true': 1, 'theta_true': 1,
    'i_ab_true': 2, 'load_true': 1, 'temperature_true': 1, 'x_hat': 5, 'R_hat': 1,
    'L_hat': 1,
    'theta_hat': 1, 'innovation': 2, 'nis': 1, 'status': 1,
    'x_ref': 1, 'u_cmd': 2, 'enabled': 1, 'i_dq': 2, 'i_dq_ref': 2,
    'encoder': 1, 'mrps': 1, 'x_sensor': 1,
}


class Trace:
    """Fixed-size arrays filled sample by sample; ``n`` shrinks to the samples recorded."""

    def __init__(self, n: int) -> None:
        self.data = {k: np.full((n, c), np.nan) for k, c in FIELDS.items()}
        self.n = 0
        self.startup = None     # StartupResult of the run's standstill detection, if any
        self.start_up_samples = 0   # samples of the start-up sequence (homing), not recorded
        self.redetections = []      # (sample k, StartupResult) after a lost lock
        self.friction = None        # N: the start-up's friction run found this, if it ran

    def __getitem__(self, name: str) -> np.ndarray:
        a = self.data[name][:self.n]
        return a[:, 0] if a.shape[1] == 1 else a

    def record(self, meas, truth, est, cmd) -> None:
        """Store one sample from the core records."""
        i = self.n
        d = self.data
        d['t'][i] = meas.t
        d['i_abc_meas'][i, :len(meas.i_abc)] = meas.i_abc     # NaN in c for two phases
        d['u_ab'][i] = meas.u_ab
        d['encoder'][i] = meas.encoder_position
        d['mrps'][i] = meas.mrps_angle
        d['x_true'][i] = truth.position
        d['v_true'][i] = truth.velocity
        d['theta_true'][i] = truth.theta_e
        d['i_ab_true'][i] = truth.i_ab
        d['load_true'][i] = truth.load_force
        d['temperature_true'][i] = truth.winding_temperature
        d['x_hat'][i] = est.x
        d['theta_hat'][i] = est.theta_e
        d['innovation'][i] = est.innovation
        d['nis'][i] = est.nis
        d['R_hat'][i] = est.resistance
        d['L_hat'][i] = est.inductance
        d['x_sensor'][i] = est.sensor_position
        d['status'][i] = est.status
        d['x_ref'][i] = cmd.position_ref
        d['u_cmd'][i] = cmd.u_ab
        d['enabled'][i] = cmd.enabled
        d['i_dq'][i] = (cmd.i_d, cmd.i_q)
        d['i_dq_ref'][i] = (cmd.i_d_ref, cmd.i_q_ref)
        self.n += 1

    def to_npz(self, path) -> None:
        """Save the recorded samples."""
        np.savez_compressed(path, **{k: v[:self.n] for k, v in self.data.items()})
