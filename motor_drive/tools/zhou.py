"""
motor_drive_zhou: Zhou 2018's Table 5.1 on the simulated rig, with the thesis beside it.

  table   every row of Table 5.1 (designs (i)-(iv), friction compensation, the MRPS through
          LRHC) on every test (speed steps, sinusoid, cubic), in-process from the scenario
          z_sinusoid (the tests change its reference only); prints the p-p position error
          in mechanical degrees against the encoder, initial / running, next to the thesis's;
          checks the orderings of digest §6.6 and the key claim (row 7 within 0.1 deg of
          row 3 or 4); writes runs/zhou/table.json and table.png (error vs time, reversals
          marked).
  findings  the EKF fusion of the MRPS with the back-EMF angle (Fig. 3.5) and the detent in
          the estimated torque at 100 rpm (Fig. 5.20).
  calibrate  the grid search of row 1 (bandwidth, friction, detent) against the thesis.
  filter  the grid of the Q entries Zhou does not give (speed, angle, load) by speed error.
  sources  the sinusoid on row 7's design with each angle source (encoder, MRPS through
          LRHC with 10 / 2 / 0 harmonics, back-EMF, fused, raw).
"""

import argparse
import concurrent.futures
import dataclasses
import json
import math
import os
import pathlib
import sys

import numpy as np

from motor_drive.core.errors import ConfigError
from motor_drive.core.metrics import reversals, tracking_pp
from motor_drive.core.scenario import load_scenario, merge, run_in_process
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['ROWS', 'TESTS', 'THESIS', 'run_cell', 'main']

ENCODER = {'source': 'encoder'}


@dataclasses.dataclass(frozen=True)
class Row:
    """One row of Table 5.1: a design, friction compensation, the sensor."""

    number: int
    label: str
    design: str
    fc: bool = False
    lrhc: bool = False

    beyond: bool = False        # not the thesis's: compensation at every speed, a stiffer loop

    def overrides(self) -> dict:
        out = {'controller': {'pid': {'design': self.design, 'friction_compensation': self.fc}}}
        if self.beyond:
            out['controller']['pid'].update(fc_threshold=1e4, bandwidth=BEYOND_BANDWIDTH)
        if not self.lrhc:
            out['position_sensor'] = ENCODER
        return out


ROWS = (Row(1, '(i) PID', 'i'), Row(2, '(ii) + speed fb', 'ii'),
        Row(3, '(iii) + speed/acc ff', 'iii'), Row(4, '(iii) + FC', 'iii', fc=True),
        Row(5, '(iv) all', 'iv'), Row(6, '(iv) + FC', 'iv', fc=True),
        Row(7, '(iii) + FC, MRPS+LRHC', 'iii', fc=True, lrhc=True),
        Row(8, 'beyond: FC, 25 Hz, MRPS', 'iii', fc=True, lrhc=True, beyond=True),
        Row(9, 'beyond: FC, 25 Hz, enc.', 'iii', fc=True, beyond=True))
# rows 8/9: the position loop's triple pole at 25 Hz, where rows 1-7 have row 1's 15 Hz
# (calibrated to the thesis's row 1): the sensor's LRHC residual and noise allow it
BEYOND_BANDWIDTH = 2 * math.pi * 25.0

# Zhou §5.2 / digest §6.3: the speed steps 50 ... 250 rpm (level time assumed 1 s); the
# sinusoid of the scenario; the cubic test reconstructed (ABB's is not published): rest-to-rest
# cubics +2 pi, -pi, +pi/2, -3 pi/2, 0.75 s each, starting 2.5 deg ahead of the rotor
TESTS = {
    'steps': {'run': {'duration': 5.0},
              'reference': {'kind': 'speed_steps', 'period': 1.0,
                            'positions': [5.2360, 10.472, 15.708, 20.944, 26.180]}},
    'sinusoid': {},
    'cubic': {'run': {'duration': 3.5},
              'reference': {'kind': 'cubic', 'period': 0.75,
                            'positions': [0.04363, 6.32682, 3.18523, 4.75603, 0.04363]}},
}

# Zhou Table 5.1 (digest §6.5), deg mech p-p: test -> (initial, running); None: not given
THESIS = {
    1: {'steps': (1.07, 1.40), 'sinusoid': (None, 1.89), 'cubic': (2.68, 2.08)},
    2: {'steps': (1.91, 1.08), 'sinusoid': (None, 6.88), 'cubic': (2.46, 4.03)},
    3: {'steps': (1.20, 1.45), 'sinusoid': (None, 1.67), 'cubic': (3.65, 1.11)},
    4: {'sinusoid': (None, 1.64), 'cubic': (4.22, 1.10)},
    5: {'steps': (0.80, 1.01), 'sinusoid': (None, 1.29), 'cubic': (2.67, 1.76)},
    6: {'sinusoid': (None, 1.16), 'cubic': (2.61, 1.66)},
    7: {'steps': (1.15, 1.52), 'sinusoid': (None, 1.58), 'cubic': (3.69, 1.19)},
}
# beyond the thesis (issue 10 §4): the low-cost sensor below the thesis's encoder figures
# (rows 3/4) on the sinusoid and the cubic's running part
THESIS[8] = THESIS[9] = {'sinusoid': (None, 1.64), 'cubic': (3.65, 1.10)}

# digest §6.6: the orderings a simulation should reproduce, (test, window, rows best first)
ORDERINGS = (
    ('sinusoid', 'R', (6, 5, 7, 4, 3, 1, 2)), ('cubic', 'R', (4, 3, 7, 6, 5, 1, 2)),
    ('cubic', 'I', (2, 6, 5, 1, 3, 7, 4)), ('steps', 'I', (5, 1, 7, 3, 2)),
    ('steps', 'R', (5, 2, 1, 3, 7)),
)


def cell_config(scenario: str, row: Row, test: str, profile: str = 'exact', extra=None):
    """The DriveConfig of one cell of the table."""
    over = merge(merge(TESTS[test], row.overrides()), extra or {})
    return load_scenario(resolve_scenario(scenario), over, profile)


def run_cell(scenario: str, row: Row, test: str, profile: str = 'exact', extra=None,
             keep_trace: bool = False) -> dict:
    """Run one cell in-process; return its p-p figures (and the error trace if asked)."""
    cfg = cell_config(scenario, row, test, profile, extra)
    trace = run_in_process(cfg)
    out = {'row': row.number, 'test': test, **tracking_pp(trace, cfg.reference.initial_window),
           'completed': bool(trace['enabled'].all())}
    if keep_trace:
        t = trace['t'] - trace['t'][0]
        out['t'] = t[::20].tolist()
        out['error_deg'] = np.degrees(trace['x_ref'] - trace['encoder'])[::20].tolist()
        out['reversals'] = reversals(t, trace['x_ref'])
    return out


def _cells():
    return [(row, test) for row in ROWS for test in TESTS if test in THESIS[row.number]]


def _fmt(ours: dict, thesis: tuple, initial: bool) -> str:
    if not initial:
        return f'{ours["pp_running_deg_mech"]:5.2f} ({thesis[1]:.2f})'
    return (f'{ours["pp_initial_deg_mech"]:4.2f}/{ours["pp_running_deg_mech"]:4.2f} '
            f'({thesis[0]:.2f}/{thesis[1]:.2f})')


def print_table(results: dict) -> None:
    """Table 5.1's shape: rows x tests, ours (thesis)."""
    print('Zhou 2018 Table 5.1, p-p position error, deg mech against the encoder: '
          'ours (thesis); steps and cubic initial/running')
    print(f'{"#":>2} {"design":24} {"steps I/R":>24} {"sinusoid":>14} {"cubic I/R":>24}')
    for row in ROWS:
        cells = []
        for test, width in (('steps', 24), ('sinusoid', 14), ('cubic', 24)):
            r = results.get((row.number, test))
            cells.append(f'{_fmt(r, THESIS[row.number][test], test != "sinusoid"):>{width}}'
                         if r else f'{"-":>{width}}')
        print(f'{row.number:>2} {row.label:24} ' + ' '.join(cells))


def figure(results: dict, test: str, window: str) -> dict:
    """{row: figure} of one column ('I' initial, 'R' running)."""
    key = 'pp_initial_deg_mech' if window == 'I' else 'pp_running_deg_mech'
    return {n: r[key] for (n, t), r in results.items() if t == test}


def check_claims(results: dict) -> list:
    """The orderings of digest §6.6 and the key claim; (text, holds) per check."""
    out = []
    for test, window, order in ORDERINGS:
        f = figure(results, test, window)
        ours = sorted(order, key=lambda n: f[n])
        # pairs the thesis orders; how many our run keeps
        pairs = [(a, b) for i, a in enumerate(order) for b in order[i + 1:]]
        kept = sum(f[a] <= f[b] for a, b in pairs)
        out.append((f'{test} {window}: thesis {" < ".join(map(str, order))}; ours '
                    f'{" < ".join(map(str, ours))} ({kept}/{len(pairs)} pairs kept)',
                    kept == len(pairs)))
    for test, window in (('steps', 'I'), ('steps', 'R'), ('sinusoid', 'R'), ('cubic', 'I'),
                         ('cubic', 'R')):
        f = figure(results, test, window)
        gap = min(abs(f[7] - f[n]) for n in (3, 4) if n in f)
        out.append((f'row 7 (MRPS + LRHC) vs encoder rows 3/4, {test} {window}: '
                    f'{gap:.3f} deg (claim <= 0.1)', gap <= 0.1))
    for test in ('sinusoid', 'cubic'):
        f = figure(results, test, 'R')
        if 8 in f:
            out.append((f'beyond: row 8 on the MRPS, {test} R {f[8]:.2f} deg below the '
                        f'thesis\'s encoder {THESIS[8][test][1]:.2f}', f[8] < THESIS[8][test][1]))
        if 8 in f and 9 in f:
            out.append((f'beyond: row 8 on the MRPS within 0.1 deg of row 9 on the encoder, '
                        f'{test} R: {abs(f[8] - f[9]):.3f} deg', abs(f[8] - f[9]) <= 0.1))
    return out


def _plot(traces: list, path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(traces), 1, figsize=(9, 2.2 * len(traces)), sharex=False)
    for ax, r in zip(np.atleast_1d(axes), traces):
        ax.plot(r['t'], r['error_deg'], lw=0.8)
        for tr in r['reversals']:
            ax.axvline(tr, color='grey', lw=0.5, ls=':')
        ax.set_ylabel('r - x [deg]')
        ax.set_title(f'row {r["row"]}, {r["test"]}: p-p {r["pp_running_deg_mech"]:.2f} deg '
                     f'running (dotted: reversals)', fontsize=9)
    np.atleast_1d(axes)[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def table(scenario: str, out: pathlib.Path, jobs: int, profile: str) -> int:
    cells = _cells()
    print(f'{len(cells)} runs on {jobs} processes ({profile} plant) ...', flush=True)
    results, traces = {}, []
    with concurrent.futures.ProcessPoolExecutor(jobs) as pool:
        futures = {pool.submit(run_cell, scenario, row, test, profile,
                               keep_trace=test == 'sinusoid' and row.number in (1, 3, 7)):
                   (row.number, test) for row, test in cells}
        for done in concurrent.futures.as_completed(futures):
            r = done.result()
            results[futures[done]] = r
            print(f'  row {r["row"]} {r["test"]:8}: running p-p {r["pp_running_deg_mech"]:.3f}'
                  f' deg', flush=True)
            if 't' in r:
                traces.append(r)
    print_table(results)
    claims = check_claims(results)
    for text, holds in claims:
        print(f'  [{"yes" if holds else "no "}] {text}')
    out.mkdir(parents=True, exist_ok=True)
    _plot(sorted(traces, key=lambda r: r['row']), out / 'table.png')
    (out / 'table.json').write_text(json.dumps({
        'profile': profile, 'scenario': scenario,
        'cells': [{k: v for k, v in r.items() if k not in ('t', 'error_deg')}
                  for r in results.values()],
        'claims': [{'check': t, 'holds': h} for t, h in claims]}, indent=1))
    print(f'written {out / "table.json"} and {out / "table.png"}')
    return 0 if all(r['completed'] for r in results.values()) else 1


# row-1 calibration grid (issue 10 §4 allows it: the rig's data are unknown): the position
# loop's bandwidth, the dry friction (static 4/3 of Coulomb) and the 4N detent
GRID = {'bandwidth_hz': (10.0, 15.0, 20.0, 25.0), 'coulomb': (0.01, 0.015, 0.02, 0.03),
        'K_C': (0.01, 0.02, 0.04)}


def grid_extra(bandwidth_hz: float, coulomb: float, K_C: float) -> dict:
    """The overrides of one calibration point."""
    return {'controller': {'pid': {'bandwidth': 2 * math.pi * bandwidth_hz}},
            'load': {'coulomb': coulomb, 'static': coulomb * 4.0 / 3.0},
            'motor': {'K_C': K_C}}


def row1_cost(figures: dict) -> float:
    """Sum of squared relative errors over row 1's five figures."""
    cost = 0.0
    for test, (initial, running) in THESIS[1].items():
        r = figures[test]
        cost += ((r['pp_running_deg_mech'] - running) / running) ** 2
        if initial is not None:
            cost += ((r['pp_initial_deg_mech'] - initial) / initial) ** 2
    return cost


def calibrate(scenario: str, jobs: int) -> int:
    """Grid search of row 1 (design i) against Zhou's figures; print every point, the best."""
    import itertools
    points = list(itertools.product(*GRID.values()))
    print(f'row 1 on {len(points)} points x {len(THESIS[1])} tests ({jobs} processes) ...')
    figures = {p: {} for p in points}
    with concurrent.futures.ProcessPoolExecutor(jobs) as pool:
        futures = {pool.submit(run_cell, scenario, ROWS[0], test, 'exact', grid_extra(*p)):
                   (p, test) for p in points for test in THESIS[1]}
        for done in concurrent.futures.as_completed(futures):
            p, test = futures[done]
            figures[p][test] = done.result()
    costs = sorted((row1_cost(f), p) for p, f in figures.items())
    for cost, p in costs:
        f = figures[p]
        print(f'  bandwidth {p[0]:4.0f} Hz  coulomb {p[1]:.3f}  K_C {p[2]:.3f}: cost {cost:.3f}'
              f'  steps {f["steps"]["pp_initial_deg_mech"]:.2f}/'
              f'{f["steps"]["pp_running_deg_mech"]:.2f}  sinusoid '
              f'{f["sinusoid"]["pp_running_deg_mech"]:.2f}  cubic '
              f'{f["cubic"]["pp_initial_deg_mech"]:.2f}/{f["cubic"]["pp_running_deg_mech"]:.2f}')
    print(f'best: {dict(zip(GRID, costs[0][1]))} (thesis row 1: steps 1.07/1.40, sinusoid '
          f'1.89, cubic 2.68/2.08)')
    return 0


# Q of speed, angle and load of Zhou's filter (not given): chosen by the smallest rms speed
# error (the speed feedback's signal) on the speed steps, design (iii) on the encoder
Q_GRID = {'speed': (1e-4, 1e-3, 1e-2, 1e-1), 'angle': (1e-10, 1e-8, 1e-6),
          'load': (1e-8, 1e-6, 1e-4)}


def speed_error(scenario: str, q: tuple) -> tuple:
    """(rms, max) of the filter's speed error (rad/s) with Q = [1, 1, *q], 2.5 s of steps."""
    trace = run_in_process(cell_config(scenario, ROWS[2], 'steps', 'exact', {
        'run': {'duration': 2.5}, 'ekf': {'R1': [1.0, 1.0, *q]}}))
    e = (trace['x_hat'][:, 2] - trace['v_true'])[2000:]
    return float(np.sqrt(np.mean(e ** 2))), float(np.abs(e).max())


def tune_filter(scenario: str, jobs: int) -> int:
    import itertools
    points = list(itertools.product(*Q_GRID.values()))
    print(f'Zhou\'s filter, Q = [1, 1, speed, angle, load], {len(points)} points ...')
    with concurrent.futures.ProcessPoolExecutor(jobs) as pool:
        errors = dict(zip(points, pool.map(speed_error, [scenario] * len(points), points)))
    for q, (rms, peak) in sorted(errors.items(), key=lambda kv: kv[1][0]):
        print(f'  Q speed {q[0]:.0e} angle {q[1]:.0e} load {q[2]:.0e}: speed error rms '
              f'{rms:.3f} rad/s, max {peak:.3f}')
    return 0


def findings(scenario: str, out: pathlib.Path) -> int:
    """The fusion experiment (Fig. 3.5) and the detent in the torque estimate (Fig. 5.20)."""
    from motor_drive.tools.zhou_findings import detent, fusion
    f = fusion(scenario)
    print('EKF fusion at -300 rpm (Zhou §3.3, Fig. 3.5), p-p of the position estimate, deg '
          'mech against the encoder; the MRPS aligned, not compensated (fusion came before LRHC)')
    for r_emf, thesis in ((0.1, 0.51), (0.5, 0.61), (1.0, 0.71)):
        print(f'  MRPS + back-EMF, R_MRPS = 1, R_emf = {r_emf:<3g}: '
              f'{f[f"fused_R_emf_{r_emf:g}_pp_deg_mech"]:.3f} (thesis {thesis})')
    print(f'  back-EMF alone: filter {f["filter_on_back_emf_pp_deg_mech"]:.3f}, the angle '
          f'itself {f["back_emf_angle_pp_deg_mech"]:.3f}; MRPS alone: filter '
          f'{f["filter_on_mrps_pp_deg_mech"]:.3f} (thesis: fusion never beats back-EMF alone)')
    print(f'  beyond: the MRPS through LRHC, then fused (R_emf 0.1): '
          f'{f["fused_lrhc_R_emf_0.1_pp_deg_mech"]:.3f}')
    d = detent(scenario)
    print(f'detent (Zhou §5.6.2, Fig. 5.20): the load estimate at {d["rpm"]:g} rpm over '
          f'{d["window_s"]:.1f} s (one revolution) has {d["peaks"]} peaks, dominant order '
          f'{d["dominant_order_per_rev"]} per revolution (thesis: 50 peaks); order 50 '
          f'{1e3 * d["order_50_amplitude_nm"]:.2f} mN m, order 200 (the 4N cogging) '
          f'{1e3 * d["order_200_amplitude_nm"]:.2f} mN m')
    out.mkdir(parents=True, exist_ok=True)
    (out / 'findings.json').write_text(json.dumps({'fusion': f, 'detent': d}, indent=1))
    print(f'written {out / "findings.json"}')
    return 0


# the angle sources of the position loop (issue 10 §1), each on row 7's design
ANGLE_SOURCES = (
    ('encoder', {'source': 'encoder'}),
    ('MRPS + LRHC (10 harmonics)', {'source': 'mrps_lrhc'}),
    ('MRPS + LRHC, 2 harmonics', {'source': 'mrps_lrhc', 'lrhc_order': 2}),
    ('MRPS aligned, uncompensated', {'source': 'mrps_lrhc', 'lrhc_order': 0}),
    ('back-EMF (MRPS + LRHC below 4 rad/s)', {'source': 'back_emf'}),
    ('MRPS + LRHC fused with back-EMF', {'source': 'mrps_lrhc+back_emf'}),
    ('MRPS raw (its 5 deg offset)', {'source': 'mrps'}),
)


def sources(scenario: str) -> int:
    """The sinusoid on row 7's design (iii) + FC with each angle source."""
    print(f'{scenario} sinusoid, design (iii) + FC, p-p position error against the encoder '
          f'(deg mech, running part):')
    for label, sensor in ANGLE_SOURCES:
        r = run_cell(scenario, ROWS[6], 'sinusoid', extra={'position_sensor': sensor})
        fate = '' if r['completed'] else '  (the drive stopped: output off)'
        print(f'  {label:40} {r["pp_running_deg_mech"]:8.3f}{fate}')
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n')[1])
    sub = ap.add_subparsers(dest='cmd', required=True)
    tab = sub.add_parser('table', help='Table 5.1')
    tab.add_argument('--scenario', default='z_sinusoid')
    tab.add_argument('--profile', default='exact', choices=('exact', 'real_motor'))
    tab.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    tab.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/zhou'))
    cal = sub.add_parser('calibrate', help='grid search of row 1 against the thesis')
    cal.add_argument('--scenario', default='z_sinusoid')
    cal.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    flt = sub.add_parser('filter', help='grid of the unknown Q of Zhou\'s filter')
    flt.add_argument('--scenario', default='z_sinusoid')
    flt.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    fnd = sub.add_parser('findings', help='the fusion experiment and the detent')
    fnd.add_argument('--scenario', default='z_sinusoid')
    fnd.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/zhou'))
    src = sub.add_parser('sources', help='the sinusoid with each angle source')
    src.add_argument('--scenario', default='z_sinusoid')
    args = ap.parse_args(argv)
    try:
        if args.cmd == 'sources':
            return sources(args.scenario)
        if args.cmd == 'findings':
            return findings(args.scenario, args.out)
        if args.cmd == 'filter':
            return tune_filter(args.scenario, max(1, args.jobs))
        if args.cmd == 'calibrate':
            return calibrate(args.scenario, max(1, args.jobs))
        return table(args.scenario, args.out, max(1, args.jobs), args.profile)
    except ConfigError as exc:
        print(f'motor_drive_zhou: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
