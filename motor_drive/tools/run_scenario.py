"""
motor_drive_scenario: run scenarios in-process (core blocks only, no DDS), fast.

Writes summary.json and plot.png per scenario to runs/inprocess/<name>/ and prints the
short report; ``--all`` runs every shipped scenario and prints a table.
"""

import argparse
import pathlib
import sys
import time

from motor_drive.core.config import parse_yaml
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import load_scenario, PROFILES, run_in_process
from motor_drive.tools.report import format_report, format_startup, startup_summary, \
    write_report
from motor_drive.tools.scenarios import resolve_scenario, scenario_names

__all__ = ['main', 'parse_overrides']


def parse_overrides(items) -> dict:
    """Turn ['controller.hold_current=0', ...] into {'controller': {'hold_current': 0}}."""
    out: dict = {}
    for item in items or ():
        key, sep, value = item.partition('=')
        if not sep or '.' not in key:
            raise ConfigError(f'--set {item!r}: expected section.key=value')
        section, name = key.split('.', 1)
        out.setdefault(section, {})[name] = parse_yaml(value)
    return out


def _progress(k: int, n: int) -> None:
    print(f'\r  sample {k}/{n} ({100.0 * k / n:5.1f} %)', end='', file=sys.stderr, flush=True)


def run_one(name: str, out_root: pathlib.Path, overrides: dict, make_plot: bool,
            quiet: bool = False, profile: str = 'exact') -> dict:
    """Run one scenario; return its summary with the wall time and speed added."""
    path = resolve_scenario(name)
    cfg = load_scenario(path, overrides, profile)
    t0 = time.perf_counter()
    trace = run_in_process(cfg, None if quiet else _progress)
    wall = time.perf_counter() - t0
    if not quiet:
        print(file=sys.stderr)
    simulated = (trace.n + trace.start_up_samples) * cfg.inverter.T_s
    extra = {'wall_time_s': wall, 'realtime_factor': simulated / wall}
    if trace.startup is not None:
        extra['startup'] = startup_summary(trace.startup, cfg.run.x0, cfg.motor.position_unit)
    if trace.friction is not None:
        extra['friction_found_N'] = trace.friction     # startup.friction_identification
    extra['profile'] = profile
    out = out_root / (path.stem if profile == 'exact' else f'{path.stem}.{profile}')
    return write_report(trace, out, cfg, extra, make_plot)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('scenarios', nargs='*', help=f'names or YAML paths; known: {scenario_names()}')
    ap.add_argument('--all', action='store_true', help='run every shipped scenario')
    ap.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/inprocess'))
    ap.add_argument('--set', action='append', metavar='SECTION.KEY=VALUE',
                    help='override a config value, e.g. --set controller.hold_current=0')
    ap.add_argument('--profile', choices=PROFILES, default='exact',
                    help='plant: the drive\'s exact model (thesis) or config/profiles/'
                         'real_motor.yaml (a motor that differs from it)')
    ap.add_argument('--no-plot', action='store_true')
    args = ap.parse_args(argv)
    names = scenario_names() if args.all else (args.scenarios or ['l_e2'])
    try:
        overrides = parse_overrides(args.set)
        for name in names:
            s = run_one(name, args.out, overrides, not args.no_plot, profile=args.profile)
            if s.get('startup'):
                print(format_startup(s['startup']))
            if 'friction_found_N' in s:
                print(f'friction run: dry friction {s["friction_found_N"]:.2f} N')
            print(format_report(f'{s["scenario"]} (in-process, {args.profile})', s))
            print(f'  {"speed":42s} {s["realtime_factor"]:.2f} x real time')
    except ConfigError as exc:
        print(f'motor_drive_scenario: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
