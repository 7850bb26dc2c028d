"""
motor_drive_suite: run a scenario through the ROS 2 graph, each node its own process.

Starts inverter_sim, ekf_estimator and position_controller (and standstill_detector for a
MAM or DC-alignment start-up) with a params file generated from the scenario, runs the
start-up sequence (detect, initialise the EKF, start), records every topic to a rosbag2
MCAP bag, shows progress, and writes summary.json and plot.png from the bag. Ctrl-C, a
node that dies, or the end of the run shut every process down (SIGINT, then SIGTERM, then
SIGKILL) and close the bag.
"""

import argparse
import faulthandler
import os
import pathlib
import shutil
import signal
import subprocess
import sys

import yaml

from motor_drive.core.config import to_dict
from motor_drive.core.errors import ConfigError
from motor_drive.core.scenario import DriveConfig, load_scenario, PROFILES
from motor_drive.nodes.dds import check_environment
from motor_drive.nodes.graph import uses_sim_time
from motor_drive.tools.processes import domain_id_arg, ros_environment, start_node, stop
from motor_drive.tools.scenarios import resolve_scenario

__all__ = ['NODES', 'run_suite', 'main', 'ros_environment', 'write_params']

NODES = ('inverter_sim', 'ekf_estimator', 'position_controller')


def write_params(cfg: DriveConfig, path: pathlib.Path, mode: str = 'lockstep',
                 realtime_rate: float = 1000.0, autostart: bool = False) -> None:
    """
    Write the nodes' params file (standard ``/**/node: ros__parameters`` form).

    autostart: inverter_sim starts by itself once estimator and controller are there
    (for ros2 launch; with a MAM start-up the detector detects at power-on and inverter
    and estimator wait for its result); otherwise the suite runs the start-up sequence,
    starts the inverter through ``~/start``, and every node also waits for the suite's
    recorder to be matched before its first output. A DC-alignment start-up needs the
    loop running while it detects: the estimator waits for its result, the inverter not.
    """
    method = cfg.startup.method
    if autostart and method == 'dc_alignment':
        raise ConfigError('startup.method = dc_alignment is orchestrated by '
                          'motor_drive_suite; the launch params support known and mam')
    launch_startup = autostart and method in ('mam', 'pulses')
    recorder = not autostart
    # node settings per node: every node refuses parameters it does not know
    node = {
        'inverter_sim': {'mode': mode, 'realtime_rate': realtime_rate, 'autostart': autostart,
                         'recorder': recorder, 'require_standstill': launch_startup},
        'ekf_estimator': {'recorder': recorder,
                          'require_standstill': launch_startup or method == 'dc_alignment'},
        'position_controller': {'recorder': recorder},
        'standstill_detector': {'recorder': recorder, 'detect_on_start': launch_startup,
                                # the estimator, the inverter if it waits, the recorder
                                'result_readers': 1 + launch_startup + recorder},
    }
    # use_sim_time as the launch file sets it, so ros2 run with this file starts the same
    data = {'/**': {'ros__parameters': to_dict(cfg)},
            **{f'/**/{name}': {'ros__parameters': {'use_sim_time': uses_sim_time(name),
                                                   'node': settings}}
               for name, settings in node.items()}}
    path.write_text(f'# Generated from scenario {cfg.run.name} by motor_drive_suite '
                    f'--write-params.\n' + yaml.safe_dump(data, sort_keys=False))


def _result_info(r) -> dict:
    from motor_drive_msgs.msg import StandstillResult
    return {'method': r.method, 'ok': r.status == StandstillResult.STATUS_SUCCEEDED,
            'reason': r.reason, 'position_m': r.position, 'position_std_m': r.position_std,
            'theta_e_rad': r.theta_e, 'polarity_resolved': r.polarity_resolved,
            'measurements': r.measurements, 'duration_s': r.duration}


def detect_startup(node, wait, method: str) -> tuple:
    """
    The start-up sequence: standstill detection, then the EKF initialised from the result.

    MAM measures before the loop runs: detect, ~/reset the estimator, return. DC alignment
    runs in the loop: return once the detector holds the command authority (the recorder
    then starts the inverter); the estimator initialises itself from standstill_result,
    and the result's ``info`` arrives when the alignment ends (``failed`` set if refused).
    Returns (ok, reason, info). A failed detection stops the run before the drive enables.
    """
    from motor_drive_msgs.srv import Detect, ResetEstimator
    detect = node.create_client(Detect, '/standstill_detector/detect')
    reset = node.create_client(ResetEstimator, '/ekf_estimator/reset')
    for client, name in ((detect, 'standstill_detector'), (reset, 'ekf_estimator')):
        if not wait(client.service_is_ready, 30.0):
            return False, f'{name} service not available', None
    if method == 'dc_alignment':
        return _start_alignment(node, wait, detect)
    future = detect.call_async(Detect.Request(method=method))
    if not wait(future.done, 60.0):
        return False, 'standstill detection did not answer within 60 s', None
    info = _result_info(future.result().result)
    if not info['ok']:
        return False, f'standstill detection failed: {info["reason"]}', info
    future = reset.call_async(ResetEstimator.Request(position=info['position_m'],
                                                     position_std=info['position_std_m']))
    if not wait(future.done, 30.0) or not future.result().success:
        return False, 'ekf_estimator did not accept the initial position', info
    return True, '', info


def _start_alignment(node, wait, detect) -> tuple:
    """detect_startup's DC alignment: return once the detector commands the loop."""
    from motor_drive_msgs.srv import Detect
    from std_msgs.msg import String
    from motor_drive.nodes.qos import AUTHORITY_QOS
    owner = {}
    authority = node.create_subscription(String, '/command_authority',
                                         lambda m: owner.update(name=m.data), AUTHORITY_QOS)
    # matched before the claim it watches for: a late joiner can miss a latched sample
    # (eProsima/Fast-DDS#3822)
    if not wait(lambda: authority.get_publisher_count() >= 1, 30.0):
        return False, 'inverter_sim/command_authority not discovered within 30 s', None
    future = detect.call_async(Detect.Request(method='dc_alignment'))
    info = {'method': 'dc_alignment', 'ok': False, 'pending': True}

    def on_result(f):
        info.update(_result_info(f.result().result), pending=False)
        info['failed'] = '' if info['ok'] else f'DC alignment failed: {info["reason"]}'
    future.add_done_callback(on_result)
    if not wait(lambda: owner.get('name', '').startswith('standstill_detector')
                or future.done(), 30.0):
        return False, 'standstill_detector did not take the command authority', info
    # the detector waited for its publisher to match the recorder (writer side); the
    # recorder's reader must match it too, or it drops the first commands (seen: 958 of
    # 2500 with both cores busy): the controller's and the detector's loop publisher
    commands = [s for s in node.subscriptions if s.topic_name == '/voltage_command']
    if commands and not wait(lambda: commands[0].get_publisher_count() >= 2
                             or future.done(), 30.0):
        return False, 'the recorder did not match the DC alignment\'s publisher', info
    return (True, '', info) if not future.done() or info['ok'] else (
        False, info['failed'], info)


class Processes:
    """The node processes of a run (motor_drive.tools.processes: own session, die with us)."""

    def __init__(self, out: pathlib.Path, params: pathlib.Path, env: dict,
                 composed: bool = False, detector: bool = False) -> None:
        self.procs = {}
        self.logs = []
        names = ('composed',) if composed else NODES
        for name in names + (('standstill_detector',) if detector else ()):
            log = open(out / f'{name}.log', 'w')
            self.logs.append(log)
            self.procs[name] = start_node(f'motor_drive.nodes.{name}',
                                          ('--params-file', str(params)), env,
                                          stdout=log, stderr=subprocess.STDOUT)

    def dead(self):
        """Return (name, returncode, its ROS nodes) of a process that exited, or None."""
        for name, p in self.procs.items():
            if p.poll() is not None:
                return name, p.returncode, NODES if name == 'composed' else (name,)
        return None

    def stop(self) -> None:
        stop(self.procs.values())
        for log in self.logs:
            log.close()


def run_suite(cfg: DriveConfig, out: pathlib.Path, domain_id=None, mode: str = 'lockstep',
              realtime_rate: float = 1000.0, progress: bool = True, timeout: float = None,
              make_plot: bool = True, composed: bool = False) -> dict:
    """
    Run ``cfg`` through the graph; return the summary (also written to out/).

    composed: the three drive nodes share one process (``motor_drive.nodes.composed``);
    otherwise each is its own process (the default shape).
    """
    from motor_drive.tools.recorder import record
    from motor_drive.tools.report import write_report
    from motor_drive.tools.bag import read_diagnostics, read_trace

    out.mkdir(parents=True, exist_ok=True)
    params = out / 'params.yaml'
    write_params(cfg, params, mode, realtime_rate)
    env = ros_environment(domain_id)
    os.environ.update(env)              # the recorder's context runs in this process
    bag = out / 'bag'
    if bag.exists():
        shutil.rmtree(bag)      # a re-run replaces the previous run in the same directory
    method = cfg.startup.method
    detector = method != 'known'
    prepare = (lambda node, wait: detect_startup(node, wait, method)) if detector else None
    result = record(bag, cfg.n_samples, lambda: Processes(out, params, env, composed, detector),
                    progress=progress, timeout=timeout, prepare=prepare)
    trace = read_trace(bag)
    su = result.get('startup')
    if su and 'duration_s' in su:
        # the start-up's samples: the DC alignment's (commanded by the detector), homing's
        in_loop = su['duration_s'] if method == 'dc_alignment' else 0.0
        su.update(true_x0_m=cfg.run.x0, unit=cfg.motor.position_unit,
                  homing_s=trace.start_up_samples * cfg.inverter.T_s - in_loop)
    inverter = read_diagnostics(bag).get('/inverter_sim', (0, '', {}))[2]
    extra = {'completed': result['completed'], 'stop_reason': result['reason'],
             'startup': result.get('startup'),
             'missed_deadlines': int(inverter.get('missed_deadlines', 0)),
             'resends': int(inverter.get('resends', 0)),
             'graph_samples_per_s': result['samples_per_s'], 'bag': str(bag),
             'bag_messages': result['messages'], 'mode': mode, 'composed': composed,
             'ros_domain_id': int(env['ROS_DOMAIN_ID'])}
    return write_report(trace, out, cfg, extra, make_plot)


def main(argv=None) -> int:
    # a background job of a non-interactive shell inherits SIGINT ignored: re-arm it, so
    # Ctrl-C (or kill -INT) stops the run and closes the bag
    signal.signal(signal.SIGINT, signal.default_int_handler)
    faulthandler.register(signal.SIGUSR1, all_threads=True)   # kill -USR1: where it waits
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('scenario', nargs='?', default='l_e2_startup',
                    help='scenario name in config/scenarios/ or a YAML path '
                         '(default l_e2_startup: MAM start-up, then L-E2)')
    ap.add_argument('--out', type=pathlib.Path, help='output directory (default runs/<name>)')
    ap.add_argument('--domain-id', type=domain_id_arg, help='ROS_DOMAIN_ID (default: own, per run)')
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    ap.add_argument('--realtime-rate', type=float, default=1000.0,
                    help='samples per wall second in real-time mode')
    ap.add_argument('--duration', type=float, help='override run.duration (s)')
    ap.add_argument('--composed', action='store_true',
                    help='run the three drive nodes in one process (faster; same topics)')
    ap.add_argument('--no-plot', action='store_true')
    ap.add_argument('--profile', choices=PROFILES, default='exact',
                    help='plant: the exact model or config/profiles/real_motor.yaml')
    ap.add_argument('--write-params', type=pathlib.Path, metavar='FILE',
                    help='only write the nodes\' params file for the scenario and exit')
    args = ap.parse_args(argv)
    try:
        if args.domain_id is None:
            check_environment()            # the ROS_DOMAIN_ID the nodes would inherit
        path = resolve_scenario(args.scenario)
        overrides = {'run': {'duration': args.duration}} if args.duration else None
        cfg = load_scenario(path, overrides, args.profile)
    except ConfigError as exc:
        print(f'motor_drive_suite: {exc}', file=sys.stderr)
        return 2
    if args.write_params:
        write_params(cfg, args.write_params, args.mode, args.realtime_rate, autostart=True)
        return 0
    out = args.out or pathlib.Path('runs') / path.stem
    from motor_drive.tools.report import format_report, format_startup
    summary = run_suite(cfg, out, args.domain_id, args.mode, args.realtime_rate,
                        make_plot=not args.no_plot, composed=args.composed)
    shape = 'one process' if args.composed else 'one process per node'
    if summary.get('startup'):
        print(format_startup(summary['startup']))
    if 'samples' in summary:
        print(format_report(f'{cfg.run.name} (ROS 2 graph, {args.mode}, {shape})', summary))
    print(f'  graph speed {summary["graph_samples_per_s"]:.0f} samples/s; '
          f'bag {summary["bag"]} ({summary["bag_messages"]} messages); '
          f'summary {out / "summary.json"}')
    if not summary['completed']:
        print(f'motor_drive_suite: run did not complete: {summary["stop_reason"]}',
              file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
