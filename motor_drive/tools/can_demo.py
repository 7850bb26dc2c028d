"""
motor_drive_can_demo: a move commanded the way a robot stack commands a joint, through the
CANopen bridge to the simulated sensorless drive and back, every piece its own process:

    robot stack (this process: lifecycle transitions, joint_commands at 100 Hz, the bag)
      -> can_bridge (ROS 2 lifecycle node) -> slcan over a socat pty pair (CAN, BLF log)
      -> motor_drive_can_device (CiA 402 device, the simulated drive of the scenario)

The same trapezoid is also run on the simulated drive directly (in-process, one target per
1 ms cycle, no bus), and the two are compared: tracking error and lag, the bus period and
the SYNC -> TPDO1 round trip. Writes the bag, can.blf, summary.json and can_demo.png.

    motor_drive_can_demo [--out runs/can_demo] [--scenario z_sinusoid]
"""

import argparse
import contextlib
import json
import math
import pathlib
import shutil
import sys
import tempfile
import time

import numpy as np

from motor_drive.canbus.dictionary import COUNTS
from motor_drive.canbus.simulated_axis import SimulatedAxis
from motor_drive.core.cia402 import State
from motor_drive.core.cia402_host import decode_statusword
from motor_drive.core.config import config_dir
from motor_drive.core.errors import ConfigError
from motor_drive.core.profiles import make_profile, ReferenceConfig, trapezoid_move
from motor_drive.core.scenario import load_scenario
from motor_drive.tools.can_figures import bus_cycles, bus_figures, tracking_figures
from motor_drive.tools.processes import (domain_id_arg, ros_environment, start_node,
                                         start_process, stop)
from motor_drive.tools.robot_stack import RobotStack
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['main', 'run_demo', 'direct_move']

PERIOD = 1e-3          # s, the bus cycle of config/nodes/can_bridge.yaml


def move_profile(x0: float, distance: float, v_max: float, a_max: float):
    """The trapezoid of the demo, from rest at x0, starting at t = 0."""
    return make_profile(ReferenceConfig(kind='trapezoid', positions=(x0, x0 + distance),
                                        v_max=v_max, a_max=a_max, t_start=0.0, period=0.1))


def direct_move(scenario: str, move, duration: float) -> dict:
    """The move on the simulated drive without bus or ROS: target = r(t) every 1 ms."""
    axis = SimulatedAxis(load_scenario(resolve_scenario(scenario), {}))
    x0 = axis.position
    n = round(duration / PERIOD)
    t = np.arange(1, n + 1) * PERIOD
    pos = np.empty(n)
    for k in range(n):
        axis.target = x0 + move(k * PERIOD)
        axis.advance(PERIOD, True)
        pos[k] = axis.position
    return {'t': t, 'position': pos - x0}


def replay_bus(scenario: str, cycles: dict, counts: float) -> np.ndarray:
    """
    The simulated drive in-process, fed cycle by cycle what crossed the bus: each RPDO1
    target, run enabled where the drive's answer said OPERATION ENABLED; its position actual
    in increments, cycle by cycle. Equal to the bus's TPDO1 positions, the bus, the device and
    the lock-step cycle added nothing and lost nothing (cyclic synchronous position).
    """
    axis = SimulatedAxis(load_scenario(resolve_scenario(scenario), {}))
    out = np.empty(len(cycles['target']), dtype=np.int64)
    for i, (target, status) in enumerate(zip(cycles['target'], cycles['statusword'])):
        axis.target = int(target) / counts
        axis.advance(PERIOD, decode_statusword(int(status)) is State.OPERATION_ENABLED)
        out[i] = round(axis.position * counts)
    return out


def target_figures(cycles: dict, counts: float, move, t0: float, x0: float,
                   t_move: float) -> dict:
    """The targets the bridge sent during the move against the commanded trapezoid."""
    t = np.arange(len(cycles['target'])) * PERIOD - t0     # cycle i's target is for i * T
    moving = (t >= 0.0) & (t <= t_move)
    ref = np.array([x0 + move(ti) for ti in t[moving]])
    dev = np.abs(cycles['target'][moving] / counts - ref)
    return {'max_deviation_deg': math.degrees(float(np.max(dev))),
            'at_s': float(t[moving][np.argmax(dev)]), 'cycles': int(moving.sum())}


def _wait_path(path: pathlib.Path, proc, what: str, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise ConfigError(f'{what} did not come up ({path} missing)')
        time.sleep(0.02)


@contextlib.contextmanager
def can_chain(out: pathlib.Path, scenario: str, domain_id: int, bridge_args=(),
              device_args=()):
    """
    socat (the pty pair: the bus), motor_drive_can_device on one end, can_bridge (the
    shipped params file, /clock on, the BLF log in ``out``) on the other; yields the
    processes [socat, device, bridge] and stops them all in every case.
    """
    if shutil.which('socat') is None:
        raise ConfigError('socat not found: it carries the CAN bus between the processes '
                          '(apt-get install socat; scripts/setup.sh does it as root)')
    out.mkdir(parents=True, exist_ok=True)
    env = ros_environment(domain_id)
    procs = []
    with tempfile.TemporaryDirectory(prefix='motor_drive_can_') as ptys, \
            open(out / 'can_device.log', 'w') as dev_log, \
            open(out / 'can_bridge.log', 'w') as bridge_log:
        ptys = pathlib.Path(ptys)
        try:
            # -t 5: the bus outlives one end's close by 5 s, so the other end never reads
            # a vanished pty while it shuts down
            procs.append(start_process(['socat', '-t', '5', f'pty,raw,echo=0,link={ptys}/drive',
                                        f'pty,raw,echo=0,link={ptys}/host']))
            _wait_path(ptys / 'host', procs[0], 'socat')
            _wait_path(ptys / 'drive', procs[0], 'socat')
            procs.append(start_process(
                [sys.executable, '-m', 'motor_drive.tools.can_device', scenario,
                 '--interface', 'slcan', '--channel', str(ptys / 'drive'), *device_args],
                env, stdout=dev_log, stderr=dev_log))
            procs.append(start_node('motor_drive.nodes.can_bridge', [
                '--params-file', str(config_dir() / 'nodes' / 'can_bridge.yaml'),
                '-p', f'bus.channel:={ptys / "host"}', '-p', f'bus.log:={out / "can.blf"}',
                '-p', 'node.publish_clock:=true', *bridge_args], env, stdout=bridge_log,
                stderr=bridge_log))
            yield procs
        finally:
            stop(procs[:0:-1])          # the two ends first, then the bus between them
            stop(procs[:1])


def run_demo(out: pathlib.Path, scenario: str, domain_id: int, distance: float = 1.0,
             v_max: float = 5.0, a_max: float = 50.0, settle: float = 0.3,
             progress: bool = True) -> dict:
    shutil.rmtree(out / 'bag', ignore_errors=True)       # a new run, a new bag
    move = move_profile(0.0, distance, v_max, a_max)
    t_move = trapezoid_move(distance, v_max, a_max)[0]
    duration = t_move + settle
    with can_chain(out, scenario, domain_id) as procs, \
            RobotStack(domain_id, out / 'bag', procs) as robot:
        robot.transition('configure')
        robot.transition('activate')
        x0 = robot.wait_joint_state().position[0]
        run = robot.command_move(lambda t: x0 + move(t), duration, progress)
        robot.transition('deactivate')
        # its state as it left operation: how old the commands followed got
        state = robot.wait_drive_state('SWITCH ON DISABLED')
        robot.transition('cleanup')
    direct = direct_move(scenario, move, duration)
    counts = COUNTS[load_scenario(resolve_scenario(scenario), {}).motor.position_unit]
    cycles = bus_cycles(out / 'can.blf', node_id=5)
    replayed = replay_bus(scenario, cycles, counts)
    summary = {
        'scenario': scenario, 'move': {'distance': distance, 'v_max': v_max,
                                       'a_max': a_max, 'duration_s': duration},
        'bus': bus_figures(out / 'can.blf', node_id=5),
        'through_the_bridge': tracking_figures(run['t'], run['position'] - x0, move, t_move,
                                               PERIOD),
        'direct': tracking_figures(direct['t'], direct['position'], move, t_move, PERIOD),
        'targets': {**target_figures(cycles, counts, move, run['t0'], x0, t_move),
                    'command_age_max_ms': 1e3 * state.command_age_max},
        'replayed': {'cycles': len(replayed), 'max_difference_counts': int(
            np.max(np.abs(replayed - cycles['position']), initial=0))},
        'commands_sent': run['commands'], 'wall_s': run['wall_s'],
        'bag': str(out / 'bag'), 'can_log': str(out / 'can.blf'),
    }
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    _plot(out / 'can_demo.png', run, x0, direct, move)
    return summary


def sync_bench(out: pathlib.Path, domain_id: int, seconds: float = 5.0) -> dict:
    """
    The host's SYNC free-running at 1 kHz on its clock (host.wait_for_answer false) against
    a device with an ideal axis: the period the bridge holds, and the round trip.
    """
    bridge = ('-p', 'host.wait_for_answer:=false', '-p', 'node.publish_clock:=false')
    with can_chain(out, 'z_sinusoid', domain_id, bridge, ('--ideal-axis',)) as procs, \
            RobotStack(domain_id, None, procs) as robot:
        robot.transition('configure')
        robot.transition('activate')
        end = time.monotonic() + seconds
        robot.spin_until(lambda: time.monotonic() > end, 'the benchmark', seconds + 60)
        robot.transition('deactivate')
        robot.transition('cleanup')
    return bus_figures(out / 'can.blf', node_id=5)


def _plot(path, run, x0, direct, move) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ref = np.array([move(t) for t in direct['t']])
    ax[0].plot(direct['t'], ref, 'k--', label='reference (trapezoid)')
    ax[0].plot(run['t'], run['position'] - x0, label='through joint_commands -> CAN')
    ax[0].plot(direct['t'], direct['position'], ':', label='direct (no bus)')
    ax[0].set_ylabel('position [rad]')
    ax[0].legend()
    ax[1].plot(run['t'], np.degrees(run['position'] - x0 - [move(t) for t in run['t']]),
               label='through the bridge')
    ax[1].plot(direct['t'], np.degrees(direct['position'] - ref), ':', label='direct')
    ax[1].set_ylabel('tracking error [deg]')
    ax[1].set_xlabel('bus time [s]')
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def format_summary(s: dict) -> str:
    b, via, direct = s['bus'], s['through_the_bridge'], s['direct']
    rows = [f'motor_drive_can_demo: {s["scenario"]}, trapezoid {s["move"]["distance"]} rad at '
            f'{s["move"]["v_max"]} rad/s, {s["move"]["a_max"]} rad/s^2 '
            f'({s["commands_sent"]} joint_commands, {s["wall_s"]:.1f} s wall)',
            f'  bus: {b["cycles"]} SYNC of {PERIOD * 1e3:.0f} ms bus time; wall period p50 '
            f'{b["period_ms_p50"]:.2f} ms, p99 {b["period_ms_p99"]:.2f} ms '
            f'({b["real_time_ratio"]:.2f} x real time, lock-step); SYNC -> TPDO1 p50 '
            f'{b["round_trip_ms_p50"]:.2f} ms, p99 {b["round_trip_ms_p99"]:.2f} ms; '
            f'every SYNC answered: {b["all_answered"]}',
            '  tracking error [deg]      rms (move)  max (move)  final   lag [cycles]']
    for name, f in (('through the bridge', via), ('direct (no bus)', direct)):
        rows.append(f'  {name:<24}  {f["rms_deg"]:10.3f}  {f["max_deg"]:10.3f}  '
                    f'{f["final_deg"]:6.3f}  {f["lag_cycles"]:4d}')
    return '\n'.join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='motor_drive_can_demo', description=__doc__.split(
        '\n\n')[0])
    ap.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/can_demo'))
    ap.add_argument('--scenario', default='z_sinusoid', help='the drive behind the device')
    ap.add_argument('--domain-id', type=domain_id_arg, default=None)
    ap.add_argument('--sync-bench', type=float, metavar='SECONDS', default=0.0,
                    help='instead: SYNC free-running at 1 kHz against an ideal axis')
    args = ap.parse_args(argv)
    domain = args.domain_id if args.domain_id is not None else int(
        ros_environment()['ROS_DOMAIN_ID'])
    try:
        if args.sync_bench:
            b = sync_bench(args.out, domain, args.sync_bench)
            print(f'motor_drive_can_demo --sync-bench: {b["cycles"]} SYNC free-running at '
                  f'{1 / PERIOD:.0f} Hz: period p50 {b["period_ms_p50"]:.3f} ms, p99 '
                  f'{b["period_ms_p99"]:.3f} ms ({b["real_time_ratio"]:.3f} x real time); '
                  f'SYNC -> TPDO1 p50 {b["round_trip_ms_p50"]:.3f} ms, p99 '
                  f'{b["round_trip_ms_p99"]:.3f} ms; answered before the next SYNC: '
                  f'{b["answered_in_cycle"]:.1%}')
            return 0
        summary = run_demo(args.out, args.scenario, domain)
    except ConfigError as exc:
        print(f'motor_drive_can_demo: {exc}', file=sys.stderr)
        return 2
    print(format_summary(summary))
    print(f'  bag {summary["bag"]}, CAN log {summary["can_log"]}, plot '
          f'{args.out / "can_demo.png"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
