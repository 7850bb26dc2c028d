"""summary.json, the PNG plot and the short printed report of a run."""

import json
import pathlib

import numpy as np

from motor_drive.core.metrics import (reversals, sewing_summary, summarise, summarise_speed,
                                      summarise_tracking)
from motor_drive.core.motors.stator_frame import display_unit
from motor_drive.core.transforms import wrap_angle

__all__ = ['write_report', 'format_report', 'startup_summary', 'format_startup']

KEYS = (('final_position_error_mm', 'final position error (worst move)', 'mm'),
        ('max_position_error_moving_mm', 'max position estimation error, moving', 'mm'),
        ('angle_error_rms_deg_el', 'angle estimation error rms', 'deg el'),
        ('angle_error_max_deg_el', 'angle estimation error max', 'deg el'),
        ('peak_speed_m_s', 'peak speed', 'm/s'),
        ('peak_current_a', 'peak phase current', 'A'),
        ('peak_phase_voltage_v', 'peak phase voltage', 'V'),
        ('lock_lost', 'lock lost', ''),
        ('reach_time_s', 'reference reached (within 2 % of the step)', 's'),
        ('overshoot_rpm', 'overshoot', 'rpm'),
        ('final_speed_error_rpm', 'final speed error (mean, last 20 ms)', 'rpm'),
        ('speed_ripple_rpm', 'speed ripple (half peak-to-peak)', 'rpm'),
        ('peak_speed_rpm', 'peak speed', 'rpm'),
        ('i_d_max_after_20ms_a', 'largest |i_d| after 20 ms', 'A'),
        ('speed_dip_rpm', 'speed dip after the load step', 'rpm'),
        ('load_recovery_s', 'back within 2 % after the load step', 's'),
        ('angle_error_max_after_load_deg_el', 'angle error max after the load step', 'deg el'),
        ('final_load_estimate_nm', 'load estimate at the end', 'N m'),
        ('final_load_true_nm', 'load applied at the end', 'N m'),
        ('cycles_per_s', 'sewing machine: cycles per second', '1/s'),
        ('max_position_estimate_error_deg', 'largest |position estimate - true|', 'deg mech'),
        ('lost_steps', 'lost steps (1.8 deg each)', ''),
        ('pp_initial_deg_mech', 'tracking error p-p, initial (Zhou Table 5.1 I)', 'deg mech'),
        ('pp_running_deg_mech', 'tracking error p-p, running (Zhou Table 5.1 R)', 'deg mech'),
        ('winding_temperature_end_c', 'winding temperature at the end', 'degC'),
        ('resistance_estimate_end_ohm', 'resistance estimate at the end', 'ohm'))


def format_report(name: str, summary: dict) -> str:
    """Return the short human-readable report of a run."""
    lines = [f'{name}: {summary["samples"]} samples, {summary["duration_s"]:.3f} s simulated']
    for key, text, unit in KEYS:
        if key not in summary:
            continue
        v = summary[key]
        lines.append(f'  {text:42s} {v:.3f} {unit}' if not isinstance(v, bool)
                     else f'  {text:42s} {v}')
    return '\n'.join(lines)


def startup_summary(r, x0: float, unit: str = 'm') -> dict:
    """The start-up's entry of summary.json from a core.startup.StartupResult."""
    return {'true_x0_m': x0, 'unit': unit, 'method': r.method, 'ok': r.ok, 'reason': r.reason,
            'position_m': r.position,
            'position_std_m': r.position_std, 'theta_e_rad': r.theta_e,
            'polarity_resolved': r.polarity_resolved, 'measurements': r.measurements,
            'duration_s': r.duration, 'homing_s': r.homing_duration,
            'homing_shift_m': r.homing_shift}


def format_startup(su: dict) -> str:
    """One line on the start-up of a run (``summary['startup']``; positions m, or rad)."""
    state = 'ok' if su['ok'] else 'REFUSED: ' + su['reason']
    homing = (f'; homing {su["homing_s"]:.3f} s' if su.get('homing_s') else '')
    # the *_m keys hold the motor's unit of position: m, or rad for the rotary HSM
    scale, unit = display_unit(su.get('unit', 'm'))
    return (f'start-up ({su["method"]}): {state}; detected {scale * su["position_m"]:.2f} '
            f'{unit} +- {scale * su["position_std_m"]:.2f} {unit}, theta_e '
            f'{su["theta_e_rad"]:.3f} rad, {su["measurements"]} measurements, '
            f'{1e3 * su["duration_s"]:.0f} ms{homing} (true start '
            f'{scale * su["true_x0_m"]:.2f} {unit})')


def plot(trace, path, title: str, motor=None, speed: bool = False,
         tracking: bool = False) -> None:
    """
    Write the run's plot: position (or speed, or the tracking error with the reversals
    marked), angle error, currents, voltages, load.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = trace['t'] * 1e3
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    if tracking:        # Zhou Table 5.1: r - x against the encoder, reversals dotted
        ax[0].plot(t, np.degrees(trace['x_ref'] - trace['encoder']), lw=0.8, label='r - x')
        for tr in reversals(trace['t'], trace['x_ref']):
            ax[0].axvline(tr * 1e3, color='grey', lw=0.6, ls=':')
        ax[0].set_ylabel('r - x [deg mech]')
    elif speed:
        rpm = 60.0 / (2.0 * np.pi)
        ax[0].plot(t, trace['x_ref'] * rpm, 'k--', label='reference')
        ax[0].plot(t, trace['v_true'] * rpm, label='true')
        ax[0].plot(t, trace['x_hat'][:, 2] * rpm, ':', label='estimated')
        ax[0].set_ylabel('speed [rpm]')
    else:
        ax[0].plot(t, trace['x_ref'] * 1e3, 'k--', label='reference')
        ax[0].plot(t, trace['x_true'] * 1e3, label='true')
        ax[0].plot(t, trace['x_hat'][:, 3] * 1e3, ':', label='estimated')
        ax[0].set_ylabel('position [mm]')
    ax[0].legend(loc='best')
    ax[1].plot(t, np.degrees(wrap_angle(trace['theta_hat'] - trace['theta_true'])))
    ax[1].set_ylabel('angle error [deg el]')
    ax[2].plot(t, trace['i_abc_meas'], lw=0.6)
    ax[2].plot(t, trace['i_dq_ref'][:, 1], 'k--', lw=0.8, label='i_q ref')
    ax[2].set_ylabel('phase currents [A]')
    ax[2].legend(loc='best')
    u = trace['u_ab']
    ax[3].plot(t, u[:, 0], lw=0.6, label='u_alpha')
    ax[3].plot(t, u[:, 1], lw=0.6, label='u_beta')
    ax[3].set_ylabel('applied voltage [V]')
    ax[3].legend(loc='best')
    ax[4].plot(t, trace['load_true'], label='true')
    ax[4].plot(t, trace['x_hat'][:, 4], label='estimated')
    ax[4].set_ylabel('load torque [N m]' if motor is not None and motor.position_unit == 'rad'
                     else 'load force [N]')
    ax[4].set_xlabel('time [ms]')
    ax[4].legend(loc='best')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(trace, out_dir, cfg, extra: dict = None, make_plot: bool = True) -> dict:
    """
    Write summary.json (and plot.png) to ``out_dir``; return the summary. A run that
    stopped before its second sample has no metrics: its summary says why it stopped.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = _metrics(trace, cfg) if trace.n > 1 else {'samples': trace.n}
    summary = {'scenario': cfg.run.name, 'description': cfg.run.description,
               **metrics, **(extra or {})}
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    if make_plot and trace.n > 1:
        plot(trace, out / 'plot.png', f'{cfg.run.name}: {cfg.run.description}', cfg.motor,
             cfg.controller.design == 'pi_speed', cfg.controller.design == 'pid_position')
    return summary


def _metrics(trace, cfg) -> dict:
    """The metrics of the run's controller design."""
    design = cfg.controller.design
    if design == 'pi_speed':
        metrics = summarise_speed(trace, cfg.motor.phases, cfg.load.step_time)
    elif design == 'pid_position':
        metrics = summarise_tracking(trace, cfg.reference.initial_window)
    else:
        metrics = summarise(trace, cfg.motor.pole_period)
    if cfg.reference.kind == 'sewing':       # no step to reach: the turning points instead
        for key in ('reference_final_rpm', 'reach_time_s', 'overshoot_rpm',
                    'final_speed_error_rpm', 'speed_ripple_rpm'):
            metrics.pop(key)
        metrics.update(sewing_summary(trace))
    return metrics
