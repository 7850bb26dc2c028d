"""
motor_drive_standstill: standstill detection experiments on the simulated linear motor.

  calibrate  record a reference table on a slow stroke over the whole travel (positions
             from the encoder) and write it to config/mam/<motor>.csv (used at start-up)
  smam1      S-MAM1: a 100 mm calibration stroke as in §5.4.3, then detection at random
             positions with other noise; mu, sigma, max (deg el, modulo 180 as the thesis
             corrects), % absolute position right, % polarity (180 deg el) right
  smam2      S-MAM2: frequency sweep of delta u_i = max - min of |u_i| over one period
  dc-align   the DC-alignment baseline from random starts: angle error, travel, time
  pulses     S-HSM1/S-HSM2 (Persson §5.3) on the hybrid stepper: calibrate the 50-point table
             on one simulated motor (write config/pulses/<motor>.csv with --write), then
             atan2 and table errors on other motors (another manufacturing spread)
"""

import argparse
import dataclasses
import json
import math
import pathlib
import sys

import numpy as np

from motor_drive.core.config import from_dict, load_yaml
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors import motor_params, plant_motor
from motor_drive.core.scenario import config_dir
from motor_drive.core.standstill.mam import calibrate, estimate, features, ReferenceTable, SEQUENCE
from motor_drive.core.standstill.dc_alignment import align, DcAlignmentConfig
from motor_drive.core.standstill.mam_physics import MamFrontEnd, MamPhysicsConfig
from motor_drive.core.standstill.pulse_physics import PulseFrontEnd, PulsePhysicsConfig
from motor_drive.core.standstill.pulses import (atan_angle, calibrate as calibrate_pulses,
                                                deltas, run_pulses, table_angle)

__all__ = ['load_motor', 'smam1', 'smam2', 'dc_alignment_runs', 'main']

MOTOR = 'etel_ild06_030.yaml'


def load_motor(name: str = MOTOR) -> tuple:
    """Return (motor name, pole period, MamPhysicsConfig) from config/motors/<name>."""
    path = config_dir() / 'motors' / name
    data = load_yaml(path)
    if 'mam' not in data:
        raise ConfigError(f'{path}: no "mam" section (MAM front end of this motor)')
    try:
        cfg = from_dict(MamPhysicsConfig, data['mam'], 'mam.')
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from None
    return data['motor']['name'], float(data['motor']['pole_period']), cfg


def table_path(motor: str) -> pathlib.Path:
    return config_dir() / 'mam' / (motor.lower().replace(' ', '_') + '.csv')


def stroke_table(args) -> ReferenceTable:
    """Record the calibration stroke [args.start, args.stop] with its own noise seed."""
    motor, period, cfg = load_motor()
    fe = MamFrontEnd(cfg, period, np.random.default_rng(args.cal_seed))
    positions = np.arange(args.start, args.stop + 1e-12, args.step)
    return calibrate(lambda x, ph, s: fe.measure(x, ph, args.frequency, args.i_hat, s),
                     positions, motor, period, args.frequency, args.i_hat)


def run_calibration(args) -> dict:
    table = stroke_table(args)
    positions = table.positions
    path = args.table or table_path(table.motor)
    path.parent.mkdir(parents=True, exist_ok=True)
    table.save(path)
    print(f'written {path}: {len(positions)} positions {1e3 * args.start:.0f}..'
          f'{1e3 * args.stop:.0f} mm every {1e3 * args.step:.2f} mm')
    return {'table': str(path), 'positions': len(positions)}


def smam1(table: ReferenceTable, cfg: MamPhysicsConfig, runs: int, seed: int,
          frequency: float, i_hat: float) -> dict:
    """Detect at ``runs`` uniformly random positions inside the table's stroke."""
    rng = np.random.default_rng(seed)
    fe = MamFrontEnd(cfg, table.pole_period, rng)
    p = 2 * math.pi / table.pole_period
    lo, hi = table.positions[0], table.positions[-1]
    err180, absolute, polarity = [], 0, 0
    for _ in range(runs):
        x = float(rng.uniform(lo, hi))
        f = features({k: fe.measure(x, k[0], frequency, i_hat, k[1]) for k in SEQUENCE})
        e = estimate(table, f)
        d = p * (e.position_table - x)
        err180.append(math.degrees(((2 * d + math.pi) % (2 * math.pi) - math.pi) / 2))
        absolute += abs(e.position_table - x) < table.pole_period / 4
        polarity += abs((p * (e.position - x) + math.pi) % (2 * math.pi) - math.pi) < math.pi / 2
    err = np.array(err180)
    return {'runs': runs, 'mu_deg_el': float(err.mean()), 'sigma_deg_el': float(err.std()),
            'max_deg_el': float(np.abs(err).max()),
            'absolute_correct_percent': 100.0 * absolute / runs,
            'polarity_correct_percent': 100.0 * polarity / runs,
            'thesis': 'mu 0.084, sigma 1.4, max 5.1 deg el; absolute right in 68.5 %'}


def smam2(cfg: MamPhysicsConfig, period: float, freqs, i_hat: float) -> list:
    """Return (f, delta u_i) over one electrical period, noise off (Persson (5.11))."""
    quiet = MamPhysicsConfig(**{**cfg.__dict__, 'noise_std': 0.0})
    fe = MamFrontEnd(quiet, period, np.random.default_rng(0))
    xs = np.linspace(0.0, period, 73)
    out = []
    for f in freqs:
        u = [abs(fe.measure(x, 'c', f, i_hat, 1)) for x in xs]
        out.append((float(f), float(max(u) - min(u))))
    return out


def dc_alignment_runs(runs: int, seed: int) -> dict:
    """DC alignment from uniformly random starts (Coulomb friction 0.5 N, noise on)."""
    from motor_drive.core.inverter import CurrentSensorConfig, InverterConfig
    from motor_drive.core.loads import LoadConfig
    from motor_drive.core.plant import SimulatedPlant
    mp = motor_params(load_yaml(config_dir() / 'motors' / MOTOR)['motor'])
    rng = np.random.default_rng(seed)
    err, travel = [], []
    for i in range(runs):
        print(f'\r  dc-align run {i + 1}/{runs}', end='', file=sys.stderr, flush=True)
        plant = SimulatedPlant(plant_motor(mp), InverterConfig(), CurrentSensorConfig(),
                               LoadConfig(coulomb=0.5), float(rng.uniform(0.03, 0.17)), rng)
        r = align(plant, DcAlignmentConfig(), mp)
        d = (mp.p * plant.x[3] - r.theta_e + math.pi) % (2 * math.pi) - math.pi
        err.append(math.degrees(d))
        travel.append(1e3 * r.travel)
    print(file=sys.stderr)
    return {'runs': runs, 'max_error_deg_el': float(np.max(np.abs(err))),
            'mean_travel_mm': float(np.mean(travel)), 'max_travel_mm': float(np.max(travel)),
            'duration_s': r.duration, 'peak_current_a': r.peak_current}


HSM = 'sonceboz_6600_20.yaml'


def pulse_scan(mp, cfg, n: int, rng) -> tuple:
    """Pulses at n rotor angles uniform over one revolution: (theta_e, Delta i_a, Delta i_b)."""
    fe = PulseFrontEnd(cfg, mp, rng)
    theta_m = rng.uniform(0.0, 2 * math.pi, n)
    d = np.array([deltas(run_pulses(lambda ph, s, u, T: fe.measure(t, ph, s, u, T), 40.0,
                                    1e-4)) for t in theta_m])
    return np.mod(mp.pole_pairs * theta_m, 2 * math.pi), d[:, 0], d[:, 1]


def _angle_stats(est, theta) -> dict:
    e = np.degrees(np.remainder(np.asarray(est) - theta + math.pi, 2 * math.pi) - math.pi)
    return {'mu_deg_el': float(e.mean()), 'sigma_deg_el': float(e.std()),
            'max_deg_el': float(np.abs(e).max())}


def shsm(cal_motor: int, motors, n: int, seed: int, write: bool) -> dict:
    """Calibrate on motor ``cal_motor`` (spread seed), evaluate on each of ``motors``."""
    data = load_yaml(config_dir() / 'motors' / HSM)
    mp = motor_params(data['motor'])
    base = from_dict(PulsePhysicsConfig, data.get('pulses', {}), 'pulses.')
    rng = np.random.default_rng(seed)
    cal = dataclasses.replace(base, spread_seed=cal_motor)
    table = calibrate_pulses(*pulse_scan(mp, cal, n, rng), mp.name)
    if write:
        path = config_dir() / 'pulses' / HSM.replace('.yaml', '.csv')
        path.parent.mkdir(exist_ok=True)
        table.save(path)
        print(f'wrote {path}', file=sys.stderr)
    out = {'calibrated_on_motor': cal_motor, 'positions': n, 'motors': {},
           'thesis': 'S-HSM1 mu 2.75 sigma 22.4 max 54.6; S-HSM2 mu -0.3 sigma 6.47 max 29.7'}
    for m in [cal_motor, *motors]:
        th, d_a, d_b = pulse_scan(mp, dataclasses.replace(base, spread_seed=m), n, rng)
        out['motors'][m] = {
            'atan': _angle_stats([atan_angle(a, b) for a, b in zip(d_a, d_b)], th),
            'table': _angle_stats([table_angle(table, a, b) for a, b in zip(d_a, d_b)], th),
            'delta_i_range_a': [float(min(d_a.min(), d_b.min())),
                                float(max(d_a.max(), d_b.max()))]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n')[1])
    ap.add_argument('--frequency', type=float, default=350e3, help='Hz')
    ap.add_argument('--i-hat', type=float, default=0.010, help='excitation amplitude (A)')
    ap.add_argument('--table', type=pathlib.Path, help='reference table CSV')
    sub = ap.add_subparsers(dest='cmd', required=True)
    for name, start, stop in (('calibrate', 0.0, 0.2), ('smam1', 0.02, 0.12)):
        p = sub.add_parser(name)
        p.add_argument('--start', type=float, default=start, help='stroke start (m)')
        p.add_argument('--stop', type=float, default=stop, help='stroke end (m)')
        p.add_argument('--step', type=float, default=0.25e-3, help='table spacing (m)')
        p.add_argument('--cal-seed', type=int, default=101, help='noise of the calibration')
        if name == 'smam1':
            p.add_argument('--runs', type=int, default=500)
            p.add_argument('--seed', type=int, default=202, help='noise of the validation')
            p.add_argument('--motors', type=int, nargs='*', default=[8, 9, 10, 11, 12],
                           help='magnet seeds of other motors the table is evaluated on '
                                '(beside the calibrated one)')
    sub.add_parser('smam2')
    dca = sub.add_parser('dc-align')
    dca.add_argument('--runs', type=int, default=20)
    dca.add_argument('--seed', type=int, default=303)
    pul = sub.add_parser('pulses')
    pul.add_argument('--cal-motor', type=int, default=1, help='spread seed of the calibration')
    pul.add_argument('--motors', type=int, nargs='+', default=[11, 12, 13, 14, 15],
                     help='spread seeds of the motors evaluated')
    pul.add_argument('--positions', type=int, default=1000)
    pul.add_argument('--seed', type=int, default=404, help='rotor angles and noise')
    pul.add_argument('--write', action='store_true', help='write config/pulses/<motor>.csv')
    args = ap.parse_args(argv)
    try:
        if args.cmd == 'pulses':
            res = shsm(args.cal_motor, args.motors, args.positions, args.seed, args.write)
            for m, r in res['motors'].items():
                own = ' (the calibration motor)' if m == res['calibrated_on_motor'] else ''
                a, t = r['atan'], r['table']
                print(f'motor {m}{own}: S-HSM1 atan2 mu {a["mu_deg_el"]:.2f} sigma '
                      f'{a["sigma_deg_el"]:.1f} max {a["max_deg_el"]:.1f}; S-HSM2 table mu '
                      f'{t["mu_deg_el"]:.2f} sigma {t["sigma_deg_el"]:.2f} max '
                      f'{t["max_deg_el"]:.1f} deg el; Delta i {r["delta_i_range_a"][0]:.2f}'
                      f' .. {r["delta_i_range_a"][1]:.2f} A')
            print(f'thesis: {res["thesis"]}')
            return _save('pulses', res)
        if args.cmd == 'calibrate':
            run_calibration(args)
            return 0
        if args.cmd == 'dc-align':
            res = dc_alignment_runs(args.runs, args.seed)
            print(f'DC alignment ({res["runs"]} random starts): max error '
                  f'{res["max_error_deg_el"]:.2f} deg el, travel {res["mean_travel_mm"]:.1f} mm '
                  f'mean / {res["max_travel_mm"]:.1f} mm max, {res["duration_s"]:.1f} s, '
                  f'{res["peak_current_a"]:.2f} A')
            return _save(args.cmd, res)
        motor, period, cfg = load_motor()
        if args.cmd == 'smam1':
            table = (ReferenceTable.load(args.table, motor) if args.table
                     else stroke_table(args))
            res = {'calibrated_on_magnets': cfg.magnet_seed, 'motors': {}}
            for seed in [cfg.magnet_seed, *args.motors]:
                r = smam1(table, dataclasses.replace(cfg, magnet_seed=seed), args.runs,
                          args.seed, args.frequency, args.i_hat)
                own = ' (the calibrated motor)' if seed == cfg.magnet_seed else ''
                print(f'magnets {seed}{own}: S-MAM1 ({r["runs"]} runs) mu '
                      f'{r["mu_deg_el"]:.3f}, sigma {r["sigma_deg_el"]:.2f}, max '
                      f'{r["max_deg_el"]:.2f} deg el; absolute position right '
                      f'{r["absolute_correct_percent"]:.1f} %; 180 deg el polarity right '
                      f'{r["polarity_correct_percent"]:.1f} %')
                res['motors'][seed] = r
            print(f'thesis: {r["thesis"]}')
        else:
            freqs = [1e3, 10e3, 20e3, 50e3, 100e3, 200e3, 300e3, 350e3, 400e3, 500e3, 600e3]
            res = smam2(cfg, period, freqs, args.i_hat)
            for f, du in res:
                print(f'{f / 1e3:7.0f} kHz  delta u_i {1e3 * du:8.3f} mV')
        return _save(args.cmd, res)
    except ConfigError as exc:
        print(f'motor_drive_standstill: {exc}', file=sys.stderr)
        return 2


def _save(name: str, res) -> int:
    out = pathlib.Path('runs/standstill')
    out.mkdir(parents=True, exist_ok=True)
    (out / f'{name}.json').write_text(json.dumps(res, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
