"""
motor_drive_benchmark: speed figures (never asserted in tests; this machine is noisy).

Prints: EKF microseconds per step (filterpy path and fast path, and their ratio); the
in-process simulation speed of L-E2 with EKF and controller in the loop (simulated seconds
per wall second); lock-step samples per second of the ROS 2 graph recording every topic,
with each drive node in its own process (the default shape) and with the three composed
in one process. Each figure is the median of ``--repeat`` runs.
"""

import argparse
import json
import pathlib
import statistics
import sys
import tempfile
import time

import numpy as np

from motor_drive.core.ekf import EkfConfig, FastEkf, FilterpyEkf
from motor_drive.core.motors.linear_pmsm import LinearPmsmParams
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools.processes import domain_id_arg
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['ekf_us_per_step', 'in_process_speed', 'graph_speed', 'main']

TARGET_GRAPH = 1000.0       # samples/s through the graph (issue 2)
TARGET_REALTIME = 1.0       # x real time in-process at T_s = 80 us (issue 2)


def ekf_us_per_step(cls, n: int = 5000) -> float:
    """Return microseconds per update + predict of one EKF implementation."""
    rng = np.random.default_rng(0)
    z = rng.normal(size=(n, 2)).tolist()
    u = (rng.normal(size=(n, 2)) * 10).tolist()
    ekf = cls(LinearPmsmParams(), EkfConfig(), 80e-6, 0.05)
    t0 = time.perf_counter()
    for zi, ui in zip(z, u):
        ekf.update(zi)
        ekf.predict(ui)
    return (time.perf_counter() - t0) / n * 1e6


def in_process_speed(duration: float = 0.6) -> float:
    """Return simulated seconds per wall second of L-E2 in-process."""
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': duration}})
    t0 = time.perf_counter()
    run_in_process(cfg)
    return duration / (time.perf_counter() - t0)


def graph_speed(duration: float, domain_id: int, composed: bool = False) -> float:
    """Return lock-step samples/s of L-E2 through the graph (recording every topic)."""
    from motor_drive.tools.suite import run_suite
    cfg = load_scenario(resolve_scenario('l_e2'), {'run': {'duration': duration}})
    with tempfile.TemporaryDirectory() as tmp:
        s = run_suite(cfg, pathlib.Path(tmp), domain_id=domain_id, progress=False,
                      make_plot=False, composed=composed)
    if not s['completed']:
        raise RuntimeError(f'graph run failed: {s["stop_reason"]}')
    return s['graph_samples_per_s']


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--graph-duration', type=float, default=0.6, help='simulated s per run')
    ap.add_argument('--domain-id', type=domain_id_arg, default=90)
    ap.add_argument('--no-graph', action='store_true')
    ap.add_argument('--json', type=pathlib.Path, help='also write the figures here')
    args = ap.parse_args(argv)
    med = statistics.median
    fig = {}
    fig['ekf_filterpy_us'] = med(ekf_us_per_step(FilterpyEkf) for _ in range(args.repeat))
    fig['ekf_fast_us'] = med(ekf_us_per_step(FastEkf) for _ in range(args.repeat))
    print(f'EKF step (update + predict): filterpy {fig["ekf_filterpy_us"]:.1f} us, '
          f'fast path {fig["ekf_fast_us"]:.1f} us '
          f'(x{fig["ekf_filterpy_us"] / fig["ekf_fast_us"]:.2f})')
    fig['in_process_realtime_factor'] = med(in_process_speed() for _ in range(args.repeat))
    print(f'in-process L-E2 (plant + EKF + controller, T_s = 80 us): '
          f'{fig["in_process_realtime_factor"]:.2f} x real time '
          f'(target >= {TARGET_REALTIME}: '
          f'x{fig["in_process_realtime_factor"] / TARGET_REALTIME:.2f})')
    if not args.no_graph:
        for key, composed, text in (
                ('graph_samples_per_s', False, 'one process per node + recorder'),
                ('graph_composed_samples_per_s', True, 'drive nodes in one process + recorder')):
            runs = []
            for i in range(args.repeat):
                print(f'  graph run {i + 1}/{args.repeat} ({text}) ...', file=sys.stderr,
                      flush=True)
                runs.append(graph_speed(args.graph_duration, args.domain_id, composed))
            fig[key] = med(runs)
            fig[key + '_runs'] = runs
            print(f'ROS 2 graph, lock-step L-E2, {text}: {fig[key]:.0f} samples/s '
                  f'(runs {", ".join(f"{r:.0f}" for r in runs)}; target >= '
                  f'{TARGET_GRAPH:.0f}: x{fig[key] / TARGET_GRAPH:.2f}; '
                  f'real time at 12.5 kHz: x{fig[key] / 12500:.3f})')
    if args.json:
        args.json.write_text(json.dumps(fig, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
