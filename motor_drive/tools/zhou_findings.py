"""
Zhou 2018's findings beside Table 5.1: the EKF fusion of the MRPS with the back-EMF angle
(§3.3, Fig. 3.5) and the detent seen in the estimated torque (§5.6.2, Fig. 5.20).

Fusion: the stepper turns at -300 rpm on the encoder (Zhou ran it open loop; here the
position loop holds the speed); its measurements are replayed through Zhou's dq filter with
the position rows [MRPS + LRHC, back-EMF] (R_MRPS = 1, R_emf = 0.1 / 0.5 / 1), through the
back-EMF row alone, and the MRPS row alone; each estimate's p-p error against the encoder.
"""

import dataclasses
import math

import numpy as np

from motor_drive.core.estimation.dq_kalman import DqKalman
from motor_drive.core.estimation.position_sensor import PositionSensor
from motor_drive.core.scenario import build_blocks, load_scenario
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['record', 'replay', 'fusion', 'detent']

SETTLE = 0.2        # s: the speed and the filter settled before the p-p window


def record(cfg) -> list:
    """Run the drive in-process (the loop of run_in_process); return its measurements."""
    plant, est, controller, reference = build_blocks(cfg)
    out = []
    for _ in range(cfg.n_samples):
        meas = plant.measure()
        cmd = controller.step(meas, est.step(meas), reference)
        plant.apply(cmd.u_ab, cmd.enabled)
        plant.advance()
        out.append(meas)
    return out


def replay(cfg, samples: list, source: str, r_emf_deg2: float = 0.1, order: int = 0) -> tuple:
    """
    Zhou's filter over recorded samples with the position rows of ``source``
    (position_sensor: mrps_lrhc+back_emf, back_emf or mrps_lrhc), R_emf (deg^2) and the
    MRPS compensated to harmonic ``order`` (0: aligned only, as Zhou's fusion came before
    LRHC); returns (estimate - encoder, back-EMF angle - encoder) per sample (rad).
    """
    ps = dataclasses.replace(cfg.position_sensor, source=source, emf_std=math.sqrt(r_emf_deg2),
                             lrhc_order=order)
    sensor = PositionSensor(ps, cfg.inverter.T_s, cfg.mrps.name, cfg.motor.name,
                            cfg.drive_model)
    kf = DqKalman(cfg.drive_model, cfg.ekf, cfg.drive_T_s, samples[0].encoder_position)
    err, err_emf = [], []
    for m in samples:
        sensor.read(m, float(kf.kf.x[2]))
        kf.update(m.i_ab, sensor.rows)
        err.append(float(kf.kf.x[3]) - m.encoder_position)
        x_emf = sensor.emf.angle if sensor.emf is not None else math.nan
        err_emf.append(x_emf - m.encoder_position)
        kf.predict(m.u_ab)
    return np.array(err), np.array(err_emf)


def _pp_deg(t, e) -> float:
    keep = (t >= SETTLE) & np.isfinite(e)
    return math.degrees(float(np.ptp(e[keep])))


def fusion(scenario: str = 'z_sinusoid') -> dict:
    """Fig. 3.5: fused p-p (deg mech) per R_emf, and the single-sensor references."""
    cfg = load_scenario(resolve_scenario(scenario), {
        'position_sensor': {'source': 'encoder'}, 'run': {'duration': 1.0},
        'reference': {'kind': 'speed_steps', 'positions': [-31.416, -31.416], 'period': 10.0}})
    samples = record(cfg)
    t = np.array([m.t for m in samples])
    out = {}
    for r_emf in (0.1, 0.5, 1.0):
        err, err_emf = replay(cfg, samples, 'mrps_lrhc+back_emf', r_emf)
        out[f'fused_R_emf_{r_emf:g}_pp_deg_mech'] = _pp_deg(t, err)
    out['back_emf_angle_pp_deg_mech'] = _pp_deg(t, err_emf)
    out['filter_on_back_emf_pp_deg_mech'] = _pp_deg(t, replay(cfg, samples, 'back_emf')[0])
    out['filter_on_mrps_pp_deg_mech'] = _pp_deg(t, replay(cfg, samples, 'mrps_lrhc')[0])
    # beyond the thesis: the MRPS through LRHC first, then fused
    full = replay(cfg, samples, 'mrps_lrhc+back_emf', 0.1, cfg.position_sensor.lrhc_order)
    out['fused_lrhc_R_emf_0.1_pp_deg_mech'] = _pp_deg(t, full[0])
    return out


def detent(scenario: str = 'z_sinusoid', rpm: float = 100.0) -> dict:
    """Fig. 5.20: the estimated load torque at 100 rpm over T_fund = 60 / rpm s."""
    from scipy.signal import find_peaks
    from motor_drive.core.scenario import run_in_process
    w = rpm * 2 * math.pi / 60
    cfg = load_scenario(resolve_scenario(scenario), {
        'position_sensor': {'source': 'encoder'}, 'run': {'duration': 0.5 + 60 / rpm},
        'reference': {'kind': 'speed_steps', 'positions': [w, w], 'period': 100.0}})
    trace = run_in_process(cfg)
    t, tau = trace['t'], trace['x_hat'][:, 4]
    window = t >= t[-1] - 60 / rpm                  # one revolution, settled
    tau = tau[window] - tau[window].mean()
    spectrum = np.abs(np.fft.rfft(tau))
    # the sample spacing per revolution: harmonic n of the revolution is bin n
    order = int(np.argmax(spectrum[1:]) + 1)
    per_electrical = len(tau) / cfg.motor.pole_pairs
    peaks, _ = find_peaks(tau, distance=int(0.5 * per_electrical),
                          prominence=0.5 * np.std(tau))
    return {'rpm': rpm, 'window_s': 60 / rpm, 'peaks': int(len(peaks)),
            'dominant_order_per_rev': order,
            'order_50_amplitude_nm': float(2 * spectrum[50] / len(tau)),
            'order_200_amplitude_nm': float(2 * spectrum[200] / len(tau))}
