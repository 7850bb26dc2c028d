"""Scenario metrics of a run, as written to summary.json (units in the key names)."""

import math

import numpy as np

from motor_drive.core.transforms import inverse_clarke, wrap_angle

__all__ = ['summarise', 'summarise_speed', 'sewing_summary', 'segment_final_errors',
           'final_errors_by_reference', 'holding', 'tracking_pp', 'reversals',
           'summarise_tracking']

MOVING_SPEED = 0.01     # m/s: |v| above which the glider counts as moving


def segment_ends(t, r) -> list:
    """Return the last sample of each constant-reference segment lasting >= 5 ms."""
    ends = list(np.flatnonzero(np.abs(np.diff(r)) > 1e-9)) + [len(r) - 1]
    starts = [0] + [e + 1 for e in ends[:-1]]
    return [e for s, e in zip(starts, ends) if t[e] - t[s] >= 5e-3]


def segment_final_errors(t, x, r) -> list:
    """Return |x - r| (m) at the end of each constant-reference segment."""
    return [float(abs(x[e] - r[e])) for e in segment_ends(t, r)]


def final_errors_by_reference(t, x, r) -> dict:
    """Return {reference in mm: largest final error in mm} over the segments at each level."""
    out = {}
    for e in segment_ends(t, r):
        key = f'{1e3 * r[e]:.1f}'
        out[key] = max(out.get(key, 0.0), 1e3 * float(abs(x[e] - r[e])))
    return out


def holding(trace, window: float = 0.02) -> dict:
    """Return d-current, position spread and error over the last ``window`` s (holding)."""
    t = trace['t']
    last = t >= t[-1] - window
    x = trace['x_true'][last]
    return {
        'holding_i_d_a': float(np.mean(trace['i_dq'][last, 0])),
        'standstill_spread_mm': 1e3 * float(np.ptp(x)),
        'standstill_error_mm': 1e3 * float(np.max(np.abs(x - trace['x_ref'][last]))),
        'max_phase_current_step_a': float(np.max(np.abs(np.diff(trace['i_abc_meas'], axis=0)))),
    }


def first_crossing_time(t, y) -> float:
    """Return the first time y changes sign (s), NaN if it never does."""
    idx = np.flatnonzero(np.diff(np.sign(y)) != 0)
    return float(t[idx[0] + 1]) if len(idx) else float('nan')


def summarise(trace, pole_period: float) -> dict:
    """Return the metrics of a trace (see README for definitions)."""
    t = trace['t']
    x, v, r = trace['x_true'], trace['v_true'], trace['x_ref']
    x_hat = trace['x_hat']
    ang_err = wrap_angle(trace['theta_hat'] - trace['theta_true'])
    est_err = x_hat[:, 3] - x
    moving = np.abs(v) >= MOVING_SPEED
    i_ab = trace['i_ab_true']
    i_abc = np.array(inverse_clarke(i_ab[:, 0], i_ab[:, 1]))
    finals = segment_final_errors(t, x, r)
    lost_monitor = bool(np.any(trace['status'] == 2))
    lost_truth = bool(np.any(np.abs(ang_err) > math.pi / 2))
    out = {
        'samples': int(len(t)),
        'duration_s': float(t[-1] - t[0] + (t[1] - t[0])) if len(t) > 1 else 0.0,
        'final_position_error_mm': 1e3 * max(finals) if finals else float('nan'),
        'final_position_errors_mm': [1e3 * e for e in finals],
        'max_position_error_moving_mm': 1e3 * float(np.max(np.abs(est_err[moving])))
        if moving.any() else 0.0,
        'max_position_estimation_error_mm': 1e3 * float(np.max(np.abs(est_err))),
        'angle_error_rms_deg_el': float(np.degrees(np.sqrt(np.mean(ang_err ** 2)))),
        'angle_error_max_deg_el': float(np.degrees(np.max(np.abs(ang_err)))),
        'angle_error_max_moving_deg_el': float(np.degrees(np.max(np.abs(ang_err[moving]))))
        if moving.any() else 0.0,
        'angle_error_max_standstill_deg_el': float(np.degrees(np.max(np.abs(ang_err[~moving]))))
        if (~moving).any() else 0.0,
        'peak_speed_m_s': float(np.max(np.abs(v))),
        'peak_speed_positive_m_s': float(max(np.max(v), 0.0)),
        'peak_speed_negative_m_s': float(min(np.min(v), 0.0)),
        'peak_current_a': float(np.max(np.abs(i_abc))),
        'peak_phase_voltage_v': float(np.max(np.abs(np.array(
            inverse_clarke(trace['u_ab'][:, 0], trace['u_ab'][:, 1]))))),
        'final_load_estimate_n': float(x_hat[-1, 4]),
        'final_load_true_n': float(trace['load_true'][-1]),
        'lock_lost': lost_monitor or lost_truth,
        'lock_lost_declared': lost_monitor,
        'angle_error_exceeded_90deg_el': lost_truth,
        'output_disabled_samples': int(np.sum(trace['enabled'] == 0)),
        'final_position_error_by_reference_mm': final_errors_by_reference(t, x, r),
        'accel_to_decel_switch_s': first_crossing_time(t, trace['i_dq_ref'][:, 1] -
                                                       np.sign(trace['i_dq_ref'][0, 1]) * 1e-6),
        **holding(trace),
    }
    # a real-motor plant (issue 8): winding heating and the EKF's resistance state
    for key, field in (('winding_temperature_end_c', 'temperature_true'),
                       ('resistance_estimate_end_ohm', 'R_hat')):
        if np.isfinite(trace[field][-1]):
            out[key] = float(trace[field][-1])
    return out


RPM = 60.0 / (2.0 * math.pi)      # rpm per rad/s


def summarise_speed(trace, phases: int, load_time: float = -1.0) -> dict:
    """
    Metrics of a speed-controlled run (the HSM, Persson §7.6), speeds in rpm.

    reach: the first time after the last reference step that the speed is within 2 % of
    the step (H1: 20 rpm of 1000; H2: 1 rpm of 50). The last 20 ms give the final mean
    error and the ripple (half peak-to-peak: cogging shows there). With a load step at
    ``load_time``: the dip (lowest speed after it), the recovery (back within 2 % of the
    reference for good) and the load estimate against the applied load at the end.
    """
    t, w, r = trace['t'], trace['v_true'] * RPM, trace['x_ref'] * RPM
    ang_err = np.degrees(np.abs(wrap_angle(trace['theta_hat'] - trace['theta_true'])))
    steps = np.flatnonzero(np.abs(np.diff(r)) > 1e-9)
    k0 = steps[-1] + 1 if len(steps) else 0
    step = abs(r[k0] - (r[k0 - 1] if k0 else 0.0))
    tol = 0.02 * step if step else 1.0
    inside = np.flatnonzero(np.abs(w[k0:] - r[k0:]) <= tol)
    last = t >= t[-1] - 0.02
    i_ab = trace['i_ab_true']
    i_ph = (np.abs(i_ab) if phases == 2
            else np.abs(np.array(inverse_clarke(i_ab[:, 0], i_ab[:, 1]))).T)
    out = {
        'samples': int(len(t)),
        'duration_s': float(t[-1] - t[0] + (t[1] - t[0])) if len(t) > 1 else 0.0,
        'reference_final_rpm': float(r[-1]),
        'reach_time_s': float(t[k0 + inside[0]] - t[k0]) if len(inside) else float('nan'),
        'overshoot_rpm': float(max(np.max((w[k0:] - r[k0:]) * np.sign(r[k0] - (
            r[k0 - 1] if k0 else 0.0))), 0.0)),
        'final_speed_error_rpm': float(np.mean(w[last] - r[last])),
        'speed_ripple_rpm': float(0.5 * np.ptp(w[last])),
        'peak_speed_rpm': float(np.max(np.abs(w))),
        'peak_current_a': float(np.max(i_ph)),
        'i_d_max_after_20ms_a': float(np.max(np.abs(trace['i_dq'][t >= t[0] + 0.02, 0])))
        if t[-1] >= t[0] + 0.02 else float('nan'),
        'angle_error_rms_deg_el': float(np.sqrt(np.mean(ang_err ** 2))),
        'angle_error_max_deg_el': float(np.max(ang_err)),
        'lock_lost': bool(np.any(trace['status'] == 2) or np.any(ang_err > 90.0)),
        'final_load_estimate_nm': float(np.mean(trace['x_hat'][last, 4])),
        'final_load_true_nm': float(np.mean(trace['load_true'][last])),
    }
    if load_time >= 0.0:
        after = t >= load_time
        ref = r[after][0]
        out['speed_dip_rpm'] = float(np.min(w[after]))
        out['angle_error_max_after_load_deg_el'] = float(np.max(ang_err[after]))
        outside = np.flatnonzero(np.abs(w[after] - ref) > 0.02 * abs(ref))
        out['load_recovery_s'] = (float(t[after][outside[-1]] - load_time) if len(outside)
                                  else 0.0)
    return out


STEP_ANGLE = 2.0 * math.pi / 200.0     # rad: a full step of a 200-step motor (1.8 deg)


def sewing_summary(trace) -> dict:
    """
    H5 (Persson §7.6.5): cycles per second (speed reversals / 2), the true turning points
    at each end (deg mech), and lost steps: the position estimate off the true angle by a
    full step (1.8 deg mech) or more at any time.
    """
    t, w, th = trace['t'], trace['v_true'], trace['x_true']
    rev = np.flatnonzero(np.diff(np.sign(w)) != 0)[1:]        # the first is the start
    turns = np.degrees(th[rev])
    hi, lo = turns[w[rev + 1] < 0], turns[w[rev + 1] > 0]
    off = float(np.max(np.abs(trace['x_hat'][:, 3] - th)))
    return {
        'cycles_per_s': float(len(rev) / 2 / (t[-1] - t[0])),
        'upper_turn_deg': [float(hi.min()), float(hi.max())] if len(hi) else None,
        'lower_turn_deg': [float(lo.min()), float(lo.max())] if len(lo) else None,
        'max_position_estimate_error_deg': math.degrees(off),
        'lost_steps': int(off // STEP_ANGLE),
    }


def reversals(t, r) -> list:
    """Times (s) at which the reference position turns back (its speed changes sign)."""
    dr = np.sign(np.diff(r))
    moving = np.flatnonzero(dr != 0)
    turns = moving[1:][dr[moving[1:]] != dr[moving[:-1]]]
    return [float(t[i]) for i in turns]


def tracking_pp(trace, t_initial: float) -> dict:
    """
    Zhou Table 5.1: the peak-to-peak of r - x (mechanical degrees) against the encoder (the
    truth), over the initial dynamic [0, t_initial) ("I") and the running rest ("R").
    """
    t, e = trace['t'] - trace['t'][0], np.degrees(trace['x_ref'] - trace['encoder'])
    out = {'pp_deg_mech': float(np.ptp(e))}
    initial = t < t_initial
    if initial.any() and (~initial).any():
        out['pp_initial_deg_mech'] = float(np.ptp(e[initial]))
    if (~initial).any():
        out['pp_running_deg_mech'] = float(np.ptp(e[~initial]))
    return out


def summarise_tracking(trace, t_initial: float) -> dict:
    """
    The metrics of a position run of the (rotary, two-winding) stepper on a sensor, Zhou
    2018: Table 5.1's p-p figures, the reversal times, and the drive's health.
    """
    t, v = trace['t'], trace['v_true']
    ang_err = wrap_angle(trace['theta_hat'] - trace['theta_true'])
    return {
        'samples': int(len(t)),
        'duration_s': float(t[-1] - t[0] + (t[1] - t[0])) if len(t) > 1 else 0.0,
        **tracking_pp(trace, t_initial),
        'reversals_s': reversals(t, trace['x_ref']),
        'max_position_estimate_error_deg': float(np.degrees(np.max(np.abs(
            trace['x_hat'][:, 3] - trace['x_true'])))),
        'angle_error_rms_deg_el': float(np.degrees(np.sqrt(np.mean(ang_err ** 2)))),
        'angle_error_max_deg_el': float(np.degrees(np.max(np.abs(ang_err)))),
        'peak_speed_rpm': float(RPM * np.max(np.abs(v))),
        'peak_current_a': float(np.max(np.abs(trace['i_ab_true']))),
        'peak_phase_voltage_v': float(np.max(np.abs(trace['u_ab']))),
        'final_load_estimate_nm': float(trace['x_hat'][-1, 4]),
        'final_load_true_nm': float(trace['load_true'][-1]),
        'lock_lost': bool(np.any(trace['status'] == 2)),
        'output_disabled_samples': int(np.sum(trace['enabled'] == 0)),
    }
