"""
motor_drive_sweep: the thesis's multi-run experiments.

  capture     Persson §6.6.3 (L-S3): EKF initial position error -20..+20 mm on the sensored
              L-S1 trajectory; capture time and the solution each run converges to.
  robustness  Persson §6.7.5, Table 6.2 (L-E5): one drive-model parameter at a time scaled
              against the true plant while running L-E2; the interval of correct motion.
  startup     issue 3: start-up (standstill detection, EKF init, homing) from uniformly random
              true positions over the travel, then L-E2; the fraction without lost lock.
              In-process by default, through the ROS 2 graph with --graph.
  motors      issue 8: random motor instances (every parameter within +-10 %, R 70-150 %),
              each started up (MAM, homing) from a random position, then L-E2; the fraction
              with correct motion. Run it with --profile real_motor.
  table-7-3   Persson §7.6.4, Table 7.3 (H4): on the sewing machine (H5), one parameter at a
              time: L, K_m, K_f, K_C of the drive's model, R and J of the motor (changed
              physically in the thesis, so its intervals start at 100 %; here below too).
  low-speed   Persson §7.7: the HSM at 300 rpm, then a step down to a test speed held for
              0.4 s; the lowest speed whose angle error stays below 30 deg el and that
              never drops below half of it (thesis: 30-40 rpm "with reasonable torque").
  hsm-startup issue 9: the hybrid stepper from random rotor angles over a revolution, each
              on a motor of its own (pulse spread seed, never the table's motor 1): current
              pulses (§5.3), EKF initialised, 0 -> 1000 rpm (H1); the fraction that reaches
              1000 rpm within 0.12 s without lost lock (thesis: +-45 deg el tolerated).
  lock-monitor issue 8: L-E2 under the cases that test the lock monitor (Table 6.2's
              model errors, wrong starts, upsets of the angle estimate, a 2 A drive on a
              more resistive motor), each run with the monitor watching but never tripping;
              its verdicts against the truth: false alarms in runs that end in correct
              motion, losses beyond 90 deg el not declared within 20 ms.
  holding     issue 8: the held step of l_hold_load (30 -> 50 mm, held 1.9 s with the load
              feed-forward and the field hold) against loads up to the force limit (47 N
              at 4 A): springs of 20 and 40 N at the target, payloads of +-20 and +-40 N,
              the force table with friction, dry friction alone (told to the hold, or
              found by the start-up's run out and back); the static error at the end
              (issue: <= 0.3 mm) and the lock, over --seeds noise seeds (--set: an
              override for every run).
  efficiency  Persson §7.6.6 (H6): the HSM into a short-circuited DC motor at 500 and
              1000 rpm, the commutation angle psi from -90 to +50 deg el; the powers of
              (7.16)-(7.21) and the efficiency, beside the closed-form steady state of the
              plant's iron-loss model (core.motors.iron_loss), and a plot (thesis Fig. 7.15).

--profile real_motor runs any of them on the real-motor plant (config/profiles/).
Results go to runs/sweeps/<name>[.<profile>].json and a table on stdout; progress on stderr.
"""

import argparse
import dataclasses
import json
import math
import pathlib
import sys

import numpy as np
from scipy.signal import lfilter

from motor_drive.core.errors import ConfigError
from motor_drive.core.lock_monitor import LockMonitor
from motor_drive.core.metrics import summarise
from motor_drive.core.scenario import load_scenario, merge, PROFILES, run_in_process
from motor_drive.core.transforms import wrap_angle
from motor_drive.tools.report import startup_summary
from motor_drive.tools.run_scenario import parse_overrides
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['capture_run', 'robustness_correct', 'main', 'TABLE_6_2']

CAPTURE_TOL_DEG = 10.0      # |angle error| below this counts as captured

# Persson Table 6.2 (p. 154): stability interval in % of the initial value
TABLE_6_2 = {'L': (5, 300), 'R': (10, 150), 'K_m': (80, 115), 'K_f': (1, 170),
             'm': (70, 130), 'T_s': (100, 105)}
DOWN = (0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.05, 0.02, 0.01)
UP = (1.05, 1.1, 1.15, 1.2, 1.3, 1.5, 1.7, 2.0, 2.5, 3.0, 4.0)


def capture_run(cfg, offset: float) -> dict:
    """Run the L-S3 base with an initial EKF position error (m); classify the outcome."""
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, estimate_offset=offset))
    tr = run_in_process(cfg)
    t = tr['t']
    err_deg = np.degrees(wrap_angle(tr['theta_hat'] - tr['theta_true']))
    bad = np.flatnonzero(np.abs(err_deg) >= CAPTURE_TOL_DEG)
    settled = t[bad[-1] + 1] if len(bad) and bad[-1] + 1 < len(t) else (0.0 if not len(bad)
                                                                          else math.nan)
    final_pos_err = float(np.mean(tr['x_hat'][-50:, 3] - tr['x_true'][-50:]))
    periods = final_pos_err / cfg.motor.pole_period
    return {'offset_mm': 1e3 * offset, 'offset_deg_el': math.degrees(offset * cfg.motor.p),
            'settle_time_ms': 1e3 * settled, 'final_offset_mm': 1e3 * final_pos_err,
            'final_offset_periods': periods,
            'converged_to_true': abs(final_pos_err) < 0.5e-3 and bool(np.isfinite(settled)),
            'negative_speed_estimate': bool(np.min(tr['x_hat'][:, 2]) < -0.1)}


def robustness_correct(cfg, name: str, factor: float) -> tuple:
    """Run L-E2 with drive-model parameter ``name`` times ``factor``; return (ok, summary)."""
    cfg = dataclasses.replace(cfg, model_error=dataclasses.replace(cfg.model_error,
                                                                   **{name: factor}))
    s = summarise(run_in_process(cfg), cfg.motor.pole_period)
    # "correct motion" is undefined in the thesis; digest §6.1 L-E5 proxy: final error
    # <= 2 mm and |angle error| < 90 deg el throughout (and no declared loss of lock)
    ok = (s['final_position_error_mm'] <= 2.0 and not s['lock_lost'])
    return ok, s


def sweep_capture(args) -> dict:
    cfg = load_scenario(resolve_scenario('l_s3'), profile=args.profile)
    offsets = np.linspace(-args.range_mm, args.range_mm, args.runs) * 1e-3
    rows = []
    for i, off in enumerate(offsets):
        print(f'\r  capture run {i + 1}/{len(offsets)}', end='', file=sys.stderr, flush=True)
        rows.append(capture_run(cfg, float(off)))
    print(file=sys.stderr)
    print(f'{"offset mm":>10} {"deg el":>8} {"settle ms":>10} {"final mm":>9} {"periods":>8}')
    for r in rows:
        print(f'{r["offset_mm"]:10.1f} {r["offset_deg_el"]:8.0f} {r["settle_time_ms"]:10.1f} '
              f'{r["final_offset_mm"]:9.2f} {r["final_offset_periods"]:8.2f}')
    good = [r for r in rows if r['converged_to_true']]
    fast = [r for r in good if r['settle_time_ms'] <= 10.0]
    res = {'runs': rows,
           'capture_range_deg_el': [min(r['offset_deg_el'] for r in good),
                                    max(r['offset_deg_el'] for r in good)] if good else None,
           'capture_within_10ms_deg_el': [min(r['offset_deg_el'] for r in fast),
                                          max(r['offset_deg_el'] for r in fast)] if fast else None,
           'thesis': '+-75 deg el (+-6.7 mm) captured within 10 ms; 3 other solutions beyond'}
    print(f'captured to the true position: {res["capture_range_deg_el"]} deg el; '
          f'within 10 ms: {res["capture_within_10ms_deg_el"]} deg el (thesis +-75)')
    return res


def sweep_robustness(args) -> dict:
    cfg = load_scenario(resolve_scenario('l_e2'), profile=args.profile)
    res = stability_intervals(
        args.params or list(TABLE_6_2), TABLE_6_2, 'Table 6.2',
        lambda name: (UP,) if name == 'T_s' else (DOWN, UP),
        lambda name, f: robustness_correct(cfg, name, f)[0])
    res['note'] = ('grid: down ' + str(list(DOWN)) + ', up ' + str(list(UP)) +
                   '; an interval end is the last grid value with correct motion')
    return res


def stability_intervals(names, thesis: dict, table: str, grids, correct) -> dict:
    """
    Per parameter, walk each grid of ``grids(name)`` away from 100 % until ``correct(name,
    factor)`` fails; print the intervals beside the thesis's and return them.
    """
    res = {}
    for name in names:
        lo = hi = 1.0
        for grid in grids(name):
            for f in grid:
                print(f'\r  {name}: {100 * f:6.1f} %   ', end='', file=sys.stderr, flush=True)
                if not correct(name, f):
                    break
                lo, hi = min(lo, f), max(hi, f)
        res[name] = {'interval_percent': [100 * lo, 100 * hi],
                     'thesis_percent': list(thesis[name])}
    print(file=sys.stderr)
    print(f'{"param":>6} {"this project %":>18} {"thesis " + table + " %":>20}')
    for name, r in res.items():
        a, b = r['interval_percent']
        c, d = r['thesis_percent']
        print(f'{name:>6} {a:8.0f} .. {b:5.0f}   {c:10.0f} .. {d:5.0f}')
    return res


def _startup_run(cfg, i: int, args):
    """One start-up run: (trace, its start-up summary), in-process or through the graph."""
    if not args.graph:
        tr = run_in_process(cfg)
        return tr, startup_summary(tr.startup, cfg.run.x0)
    from motor_drive.tools.bag import read_trace
    from motor_drive.tools.suite import run_suite
    out = args.out / 'startup_graph' / f'run_{i:03d}'
    s = run_suite(cfg, out, progress=False, make_plot=False,
                  composed=args.composed)
    su = s.get('startup')
    if su is not None and not su['ok']:
        return None, su                   # refused: the drive never enabled
    if not s['completed']:
        raise ConfigError(f'graph run {i} did not complete: {s["stop_reason"]} ({out})')
    return read_trace(out / 'bag'), su


# magnet seeds of the "other motors" of the start-up sweep (the table's motor has seed 7)
OTHER_MAGNETS = 1000


def startup_draws(seed: int, runs: int, x_min: float, x_max: float) -> list:
    """(start position, noise seed) of each start-up run: ``--seed`` sets both."""
    rng = np.random.default_rng(seed)
    return [(float(rng.uniform(x_min, x_max)), int(rng.integers(1 << 31)))
            for _ in range(runs)]


def sweep_startup(args) -> dict:
    cfg = load_scenario(resolve_scenario('l_e2_startup'), profile=args.profile)
    cfg = dataclasses.replace(cfg, startup=dataclasses.replace(
        cfg.startup, method=args.method, homing=not args.no_homing),
        run=dataclasses.replace(cfg.run, duration=args.duration))
    mp = cfg.motor
    homing = cfg.startup.homing
    ok, reached, detected, abs_right, fails, t_first, t_startup = 0, 0, 0, 0, [], [], []
    for i, (x0, seed) in enumerate(startup_draws(args.seed, args.runs, mp.x_min, mp.x_max)):
        print(f'\r  start-up run {i + 1}/{args.runs}', end='', file=sys.stderr, flush=True)
        run = dataclasses.replace(cfg.run, x0=x0, seed=seed)
        mam = cfg.mam
        if args.other_motors:        # issue 8: not the magnets the MAM table was made on
            mam = dataclasses.replace(mam, magnet_seed=OTHER_MAGNETS + i)
        tr, su = _startup_run(dataclasses.replace(cfg, run=run, mam=mam), i, args)
        # accepted: detection (and homing: the drive is enabled when the scenario starts)
        accepted = su['ok'] and tr is not None and tr.n > 0 and bool(tr['enabled'][0])
        detected += accepted
        if not accepted:
            fails.append({'x0_mm': 1e3 * x0, 'reason': su['reason'] or 'homing failed'})
            continue
        s = summarise(tr, mp.pole_period)
        t_startup.append(su['duration_s'] + su['homing_s'])
        # the estimate the scenario starts from is in the right pole pair
        abs_right += abs(tr['x_hat'][0, 3] - tr['x_true'][0]) < mp.pole_period / 4
        good = not s['lock_lost'] and bool(tr['enabled'][-1])
        ok += good
        # the targets are absolute: a pole-pair error moves the whole stroke (or stalls
        # it at an end stop) although the lock holds
        reached += good and s['final_position_error_mm'] <= 1.0
        if good:
            # with homing the glider moves right after the detection: the figure is then
            # the detection's duration (6 MAM measurements of an assumed 1 ms each)
            moving = np.flatnonzero(np.abs(tr['v_true']) > 0.01)
            t_first.append(su['duration_s'] + (0.0 if homing else tr['t'][moving[0]] - tr['t'][0]
                                               if len(moving) else 0.0))
        else:
            fails.append({'x0_mm': 1e3 * x0, 'detected_mm': 1e3 * su['position_m'],
                          'reason': 'lock lost' if s['lock_lost'] else 'output off'})
    print(file=sys.stderr)
    how = f'{args.method}{" + homing" if homing else ""}'
    if args.other_motors:
        how += f', magnets {OTHER_MAGNETS}..{OTHER_MAGNETS + args.runs - 1}'
    res = {'method': args.method, 'homing': homing, 'runs': args.runs,
           'magnets': 'one other motor per run' if args.other_motors
           else f'the calibrated motor ({cfg.mam.magnet_seed})',
           'shape': ('graph, composed' if args.composed else 'graph') if args.graph
           else 'in-process',
           'success_percent': 100.0 * ok / args.runs,
           'targets_reached_percent': 100.0 * reached / args.runs,
           'detected_percent': 100.0 * detected / args.runs,
           'absolute_position_right_percent': 100.0 * abs_right / args.runs,
           'time_to_first_motion_ms_median': 1e3 * float(np.median(t_first)) if t_first
           else None,
           'startup_duration_ms_median': 1e3 * float(np.median(t_startup)),
           'failures': fails, 'target': '>= 99 % without lost lock (issue 3)'}
    first = res['time_to_first_motion_ms_median']
    print(f'start-up ({how}, {res["shape"]}, {args.runs} random positions): '
          f'{res["success_percent"]:.1f} % complete L-E2 without lost lock, '
          f'{res["targets_reached_percent"]:.1f} % reach the absolute targets (<= 1 mm); '
          f'start-up accepted {res["detected_percent"]:.1f} %; absolute position right '
          f'{res["absolute_position_right_percent"]:.1f} %; power-on to first motion '
          f'{first if first is None else round(first, 1)} ms, start-up ({how}) '
          f'{res["startup_duration_ms_median"]:.0f} ms (medians)')
    return res


# issue 8: the spread of the random motors, as factors on the nominal data
MOTOR_SPREAD = {'R': (0.7, 1.5), 'L': (0.9, 1.1), 'K_m': (0.9, 1.1), 'K_f': (0.9, 1.1),
                'm': (0.9, 1.1)}


def motor_draws(seed: int, runs: int, x_min: float, x_max: float) -> list:
    """(plant factors, start position, noise seed) of each random-motor run."""
    rng = np.random.default_rng([seed, 8])
    return [({k: float(rng.uniform(*b)) for k, b in MOTOR_SPREAD.items()},
             float(rng.uniform(x_min, x_max)), int(rng.integers(1 << 31))) for _ in range(runs)]


def sweep_motors(args) -> dict:
    cfg = load_scenario(resolve_scenario('l_e2' if args.known_start else 'l_e2_startup'),
                        profile=args.profile)
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, duration=args.duration))
    mp = cfg.motor
    ok, fails = 0, []
    for i, (factors, x0, seed) in enumerate(motor_draws(args.seed, args.runs, mp.x_min,
                                                        mp.x_max)):
        print(f'\r  motor {i + 1}/{args.runs} ({ok} correct)', end='', file=sys.stderr,
              flush=True)
        x0 = cfg.run.x0 if args.known_start else x0
        run = dataclasses.replace(cfg.run, x0=x0, seed=seed)
        c = dataclasses.replace(cfg, run=run, plant=dataclasses.replace(cfg.plant, **factors))
        tr = run_in_process(c)
        s = summarise(tr, mp.pole_period) if tr.n else None
        started = tr.startup is None or tr.startup.ok
        # correct motion: started, the lock held, every target reached within 2 mm
        good = (started and s is not None and not s['lock_lost']
                and s['final_position_error_mm'] <= 2.0)
        ok += good
        if not good:
            fails.append({'factors': factors, 'x0_mm': 1e3 * x0, 'seed': seed,
                          'reason': (tr.startup.reason if not started else
                                     'lock lost' if s['lock_lost'] else
                                     f'final error {s["final_position_error_mm"]:.2f} mm')})
    print(file=sys.stderr)
    res = {'profile': args.profile, 'runs': args.runs, 'spread': MOTOR_SPREAD,
           'start': 'known (L-E2)' if args.known_start else 'MAM + homing',
           'correct_percent': 100.0 * ok / args.runs, 'failures': fails,
           'target': '>= 99 % correct motion (issue 8)'}
    print(f'random motors ({args.profile}, {args.runs} runs, start {res["start"]}): '
          f'{res["correct_percent"]:.1f} % correct motion')
    return res


# issue 8: the lock monitor's cases (L-E2 overrides). Upsets of 60/120 deg el: either side
# of the 90 deg el that separates a loss from a recoverable error; starts 45-180 deg el off
# (8 mm, 90 deg el exactly, is left out: on the edge).
LOCK_CASES = (
    [(f'{name} x {f:g}', {'model_error': {name: f}}) for name, grid in (
        ('L', (0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 2.0, 3.0, 4.0)),
        ('R', (0.05, 0.1, 0.3, 0.5, 0.8, 1.2, 1.5, 2.0, 3.0, 4.0)),
        ('K_m', (0.6, 0.7, 0.8, 0.9, 1.1, 1.15, 1.2, 1.3)), ('K_f', (0.01, 2.0, 4.0, 5.0)),
        ('m', (0.4, 0.5, 0.6, 0.7, 1.3, 1.5, 1.7, 2.0)), ('T_s', (1.1, 1.2, 1.3, 1.5)))
     for f in grid]
    + [(f'start {1e3 * off:+g} mm off', {'run': {'estimate_offset': off}})
       for off in (0.004, 0.006, 0.010, 0.012, 0.016, -0.006, -0.010, -0.016)]
    + [(f'upset {a:+g} deg el at {t:g} s', {'run': {'upset_at': t, 'upset_angle': a}})
       for a in (60.0, 120.0, 180.0, -120.0) for t in (0.15, 0.25)]
    + [(f'i_max 2 A, plant R x {r:g}', {'controller': {'i_max': 2.0}, 'plant': {'R': r}})
       for r in (1.2, 1.5, 2.0)])
LOCK_DEADLINE = 0.020       # s after the angle error first exceeds 90 deg el (issue 8)


def first_declaration(trace, cfg) -> float:
    """Time at which the drive's lock monitor would first declare the lock lost; NaN if never."""
    monitor = LockMonitor(cfg.monitor, cfg.drive_model.x_min, cfg.drive_model.x_max)
    x = trace['x_hat']
    per_speed = cfg.drive_T_s * cfg.drive_model.K_m / trace['L_hat']
    for k, (y, t) in enumerate(zip(trace['innovation'], trace['t'])):
        if monitor.check(tuple(y), x[k, 2], x[k, 3], per_speed[k]):
            return float(t)
    return math.nan


def innovation_rms(trace, samples: int) -> np.ndarray:
    """The lock monitor's filtered innovation magnitude (A rms) at every sample."""
    a = 1.0 / samples
    power = np.sum(trace['innovation'] ** 2, axis=1)
    return np.sqrt(lfilter([a], [1.0, a - 1.0], power))


def lock_case(profile: str, label: str, overrides: dict) -> dict:
    """
    Run one case with the monitor's bounds lifted (it cannot trip, so the run shows what
    the truth does), then replay the drive's monitor on the run's estimates: up to its
    first verdict the two runs are the same.
    """
    c = load_scenario(resolve_scenario('l_e2'), overrides, profile)
    watching = dataclasses.replace(c.monitor, innovation_max=100.0, v_max=1e3,
                                   travel_margin=100.0)
    tr = run_in_process(dataclasses.replace(c, monitor=watching))
    s = summarise(tr, c.motor.pole_period)
    lost = np.flatnonzero(np.abs(wrap_angle(tr['theta_hat'] - tr['theta_true'])) > math.pi / 2)
    t90 = float(tr['t'][lost[0]]) if len(lost) else math.nan
    t_declared = first_declaration(tr, c)
    kind = ('lost' if len(lost) else
            'correct' if s['final_position_error_mm'] <= 2.0 else 'poor')
    # what a bound on the innovation alone has to separate: its peak in a run, and in
    # the 20 ms after the angle passed 90 deg el
    rms = innovation_rms(tr, c.monitor.innovation_samples)
    window = (tr['t'] >= t90) & (tr['t'] <= t90 + LOCK_DEADLINE)
    verdict = {'correct': 'ok' if math.isnan(t_declared) else 'false alarm',
               'lost': ('missed' if math.isnan(t_declared) else
                        'late' if t_declared > t90 + LOCK_DEADLINE else 'ok'),
               'poor': 'either'}[kind]
    return {'case': label, 'truth': kind, 'angle_lost_at_s': t90,
            # beyond 90 deg el, then captured: the issue's two rules ask opposite verdicts
            'recovered': kind == 'lost' and s['final_position_error_mm'] <= 2.0,
            'beyond_90_s': len(lost) * float(tr['t'][1] - tr['t'][0]),
            'declared_at_s': t_declared, 'verdict': verdict,
            'final_error_mm': s['final_position_error_mm'],
            'angle_error_max_deg_el': s['angle_error_max_deg_el'],
            'innovation_rms_max_A': float(rms.max()),
            'innovation_rms_after_loss_A': float(rms[window].max()) if len(lost) else math.nan}


def sweep_lock_monitor(args) -> dict:
    """Every case of LOCK_CASES; ``--set`` overrides apply to every run, over the case's."""
    extra = parse_overrides(args.set)
    rows = []
    for i, (label, overrides) in enumerate(LOCK_CASES):
        print(f'\r  case {i + 1}/{len(LOCK_CASES)}: {label:32s}', end='', file=sys.stderr,
              flush=True)
        rows.append(lock_case(args.profile, label, merge(overrides, extra)))
    print(file=sys.stderr)
    print(f'{"case":32s} {"truth":>8} {"lost at ms":>10} {"declared ms":>11}  verdict')
    for r in rows:
        print(f'{r["case"]:32s} {r["truth"]:>8} {1e3 * r["angle_lost_at_s"]:10.1f} '
              f'{1e3 * r["declared_at_s"]:11.1f}  {r["verdict"]}')
    count = {v: sum(r['verdict'] == v for r in rows)
             for v in ('ok', 'false alarm', 'missed', 'late', 'either')}
    kinds = {k: sum(r['truth'] == k for r in rows) for k in ('correct', 'lost', 'poor')}
    print(f'{kinds["correct"]} runs end in correct motion: {count["false alarm"]} false alarms; '
          f'{kinds["lost"]} lose the angle (> 90 deg el): {count["missed"]} never declared, '
          f'{count["late"]} declared later than {1e3 * LOCK_DEADLINE:.0f} ms '
          f'({kinds["poor"]} neither)')
    recovered = [r for r in rows if r['recovered']]
    if recovered:
        print(f'{len(recovered)} of the losses end in correct motion all the same, where no '
              'verdict meets both rules (counted as losses): ' + ', '.join(
                  f'{r["case"]} ({1e3 * r["beyond_90_s"]:.1f} ms beyond 90 deg el)'
                  for r in recovered))
    overlap = separation(rows)
    if overlap:
        print(overlap)
    suffix = '' if args.profile == 'exact' else f'.{args.profile}'
    bound = load_scenario(resolve_scenario('l_e2'), extra, args.profile).monitor.innovation_max
    _plot_lock_monitor(rows, args.profile, bound, args.out / f'lock-monitor{suffix}.png')
    return {'profile': args.profile, 'runs': rows, 'truth': kinds, 'verdicts': count,
            'separation': overlap, 'recovered': [r['case'] for r in recovered],
            'requirement': 'no false alarm in a run that ends in correct motion; every loss '
                           'beyond 90 deg el declared within 20 ms (issue 8)'}


def separation(rows) -> str:
    """
    Whether a bound on the innovation alone could judge every case: the largest 20 ms rms
    of a run that ends in correct motion against the smallest peak within 20 ms of a loss.
    """
    correct = [r for r in rows if r['truth'] == 'correct']
    lost = [r for r in rows if r['truth'] == 'lost']
    if not correct or not lost:
        return ''
    high = max(correct, key=lambda r: r['innovation_rms_max_A'])
    low = min(lost, key=lambda r: r['innovation_rms_after_loss_A'])
    verdict = ('no fixed bound separates them' if low['innovation_rms_after_loss_A'] <=
               high['innovation_rms_max_A'] else 'a fixed bound between them separates them')
    return (f'innovation (20 ms rms): up to {high["innovation_rms_max_A"]:.2f} A in a run that '
            f'ends in correct motion ({high["case"]}), {low["innovation_rms_after_loss_A"]:.2f} '
            f'A at most in the 20 ms after a loss ({low["case"]}): {verdict}')


def _plot_lock_monitor(rows, profile: str, bound: float, path: pathlib.Path) -> None:
    """
    What a bound on the innovation alone has to separate, case by case: the largest 20 ms
    rms of a run that ends in correct motion, and within 20 ms of a loss; the wrong verdicts
    marked, the monitor's bound (below its speed weighing) drawn.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    runs = sorted((r for r in rows if r['truth'] in ('correct', 'lost')), key=lambda r: (
        r['innovation_rms_max_A'] if r['truth'] == 'correct' else
        r['innovation_rms_after_loss_A']))
    fig, ax = plt.subplots(figsize=(7, 0.16 * len(runs) + 1.5))
    for y, r in enumerate(runs):
        correct = r['truth'] == 'correct'
        x = r['innovation_rms_max_A'] if correct else r['innovation_rms_after_loss_A']
        ax.plot(x, y, 'o' if r['verdict'] == 'ok' else 'X', ms=6 if r['verdict'] == 'ok' else 9,
                color='tab:blue' if correct else 'tab:red')
        ax.text(x * 1.08, y, f'{r["case"]}' + ('' if r['verdict'] == 'ok' else
                                                f'  ({r["verdict"]})'), va='center', fontsize=6)
    ax.plot([], [], 'o', color='tab:blue', label='ends in correct motion: its largest')
    ax.plot([], [], 'o', color='tab:red', label='loses the angle: largest in the 20 ms after')
    ax.plot([], [], 'X', color='grey', label='the monitor\'s verdict wrong')
    ax.axvline(bound, color='k', ls='--', lw=0.8, label=f'innovation_max {bound:g} A')
    ax.set_xscale('log')
    ax.set_yticks([])
    ax.set_xlabel('innovation, 20 ms rms (A)')
    ax.set_title(f'lock monitor, {profile}: what a bound on the innovation alone must separate',
                 fontsize=9)
    ax.legend(fontsize=7, loc='lower right')
    ax.grid(True, axis='x', alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f'plot {path}')


# Persson Table 7.3 (p. 175): stability interval in % (R, J: the motor's; others: the model's)
TABLE_7_3 = {'L': (90, 105), 'R': (100, 200), 'K_m': (70, 160), 'K_f': (0, 1000),
             'K_C': (0, 1000), 'J': (100, 350)}
DOWN_7_3 = (0.97, 0.95, 0.9, 0.8, 0.7, 0.6, 0.5, 0.3, 0.1, 0.0)
UP_7_3 = (1.03, 1.05, 1.1, 1.2, 1.4, 1.6, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 7.0, 10.0)


def table_7_3_correct(cfg, name: str, factor: float) -> bool:
    """
    The sewing machine with one parameter off: no lost step, no lost lock, and it still
    reverses (>= 5 cycles/s: a heavier rotor or weaker magnets make the reversals slower,
    which is not instability; the thesis's 20/s is the nominal motor's).
    """
    from motor_drive.core.metrics import sewing_summary, summarise_speed
    if name in ('R', 'J'):          # the motor itself (series resistor, added inertia)
        key = 'm' if name == 'J' else name
        base = getattr(cfg.plant, key)
        cfg = dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, **{key: base * factor}))
    else:
        cfg = dataclasses.replace(cfg, model_error=dataclasses.replace(cfg.model_error,
                                                                       **{name: factor}))
    tr = run_in_process(cfg)
    s = sewing_summary(tr)
    return (not summarise_speed(tr, cfg.motor.phases)['lock_lost'] and s['lost_steps'] == 0
            and s['cycles_per_s'] >= 5.0)


def sweep_table_7_3(args) -> dict:
    cfg = load_scenario(resolve_scenario('h5'), {'run': {'duration': args.duration}},
                        args.profile)
    # K_f and K_C may vanish from the model (Table 7.3 goes to 0 %); the others may not
    res = stability_intervals(
        args.params or list(TABLE_7_3), TABLE_7_3, 'Table 7.3',
        lambda name: (DOWN_7_3 if name in ('K_f', 'K_C') else DOWN_7_3[:-1], UP_7_3),
        lambda name, f: table_7_3_correct(cfg, name, f))
    res['note'] = ('sewing machine (h5) of ' + str(args.duration) + ' s; grid: down ' +
                   str(list(DOWN_7_3)) + ', up ' + str(list(UP_7_3)) + '; correct: no lost '
                   'step, no lost lock, >= 5 cycles/s')
    return res


LOW_SPEEDS_RPM = (200, 150, 100, 80, 60, 50, 40, 35, 30, 25, 20, 15, 10, 5)


def low_speed_run(cfg, rpm: float) -> dict:
    """300 rpm, then ``rpm`` from 0.1 s to 0.5 s: the angle error over the last 0.3 s."""
    from motor_drive.core.control.speed import RPM
    ref = dataclasses.replace(cfg.reference, kind='step', positions=(300 * RPM, rpm * RPM),
                              t_start=0.1)
    tr = run_in_process(dataclasses.replace(cfg, reference=ref,
                                            run=dataclasses.replace(cfg.run, duration=0.5)))
    hold = tr['t'] >= 0.2
    err = np.degrees(np.abs(wrap_angle(tr['theta_hat'] - tr['theta_true'])))
    speed = tr['v_true'][hold] / RPM
    return {'rpm': rpm, 'angle_error_max_deg_el': float(err[hold].max()),
            'speed_mean_rpm': float(speed.mean()), 'speed_min_rpm': float(speed.min()),
            'lock_lost': bool(np.any(tr['status'] == 2))}


def sweep_low_speed(args) -> dict:
    cfg = load_scenario(resolve_scenario('h1'), profile=args.profile)
    rows, lowest = [], None
    for rpm in LOW_SPEEDS_RPM:
        print(f'\r  {rpm} rpm   ', end='', file=sys.stderr, flush=True)
        r = low_speed_run(cfg, float(rpm))
        rows.append(r)
        # steady: the cogging (and the estimate) may not stall it below half the speed
        if (r['lock_lost'] or r['angle_error_max_deg_el'] >= 30.0
                or r['speed_min_rpm'] < 0.5 * rpm):
            break
        lowest = rpm
    print(file=sys.stderr)
    for r in rows:
        print(f'{r["rpm"]:5.0f} rpm: angle error max {r["angle_error_max_deg_el"]:6.1f} deg el, '
              f'speed {r["speed_mean_rpm"]:7.1f} rpm mean, {r["speed_min_rpm"]:7.1f} min'
              f'{", LOCK LOST" if r["lock_lost"] else ""}')
    print(f'lowest steady speed (never below half of it) with the angle error < 30 deg el: '
          f'{lowest} rpm (thesis §7.7: 30-40 rpm)')
    return {'runs': rows, 'lowest_rpm': lowest, 'thesis': '30-40 rpm'}


def _payload(force: float) -> dict:
    """A payload put on over 50 ms as the step begins."""
    return {'step_time': 0.0, 'step_rise': 0.05, 'step_peak': force, 'step_level': force}


TABLE_LOAD = {'table_position': [0.03, 0.04, 0.05, 0.06],
              'table_force': [0.0, 25.0, 15.0, 30.0]}
# l_hold_load's step against each load, none at power-on (the start-up runs unloaded, as a
# drive's does): springs from the start (30 mm) that push F at the 50 mm target, a payload
# put on over 50 ms as the step begins (+: against the step), the force table with dry
# friction, dry friction alone. Dry friction two ways: the plant's tanh law, which creeps
# under any push, and Karnopp's stick (load.stiction) with the friction told to the hold
# (field_hold.friction); and either found by the start-up's run out and back
# (startup.friction_identification)
HOLDING_LOADS = {
    'no load': {},
    'spring +20 N': {'spring_k': 1000.0},
    'spring +40 N': {'spring_k': 2000.0},
    'payload +20 N': _payload(20.0),
    'payload +40 N': _payload(40.0),
    'payload -20 N': _payload(-20.0),
    'payload -40 N': _payload(-40.0),
    'table 0/25/15/30 N + 3 N Coulomb': {**TABLE_LOAD, 'coulomb': 3.0},
    'the same, sticking, hold told 3 N': {**TABLE_LOAD, 'coulomb': 3.0, 'stiction': True},
    'Coulomb 10 N': {'coulomb': 10.0},
    'Coulomb 10 N, sticking, hold told 10 N': {'coulomb': 10.0, 'stiction': True},
    'table + 3 N Coulomb, identified': {**TABLE_LOAD, 'coulomb': 3.0, 'identify': True},
    'Coulomb 10 N, identified': {'coulomb': 10.0, 'identify': True},
}
FRICTION_RUN = 0.02     # m: the identified rows' stroke (out and back at 0.1 and 0.05 m/s)


def holding_run(cfg) -> dict:
    """The held step's error at the end and over its last second, against the truth."""
    tr = run_in_process(cfg)
    target = cfg.reference.positions[-1]
    late = tr['t'] - tr['t'][0] >= cfg.run.duration - 1.0
    err = np.abs(tr['x_true'] - target)
    return {'final_error_mm': 1e3 * float(err[-1]),
            'last_second_max_mm': 1e3 * float(err[late].max()),
            'angle_error_max_deg_el': float(np.degrees(np.max(np.abs(
                wrap_angle(tr['theta_hat'] - tr['theta_true']))))),
            'lock_lost': bool(np.any(tr['status'] == 2)),
            'output_off': not tr['enabled'][-1]}     # a lost lock, or a refused start-up


def holding_loads(words) -> dict:
    """The rows of HOLDING_LOADS whose label holds one of ``words`` (all rows for none)."""
    if not words:
        return HOLDING_LOADS
    loads = {k: v for k, v in HOLDING_LOADS.items()
             if any(w.lower() in k.lower() for w in words)}
    if not loads:
        raise ConfigError(f'--loads {" ".join(words)}: no row of the holding sweep matches; '
                          f'its rows: {", ".join(HOLDING_LOADS)}')
    return loads


def sweep_holding(args) -> dict:
    """
    Each load with the scenario's noise seed and ``--seeds`` - 1 more (seed + 1, ...): a
    held glider's error is a matter of tenths of a millimetre, which one noise draw moves
    (the table row on the real motor: 0.07-0.99 mm over three seeds). ``--set`` overrides
    apply to every run, over the row's load.
    """
    if args.seeds < 1:
        raise ConfigError(f'--seeds {args.seeds}: at least 1')
    extra = parse_overrides(args.set)
    loads = holding_loads(args.loads)
    rows = []
    for label, row in loads.items():
        load = {k: v for k, v in row.items() if k != 'identify'}
        over = {'load': {'spring_k': 0.0, **load}}
        if load.get('stiction'):
            over['controller'] = {'field_hold': {'friction': load['coulomb']}}
        if row.get('identify'):
            over['startup'] = {'friction_identification': FRICTION_RUN}
        cfg = load_scenario(resolve_scenario('l_hold_load'), merge(over, extra),
                            profile=args.profile)
        for seed in range(cfg.run.seed, cfg.run.seed + args.seeds):
            print(f'\r  {label:40s} seed {seed}', end='', file=sys.stderr, flush=True)
            run = dataclasses.replace(cfg.run, seed=seed)
            rows.append({'load': label, 'seed': seed,
                         **holding_run(dataclasses.replace(cfg, run=run))})
    print(file=sys.stderr)
    for label in loads:
        runs = [r for r in rows if r['load'] == label]
        final = [r['final_error_mm'] for r in runs]
        lost = sum(r['lock_lost'] for r in runs)
        off = sum(r['output_off'] for r in runs)
        print(f'{label:40s} final {min(final):5.2f}-{max(final):5.2f} mm, angle error max '
              f'{max(r["angle_error_max_deg_el"] for r in runs):5.1f} deg el'
              f'{f", LOCK LOST {lost} of {len(runs)}" if lost else ""}'
              f'{f", OUTPUT OFF {off} of {len(runs)}" if off else ""}')
    worst = max(r['final_error_mm'] for r in rows)
    print(f'largest static error over {args.seeds} seed(s): {worst:.2f} mm (issue 8: <= 0.3 mm; '
          f'thesis L-E3: 1 and 4 mm)')
    return {'runs': rows, 'largest_final_error_mm': worst}


def sweep_hsm_startup(args) -> dict:
    from motor_drive.core.metrics import summarise_speed
    cfg = load_scenario(resolve_scenario('h1'), {'startup': {
        'method': 'pulses', 'pulse_estimate': args.estimate}}, args.profile)
    rng = np.random.default_rng(args.seed)
    ok, errors, fails = 0, [], []
    for i in range(args.runs):
        print(f'\r  HSM start-up run {i + 1}/{args.runs}', end='', file=sys.stderr, flush=True)
        theta0 = float(rng.uniform(0.0, 2 * math.pi))
        motor = int(rng.integers(2, 1 << 31))          # any motor but the table's (1)
        run = dataclasses.replace(cfg.run, x0=theta0, seed=int(rng.integers(1 << 31)))
        pulses = dataclasses.replace(cfg.pulses, spread_seed=motor)
        tr = run_in_process(dataclasses.replace(cfg, run=run, pulses=pulses))
        su = tr.startup
        err = math.degrees(float(wrap_angle(su.theta_e - cfg.motor.p * theta0)))
        errors.append(err)
        s = summarise_speed(tr, cfg.motor.phases) if tr.n else None
        good = su.ok and s is not None and not s['lock_lost'] and s['reach_time_s'] < 0.12
        ok += good
        if not good:
            fails.append({'theta0_rad': theta0, 'motor': motor, 'angle_error_deg_el': err,
                          'reason': su.reason or ('lock lost' if s['lock_lost'] else 'slow')})
    print(file=sys.stderr)
    e = np.abs(errors)
    res = {'runs': args.runs, 'estimate': args.estimate, 'success_percent': 100.0 * ok / args.runs,
           'detection_error_sigma_deg_el': float(np.std(errors)),
           'detection_error_max_deg_el': float(e.max()), 'failures': fails,
           'target': '>= 99 % reach 1000 rpm without lost lock (issue 9; thesis H1)'}
    print(f'HSM start-up (pulses, {args.estimate}, {args.runs} random angles, each on its own '
          f'motor): {res["success_percent"]:.1f} % reach 1000 rpm within 0.12 s without lost '
          f'lock; detection error sigma {res["detection_error_sigma_deg_el"]:.1f}, max '
          f'{res["detection_error_max_deg_el"]:.1f} deg el')
    return res


EFFICIENCY_WINDOW = 0.2    # s: the powers are means over the last part of each run


def efficiency_run(cfg, psi: float, rpm: float) -> dict:
    """H6 at one psi and speed: the powers of Persson (7.16)-(7.21) from the plant's truth."""
    from motor_drive.core.control.speed import RPM
    from motor_drive.core.motors.iron_loss import operating_point
    speed = dataclasses.replace(cfg.controller.speed, psi=psi)
    c = dataclasses.replace(
        cfg, controller=dataclasses.replace(cfg.controller, speed=speed),
        reference=dataclasses.replace(cfg.reference, positions=(0.0, rpm * RPM)))
    tr = run_in_process(c)
    w = np.flatnonzero(tr['t'] > tr['t'][-1] - EFFICIENCY_WINDOW)[:-1]
    i, W = tr['i_ab_true'][w], float(np.mean(tr['v_true'][w]))
    mp, b = cfg.true_motor, cfg.load.viscous
    # (7.17) at the winding terminals: u_k is held over [k, k+1], the current moves meanwhile
    # (0.1 rad el at 1000 rpm): the trapezoid of the current, not its sample at k
    i_mid = 0.5 * (i + tr['i_ab_true'][w + 1])
    p_el = float(np.mean(np.sum(tr['u_ab'][w] * i_mid, axis=1)))
    p_load = b * W ** 2                                   # (7.18): the DC motor's torque b W
    res = {'psi_deg': psi, 'rpm': W / RPM, 'P_el_W': p_el, 'P_load_W': p_load,
           'P_j_W': float(mp.R * np.mean(np.sum(i * i, axis=1))),                 # (7.19)
           'lock_lost': bool(np.any(tr['status'] == 2)),
           'reached': abs(W / RPM - rpm) < 0.02 * rpm}
    res['P_fer_plus_P_f_W'] = p_el - p_load - res['P_j_W']                        # (7.20)
    res['efficiency'] = p_load / p_el if p_el > 0.0 else math.nan                 # (7.21)
    try:
        op = operating_point(mp, c.plant.core_loss_resistance, psi, rpm * RPM, b * rpm * RPM)
        res['efficiency_closed_form'] = op.efficiency if op.current <= c.controller.i_max \
            else math.nan                                 # beyond the current limit
    except ValueError:
        res['efficiency_closed_form'] = math.nan
    return res


def sweep_efficiency(args) -> dict:
    cfg = load_scenario(resolve_scenario('h6'), profile=args.profile)
    if not cfg.plant.core_loss_resistance:
        raise ConfigError('efficiency: plant.core_loss_resistance is 0: without iron losses '
                          'the optimum is psi = 0 by construction (Persson §7.6.6)')
    res = {'speeds': {}, 'thesis': 'best efficiency near psi = -60 deg el at 500 and '
           '1000 rpm, about +10 % over psi = 0 (Fig. 7.15)'}
    for rpm in args.rpm:
        rows = []
        for psi in args.psi:
            print(f'\r  {rpm:.0f} rpm, psi {psi:+.0f} deg el   ', end='', file=sys.stderr,
                  flush=True)
            rows.append(efficiency_run(cfg, float(psi), float(rpm)))
        good = [r for r in rows if r['reached'] and not r['lock_lost']]
        best = max(good, key=lambda r: r['efficiency'])
        zero = next((r for r in good if r['psi_deg'] == 0.0), None)
        res['speeds'][f'{rpm:.0f}'] = {
            'runs': rows, 'best_psi_deg': best['psi_deg'], 'best_efficiency': best['efficiency'],
            'gain_over_psi_0': best['efficiency'] - zero['efficiency'] if zero else None}
    print(file=sys.stderr)
    for rpm, r in res['speeds'].items():
        print(f'{rpm} rpm: psi  P_el  P_load  P_j  P_fer+P_f  efficiency (closed form)')
        for x in r['runs']:
            flag = '' if x['reached'] else '  (speed not reached)'
            flag += '  LOCK LOST' if x['lock_lost'] else ''
            print(f'  {x["psi_deg"]:+5.0f} {x["P_el_W"]:6.2f} {x["P_load_W"]:6.2f} '
                  f'{x["P_j_W"]:5.2f} {x["P_fer_plus_P_f_W"]:6.2f}   {x["efficiency"]:.3f} '
                  f'({x["efficiency_closed_form"]:.3f}){flag}')
        gain = r['gain_over_psi_0']
        print(f'  best: psi {r["best_psi_deg"]:+.0f} deg el, efficiency '
              f'{r["best_efficiency"]:.3f}'
              + (f', {100 * gain:+.1f} points over psi = 0' if gain is not None else ''))
    print(f'thesis: {res["thesis"]}')
    suffix = '' if args.profile == 'exact' else f'.{args.profile}'
    _plot_efficiency(res, args.out / f'efficiency{suffix}.png')
    return res


def _plot_efficiency(res: dict, path: pathlib.Path) -> None:
    """Efficiency against psi per speed, simulated and closed form (thesis Fig. 7.15)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for rpm, r in res['speeds'].items():
        runs = [x for x in r['runs'] if x['reached'] and not x['lock_lost']]
        psi = [x['psi_deg'] for x in runs]
        line, = ax.plot(psi, [x['efficiency'] for x in runs], 'o-', label=f'{rpm} rpm')
        ax.plot([x['psi_deg'] for x in r['runs']],
                [x['efficiency_closed_form'] for x in r['runs']], '--',
                color=line.get_color(), label=f'{rpm} rpm, closed form')
    ax.axvline(-60.0, color='grey', lw=0.8, ls=':', label='thesis optimum')
    ax.set_xlabel('commutation angle psi (deg el)')
    ax.set_ylabel('efficiency P_load / P_el')
    ax.set_title('H6: HSM efficiency against psi (Persson Fig. 7.15)')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f'plot {path}')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n')[1])
    sub = ap.add_subparsers(dest='sweep', required=True)
    cap = sub.add_parser('capture', help='L-S3 initial-error capture')
    cap.add_argument('--runs', type=int, default=21)
    cap.add_argument('--range-mm', type=float, default=20.0)
    rob = sub.add_parser('robustness', help='L-E5 Table 6.2 intervals')
    rob.add_argument('--params', nargs='*', choices=list(TABLE_6_2))
    st = sub.add_parser('startup', help='start-up success rate from random positions')
    st.add_argument('--runs', type=int, default=200)
    st.add_argument('--seed', type=int, default=9)
    st.add_argument('--duration', type=float, default=0.3, help='L-E2 part (s)')
    st.add_argument('--method', choices=('mam', 'dc_alignment'), default='mam')
    st.add_argument('--no-homing', action='store_true',
                    help='detection alone: no homing to the lower end stop (the pole pair '
                         'is the table\'s guess)')
    st.add_argument('--other-motors', action='store_true',
                    help='each run on a motor with other magnets than the MAM table was '
                         'calibrated on (its own magnet-irregularity seed)')
    st.add_argument('--graph', action='store_true',
                    help='run each start-up through the ROS 2 graph (motor_drive_suite)')
    st.add_argument('--composed', action='store_true', help='with --graph: one process')
    mo = sub.add_parser('motors', help='random motor instances, start-up included')
    mo.add_argument('--runs', type=int, default=200)
    mo.add_argument('--seed', type=int, default=8)
    mo.add_argument('--duration', type=float, default=0.3, help='L-E2 part (s)')
    mo.add_argument('--known-start', action='store_true',
                    help='L-E2 from its known start, no standstill detection and homing')
    t73 = sub.add_parser('table-7-3', help='H4: Table 7.3 intervals on the sewing machine')
    t73.add_argument('--params', nargs='*', choices=list(TABLE_7_3))
    t73.add_argument('--duration', type=float, default=0.5, help='sewing machine (s)')
    sub.add_parser('low-speed', help='HSM: the lowest steady speed (Persson §7.7)')
    hs = sub.add_parser('hsm-startup', help='HSM: pulses, EKF init, 0 -> 1000 rpm')
    hs.add_argument('--runs', type=int, default=200)
    hs.add_argument('--seed', type=int, default=10)
    hs.add_argument('--estimate', choices=('table', 'atan'), default='table',
                    help='S-HSM2 look-up (default) or S-HSM1 atan2')
    lm = sub.add_parser('lock-monitor', help='the lock monitor\'s verdicts against the truth')
    lm.add_argument('--set', action='append', metavar='SECTION.KEY=VALUE',
                    help='override a config value of every case, e.g. --set '
                         'ekf.load_walk_moving=100')
    ho = sub.add_parser('holding', help='the held step against loads up to the force limit')
    ho.add_argument('--seeds', type=int, default=1, help='noise seeds per load (default 1)')
    ho.add_argument('--loads', nargs='+', metavar='WORD',
                    help='only the rows whose label holds one of these words (e.g. payload)')
    ho.add_argument('--set', action='append', metavar='SECTION.KEY=VALUE',
                    help='override a config value of every run, e.g. --set "ekf.R1=[...]"')
    ef = sub.add_parser('efficiency', help='H6: efficiency against the commutation angle')
    ef.add_argument('--psi', type=float, nargs='+', default=list(range(-90, 51, 10)),
                    help='commutation angles (deg el)')
    ef.add_argument('--rpm', type=float, nargs='+', default=[500.0, 1000.0])
    ap.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/sweeps'))
    ap.add_argument('--profile', choices=PROFILES, default='exact',
                    help='plant: the exact model or config/profiles/real_motor.yaml')
    args = ap.parse_args(argv)
    try:
        res = {'capture': sweep_capture, 'robustness': sweep_robustness,
               'startup': sweep_startup, 'motors': sweep_motors,
               'hsm-startup': sweep_hsm_startup, 'table-7-3': sweep_table_7_3,
               'low-speed': sweep_low_speed, 'efficiency': sweep_efficiency,
               'lock-monitor': sweep_lock_monitor, 'holding': sweep_holding}[args.sweep](args)
    except ConfigError as exc:
        print(f'motor_drive_sweep: {exc}', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    suffix = '' if args.profile == 'exact' else f'.{args.profile}'
    path = args.out / f'{args.sweep}{suffix}.json'
    path.write_text(json.dumps(res, indent=2) + '\n')
    print(f'written {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
