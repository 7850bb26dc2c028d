"""
motor_drive_lrhc: fit the LRHC of a low-cost position sensor on your installation (Zhou 2018).

  calibrate  from a slow run with a reference encoder (a bag motor_drive_suite recorded, a
             CSV of encoder_rad, sensor_rad per sample; --scenario runs one in-process,
             e.g. z_lrhc_slow; --simulate
             only turns the digest's sensor model), fit bias + harmonics
             1..k (Zhou (4.1)) on half the samples, validate on the other half, print the
             residual (deg mech and deg el) and the harmonics before/after, plot the error
             spectrum, and write the coefficients (YAML naming the sensor and the motor).
             A fit whose validation residual exceeds +-10 deg el (Zhou Fig. 4.3b) is not
             written unless --force.
"""

import argparse
import math
import pathlib
import sys

import numpy as np
from rosbags.rosbag2 import Reader

from motor_drive.core.errors import ConfigError
from motor_drive.core.estimation.lrhc import fit, RESIDUAL_LIMIT_DEG_EL, wrap_pi
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.core.sensors.mrps import Mrps, MrpsConfig
from motor_drive.tools.bag import typestore
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['calibrate', 'main']

ZHOU_MOTOR = 'Zhou 2018 HSM (assumed data)'     # config/motors/zhou_2018_hsm.yaml


def simulated_run(path: pathlib.Path, revolutions: float = 2.0, n: int = 40000,
                  seed: int = 1) -> pathlib.Path:
    """Write the CSV of a slow run of the simulated sensor (core.sensors.mrps)."""
    theta = np.linspace(0.0, 2 * math.pi * revolutions, n, endpoint=False)
    mrps = Mrps(MrpsConfig(), np.random.default_rng(seed))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([theta, [mrps.read(t) for t in theta]]), delimiter=',',
               header='encoder_rad,sensor_rad', fmt='%.9f')
    return path


def scenario_run(name: str, path: pathlib.Path) -> tuple:
    """Run a calibration scenario in-process; write its (encoder, MRPS) samples as CSV."""
    cfg = load_scenario(resolve_scenario(name))
    if not cfg.mrps.enabled:
        raise ConfigError(f'scenario {name}: mrps.enabled is false: no sensor to calibrate')
    trace = run_in_process(cfg)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([trace['encoder'], trace['mrps']]), delimiter=',',
               header='encoder_rad,sensor_rad', fmt='%.9f')
    return path, cfg.motor.name


def bag_samples(path) -> tuple:
    """(encoder, sensor) angles of every measurement of a recorded run, in sample order."""
    ts = typestore()
    by_k = {}
    try:
        with Reader(pathlib.Path(path)) as reader:
            conns = [c for c in reader.connections if c.topic.endswith('/measurement')]
            for conn, _t, raw in reader.messages(connections=conns):
                m = ts.deserialize_cdr(raw, conn.msgtype)
                by_k[int(m.k)] = (m.encoder_position, m.mrps_angle)
    except Exception as exc:        # noqa: BLE001 - any unreadable bag, named
        raise ConfigError(f'{path}: cannot read the bag ({exc})') from None
    data = np.array([by_k[k] for k in sorted(by_k)]).reshape(-1, 2)
    if not len(data) or np.isnan(data[:, 1]).all():
        raise ConfigError(f'{path}: no measurement with an mrps_angle (mrps.enabled?)')
    return data[:, 0], data[:, 1]


def _read_csv(path) -> tuple:
    try:
        data = np.loadtxt(path, delimiter=',', ndmin=2)
    except (OSError, ValueError) as exc:
        raise ConfigError(f'{path}: cannot read (encoder_rad, sensor_rad) rows: {exc}') from None
    if data.shape[1] != 2 or not np.all(np.isfinite(data)):
        raise ConfigError(f'{path}: expected two finite columns encoder_rad, sensor_rad')
    return data[:, 0], data[:, 1]


def _harmonics_deg(e, theta, k: int) -> list:
    """Amplitude (deg) of orders 1..k of the error over the sensor's angle."""
    return [math.degrees(2 * abs(np.mean(e * np.exp(-1j * n * theta)))) for n in range(1, k + 1)]


def calibrate(encoder, sensor, sensor_name: str, motor: str, pole_pairs: int,
              order: int = 10) -> tuple:
    """Fit on the even samples, validate on the odd ones; return (model, report)."""
    train, valid = slice(0, None, 2), slice(1, None, 2)
    model = fit(sensor[train], encoder[train], sensor_name, motor, order)
    raw = wrap_pi(encoder[valid] - sensor[valid])
    res = wrap_pi(encoder[valid] - model.compensate(sensor[valid]))
    report = {
        'samples': int(len(encoder)),
        'raw_pp_deg_mech': math.degrees(np.ptp(raw)),
        'residual_pp_deg_mech': math.degrees(np.ptp(res)),
        'residual_max_deg_el': math.degrees(np.abs(res).max()) * pole_pairs,
        'residual_rms_deg_el': math.degrees(np.sqrt(np.mean(res ** 2))) * pole_pairs,
        'harmonics_before_deg': _harmonics_deg(raw - raw.mean(), sensor[valid], order),
        'harmonics_after_deg': _harmonics_deg(res, sensor[valid], order),
    }
    return model, report


def _plot(report: dict, path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    n = np.arange(1, len(report['harmonics_before_deg']) + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar(n - 0.2, report['harmonics_before_deg'], 0.4, label='sensor error')
    ax.bar(n + 0.2, report['harmonics_after_deg'], 0.4, label='after LRHC')
    ax.set_xlabel('harmonic order (per revolution)')
    ax.set_ylabel('amplitude [deg mech]')
    ax.set_xticks(n)
    ax.legend()
    ax.set_title('LRHC (Zhou 2018 (4.1)), validation half')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n')[1])
    sub = ap.add_subparsers(dest='cmd', required=True)
    cal = sub.add_parser('calibrate')
    src = cal.add_mutually_exclusive_group(required=True)
    src.add_argument('--csv', type=pathlib.Path, help='rows: encoder_rad, sensor_rad')
    src.add_argument('--bag', type=pathlib.Path, help='a bag motor_drive_suite recorded '
                     '(measurement: encoder_position, mrps_angle)')
    src.add_argument('--scenario', help='run this scenario in-process (an HSM turning '
                     'slowly on its encoder with mrps.enabled, e.g. z_lrhc_slow)')
    src.add_argument('--simulate', action='store_true',
                     help='the simulated MRPS alone, turned at constant speed')
    cal.add_argument('--sensor', default='MRPS (Zhou 2018)', help='the sensor the fit is for')
    cal.add_argument('--motor', default=None, help='the motor the fit is for (default: the '
                     f'scenario\'s, else {ZHOU_MOTOR!r})')
    cal.add_argument('--pole-pairs', type=int, default=50)
    cal.add_argument('--order', type=int, default=10, help='harmonics fitted (Zhou: 10)')
    cal.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/lrhc/lrhc.yaml'))
    cal.add_argument('--force', action='store_true',
                     help='write even a poor fit (the drive refuses to use it)')
    args = ap.parse_args(argv)
    try:
        motor = args.motor or ZHOU_MOTOR
        if args.bag:
            encoder, sensor = bag_samples(args.bag)
        else:
            csv = args.out.parent / 'slow_run.csv'
            if args.scenario:
                csv, motor = scenario_run(args.scenario, csv)
                motor = args.motor or motor
            elif not args.csv:
                csv = simulated_run(csv)
            encoder, sensor = _read_csv(args.csv or csv)
        args.motor = motor
        model, r = calibrate(encoder, sensor, args.sensor, args.motor, args.pole_pairs,
                             args.order)
    except ConfigError as exc:
        print(f'motor_drive_lrhc: {exc}', file=sys.stderr)
        return 2
    print(f'LRHC of {args.sensor!r} on {args.motor!r}: {r["samples"]} samples, half fitted '
          f'({2 * args.order + 1} coefficients), half validated')
    print(f'  sensor error   p-p {r["raw_pp_deg_mech"]:.3f} deg mech '
          f'({r["raw_pp_deg_mech"] * args.pole_pairs:.0f} deg el)')
    print(f'  after LRHC     p-p {r["residual_pp_deg_mech"]:.3f} deg mech, max '
          f'{r["residual_max_deg_el"]:.1f} deg el, rms {r["residual_rms_deg_el"]:.2f} deg el '
          f'(Zhou Fig. 4.3b: within +-{RESIDUAL_LIMIT_DEG_EL:.0f} deg el)')
    orders = ' '.join(f'{n}:{b:.3f}->{a:.3f}' for n, (b, a) in enumerate(
        zip(r['harmonics_before_deg'], r['harmonics_after_deg']), 1))
    print(f'  harmonics (deg mech, before->after) {orders}')
    args.out.parent.mkdir(parents=True, exist_ok=True)
    _plot(r, args.out.with_suffix('.png'))
    if r['residual_max_deg_el'] > RESIDUAL_LIMIT_DEG_EL and not args.force:
        print(f'motor_drive_lrhc: validation residual {r["residual_max_deg_el"]:.1f} deg el '
              f'> {RESIDUAL_LIMIT_DEG_EL:.0f}: not written (--force writes it)', file=sys.stderr)
        return 1
    model.save(args.out, r['residual_pp_deg_mech'], r['residual_max_deg_el'])
    print(f'written {args.out} and {args.out.with_suffix(".png")}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
